// The glTF reader: what it reads, and a clear error naming file, mesh and
// primitive (and the first bad element) for every bad input DESIGN.md lists.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "tests/test_util.h"

using namespace lumitex;
using test::GltfDoc;
using nlohmann::json;

namespace {

struct Case {
  GltfDoc doc;
  std::string dir = test::temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  StatusOr<Scene> read() { return read_gltf(doc.save(dir + "/scene.gltf")); }
};

void expect_error(StatusOr<Scene> r, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(r.ok()) << "expected an error";
  for (const char* p : parts) EXPECT_NE(r.status().message().find(p), std::string::npos) << "'" << p << "' not in: " << r.status().message();
}

json quad_attrs(GltfDoc& d, std::vector<float> e = std::vector<float>(12, 100.0f)) {
  std::vector<float> pos = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  return {{"POSITION", d.floats(pos, "VEC3")}, {"_ILLUMINANCE_FRONT", d.floats(e, "VEC3")}};
}

}  // namespace

TEST(Reader, ReadsAQuadWithTransformCameraAndMaterial) {
  Case c;
  int mat = c.doc.material({{"name", "glass"}, {"doubleSided", true},
                            {"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.6, 0.7, 1}}, {"metallicFactor", 0}}},
                            {"emissiveFactor", {1, 1, 0.5}},
                            {"extensions", {{"KHR_materials_diffuse_transmission", {{"diffuseTransmissionFactor", 0.25}}},
                                            {"KHR_materials_emissive_strength", {{"emissiveStrength", 40}}}}}});
  test::add_quad(c.doc, "wall", 100.0f, mat);
  c.doc.j["nodes"][0]["translation"] = {10, 0, 0};
  c.doc.j["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.1}}}}};
  c.doc.node("cam", -1, {{"camera", 0}, {"translation", {0, 0, 5}}});
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Scene& s = r.value();
  ASSERT_EQ(s.primitives.size(), 1u);
  EXPECT_EQ(s.primitives[0].triangle_count(), 2u);
  EXPECT_EQ(s.primitives[0].positions_m[1], glm::dvec3(11, 0, 0));
  EXPECT_EQ(s.primitives[0].illuminance_back_lux[0], glm::vec3(0.0f));  // absent: zero
  const Material& m = s.materials[s.primitives[0].material];
  EXPECT_FLOAT_EQ(m.color.g, 0.6f);
  EXPECT_FLOAT_EQ(m.ktd, 0.25f);
  EXPECT_FLOAT_EQ(m.kd, 0.75f);
  EXPECT_FLOAT_EQ(m.self_lum_nits.b, 20.0f);
  EXPECT_TRUE(m.double_sided);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_DOUBLE_EQ(s.cameras[0].world[3][2], 5.0);
  EXPECT_NEAR(s.cameras[0].yfov_rad, 0.7, 1e-12);
  EXPECT_TRUE(s.warnings.empty());
}

TEST(Reader, LumitexExtrasAndMetallicWarning) {
  Case c;
  int mat = c.doc.material({{"name", "steel"}, {"extras", {{"lumitex", {{"kd", 0.3}, {"ktd", 0.2}}}}}});
  test::add_quad(c.doc, "q", 100.0f, mat);
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Material& m = r.value().materials[0];
  EXPECT_FLOAT_EQ(m.kd, 0.3f);
  EXPECT_FLOAT_EQ(m.ktd, 0.2f);
  ASSERT_EQ(r.value().warnings.size(), 1u);  // glTF's default metallicFactor is 1
  EXPECT_NE(r.value().warnings[0].find("steel"), std::string::npos);
}

TEST(Reader, StripsAndFansBecomeCounterClockwiseLists) {
  for (int mode : {5, 6}) {
    Case c;
    // Strip order 0,1,3,2 / fan order 0,1,2,3 of the unit quad: both two CCW triangles.
    std::vector<float> pos = mode == 5 ? std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}
                                       : std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    json attrs = {{"POSITION", c.doc.floats(pos, "VEC3")}, {"_ILLUMINANCE_FRONT", c.doc.floats(std::vector<float>(12, 5.0f), "VEC3")}};
    c.doc.mesh("m", attrs, -1, -1, mode);
    StatusOr<Scene> r = c.read();
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Primitive& p = r.value().primitives[0];
    ASSERT_EQ(p.triangle_count(), 2u) << mode;
    for (int t = 0; t < 2; ++t) {
      glm::dvec3 a = p.positions_m[p.indices[3 * t]], b = p.positions_m[p.indices[3 * t + 1]], d = p.positions_m[p.indices[3 * t + 2]];
      EXPECT_GT(glm::cross(b - a, d - a).z, 0) << "mode " << mode << " triangle " << t;
    }
  }
}

TEST(Reader, MirroringTransformKeepsTheFrontSide) {
  Case c;
  test::add_quad(c.doc, "q", 100.0f);
  c.doc.j["nodes"][0]["scale"] = {-1, 1, 1};
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok());
  const Primitive& p = r.value().primitives[0];
  glm::dvec3 a = p.positions_m[p.indices[0]], b = p.positions_m[p.indices[1]], d = p.positions_m[p.indices[2]];
  EXPECT_GT(glm::cross(b - a, d - a).z, 0);  // still facing +z, where the illuminance was measured
}

TEST(Reader, PointsAreSkippedWithAWarning) {
  Case c;
  test::add_quad(c.doc, "q", 100.0f);
  c.doc.mesh("dots", quad_attrs(c.doc), -1, -1, 0);
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value().primitives.size(), 1u);
  ASSERT_EQ(r.value().warnings.size(), 1u);
  EXPECT_NE(r.value().warnings[0].find("'dots'"), std::string::npos);
}

TEST(ReaderErrors, NoPosition) {
  Case c;
  c.doc.mesh("floor", {{"_ILLUMINANCE_FRONT", c.doc.floats(std::vector<float>(9, 1.0f), "VEC3")}}, -1, -1);
  expect_error(c.read(), {"scene.gltf", "mesh 'floor'", "primitive 0", "no POSITION"});
}

TEST(ReaderErrors, NoIlluminance) {
  Case c;
  c.doc.mesh("floor", {{"POSITION", c.doc.floats(std::vector<float>(9, 1.0f), "VEC3")}}, -1, -1);
  expect_error(c.read(), {"mesh 'floor'", "primitive 0", "no _ILLUMINANCE_FRONT"});
}

TEST(ReaderErrors, WrongAccessorType) {
  Case c;
  json a = quad_attrs(c.doc);
  a["_ILLUMINANCE_FRONT"] = c.doc.floats(std::vector<float>(8, 1.0f), "VEC2");
  c.doc.mesh("m", a, c.doc.indices({0, 1, 2}), -1);
  expect_error(c.read(), {"mesh 'm'", "_ILLUMINANCE_FRONT", "expected 3"});
}

TEST(ReaderErrors, IlluminanceNotFloat) {
  Case c;
  json a = quad_attrs(c.doc);
  int acc = c.doc.floats(std::vector<float>(12, 1.0f), "VEC3");
  c.doc.j["accessors"][acc]["componentType"] = 5125;  // UNSIGNED_INT, same size
  a["_ILLUMINANCE_FRONT"] = acc;
  c.doc.mesh("m", a, c.doc.indices({0, 1, 2}), -1);
  expect_error(c.read(), {"_ILLUMINANCE_FRONT must be VEC3 FLOAT"});
}

TEST(ReaderErrors, NanInfAndNegativeIlluminanceNameTheVertex) {
  for (float bad : {std::nanf(""), INFINITY, -5.0f}) {
    Case c;
    std::vector<float> e(12, 100.0f);
    e[7] = bad;  // vertex 2, green
    c.doc.mesh("lit", quad_attrs(c.doc, e), c.doc.indices({0, 1, 2, 0, 2, 3}), -1);
    expect_error(c.read(), {"mesh 'lit'", "primitive 0", "_ILLUMINANCE_FRONT of vertex 2"});
  }
}

TEST(ReaderErrors, IndexOutOfRange) {
  Case c;
  c.doc.mesh("m", quad_attrs(c.doc), c.doc.indices({0, 1, 2, 0, 2, 7}), -1);
  expect_error(c.read(), {"mesh 'm'", "index 7 at position 5", "out of range"});
}

TEST(ReaderErrors, AccessorPastItsBuffer) {
  Case c;
  json a = quad_attrs(c.doc);
  c.doc.j["accessors"][int(a["POSITION"])]["count"] = 1000000;
  c.doc.mesh("m", a, c.doc.indices({0, 1, 2}), -1);
  StatusOr<Scene> r = c.read();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("scene.gltf"), std::string::npos) << r.status().message();
}

TEST(ReaderErrors, MissingAndUndecodableTexture) {
  for (bool exists : {false, true}) {
    Case c;
    if (exists) std::ofstream(c.dir + "/tiles.png") << "this is not a PNG";
    c.doc.j["images"] = {{{"uri", "tiles.png"}}};
    c.doc.j["textures"] = {{{"source", 0}}};
    int mat = c.doc.material({{"name", "tiled"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}}}});
    test::add_quad(c.doc, "q", 100.0f, mat);
    StatusOr<Scene> r = c.read();
    ASSERT_FALSE(r.ok()) << exists;
    EXPECT_NE(r.status().message().find("tiles.png"), std::string::npos) << r.status().message();
  }
}

TEST(ReaderErrors, MeshUsedByTwoNodes) {
  Case c;
  int m = test::add_quad(c.doc, "shared", 100.0f);
  c.doc.node("copy", m, {{"translation", {3, 0, 0}}});
  expect_error(c.read(), {"mesh 'shared'", "used by nodes 0 and 1"});
}

TEST(ReaderErrors, UnsupportedRequiredExtension) {
  Case c;
  test::add_quad(c.doc, "q", 100.0f);
  c.doc.j["extensionsUsed"] = {"KHR_texture_transform"};
  c.doc.j["extensionsRequired"] = {"KHR_texture_transform"};
  expect_error(c.read(), {"requires extension KHR_texture_transform"});
}

TEST(ReaderErrors, NotGltf) {
  std::string dir = test::temp_dir("not_gltf");
  std::ofstream(dir + "/a.gltf") << "{ \"hello\": [1, 2";
  StatusOr<Scene> r = read_gltf(dir + "/a.gltf");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("a.gltf"), std::string::npos);
  std::ofstream(dir + "/b.glb") << "glTF garbage";
  EXPECT_FALSE(read_gltf(dir + "/b.glb").ok());
  EXPECT_FALSE(read_gltf(dir + "/missing.gltf").ok());
  EXPECT_FALSE(read_gltf(dir + "/a.obj").ok());
}

TEST(ReaderErrors, NoTriangles) {
  Case c;
  c.doc.mesh("dots", quad_attrs(c.doc), -1, -1, 0);
  expect_error(c.read(), {"no triangles"});
}

TEST(Reader, SparseAccessorsSubstituteTheirValues) {
  // glTF 3.6.2.3: the base from the buffer view, then values 2 and 3 replaced;
  // and an accessor with no buffer view at all is zeros plus its substitution.
  Case c;
  json a = quad_attrs(c.doc);
  int ai = a["_ILLUMINANCE_FRONT"];
  std::vector<uint16_t> at = {2, 3};
  int iv = c.doc.view(at.data(), at.size() * 2);
  std::vector<float> v = {500, 510, 520, 600, 610, 620};
  int vv = c.doc.view(v.data(), v.size() * 4);
  c.doc.j["accessors"][ai]["sparse"] = {{"count", 2}, {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                        {"values", {{"bufferView", vv}}}};
  json b = c.doc.j["accessors"][ai];
  b.erase("bufferView");
  c.doc.j["accessors"].push_back(b);
  a["_ILLUMINANCE_BACK"] = int(c.doc.j["accessors"].size()) - 1;
  c.doc.mesh("m", a, c.doc.indices({0, 1, 2, 0, 2, 3}), -1);
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Primitive& p = r.value().primitives[0];
  EXPECT_EQ(p.illuminance_front_lux[0], glm::vec3(100.0f));
  EXPECT_EQ(p.illuminance_front_lux[1], glm::vec3(100.0f));
  EXPECT_EQ(p.illuminance_front_lux[2], glm::vec3(500.0f, 510.0f, 520.0f));
  EXPECT_EQ(p.illuminance_front_lux[3], glm::vec3(600.0f, 610.0f, 620.0f));
  EXPECT_EQ(p.illuminance_back_lux[0], glm::vec3(0.0f));
  EXPECT_EQ(p.illuminance_back_lux[3], glm::vec3(600.0f, 610.0f, 620.0f));
}

TEST(Reader, PercentEncodedUrisNameTheirFiles) {
  // "data%20%231.bin" is the file "data #1.bin"; an encoded "../" is still refused.
  Case c;
  test::add_quad(c.doc, "q", 123.0f);
  std::string path = c.doc.save(c.dir + "/scene.gltf");
  json j = json::parse(std::ifstream(path));
  std::ofstream(c.dir + "/data #1.bin", std::ios::binary).write(reinterpret_cast<const char*>(c.doc.bin.data()),
                                                               std::streamsize(c.doc.bin.size()));
  j["buffers"][0]["uri"] = "data%20%231.bin";
  std::ofstream(path) << j.dump();
  StatusOr<Scene> r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().primitives[0].illuminance_front_lux[0], glm::vec3(123.0f));
  EXPECT_NE(std::find(r.value().input_files.begin(), r.value().input_files.end(), c.dir + "/data #1.bin"),
            r.value().input_files.end());
  // Decoded once: "a%2541.bin" is the file "a%41.bin", not "aA.bin".
  std::ofstream(c.dir + "/a%41.bin", std::ios::binary).write(reinterpret_cast<const char*>(c.doc.bin.data()),
                                                             std::streamsize(c.doc.bin.size()));
  j["buffers"][0]["uri"] = "a%2541.bin";
  std::ofstream(path) << j.dump();
  r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().primitives[0].illuminance_front_lux[0], glm::vec3(123.0f));
  std::filesystem::rename(c.dir + "/a%41.bin", c.dir + "/aA.bin");
  expect_error(read_gltf(path), {"a%41.bin"});
  j["buffers"][0]["uri"] = "%2E%2E/data%20%231.bin";
  std::ofstream(path) << j.dump();
  expect_error(read_gltf(path), {"leaves the input's folder"});
}

TEST(Reader, ImageFilesResolveAgainstTheInputsFolderOnly) {
  // The reader reads external images itself (formats/tinygltf.h): a
  // percent-encoded URI names its file in the input's folder; a file that is
  // only in the working folder is missing (tinygltf used to look there too).
  Case c;
  std::vector<uint8_t> px(4 * 2 * 3, 200);
  StatusOr<std::vector<uint8_t>> png = encode_png(4, 2, 3, px.data());
  ASSERT_TRUE(png.ok());
  auto write = [&](const std::string& file) {
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(png.value().data()), std::streamsize(png.value().size()));
  };
  c.doc.j["images"] = {{{"uri", "tiles%20%231.png"}}};
  c.doc.j["textures"] = {{{"source", 0}}};
  int m = c.doc.material({{"name", "tiled"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}}}});
  test::add_quad(c.doc, "q", 100.0f, m);
  write(c.dir + "/tiles #1.png");
  StatusOr<Scene> r = c.read();
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r.value().textures.size(), 1u);
  EXPECT_EQ(r.value().textures[0].width(), 4);
  EXPECT_EQ(r.value().textures[0].height(), 2);
  EXPECT_NE(std::find(r.value().input_files.begin(), r.value().input_files.end(), c.dir + "/tiles #1.png"), r.value().input_files.end());

  const std::string elsewhere = test::temp_dir("ImageOnlyInTheWorkingFolder");
  write(elsewhere + "/only here.png");
  c.doc.j["images"][0]["uri"] = "only%20here.png";
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(elsewhere);
  StatusOr<Scene> missing = c.read();
  std::filesystem::current_path(cwd);
  expect_error(std::move(missing), {"only%20here.png", "is missing or empty"});
  // An empty file is missing too.
  std::ofstream(c.dir + "/only here.png", std::ios::binary).close();
  expect_error(c.read(), {"is missing or empty"});
}
