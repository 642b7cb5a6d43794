// Draco-compressed input (KHR_draco_mesh_compression) reads like plain input,
// custom attributes included: the mesh is encoded here with Draco's own encoder.
#include <gtest/gtest.h>

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

#include "formats/gltf_reader.h"
#include "tests/test_util.h"

using namespace lumitex;
using nlohmann::json;

TEST(ReaderDraco, DecodesPositionsAndIlluminance) {
  // Two triangles of a 2 x 1 m quad, illuminance rising along x.
  const float P[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  auto lux = [](const float* p) { return std::array<float, 3>{100 + 50 * p[0], 200 + 50 * p[0], 300 + 50 * p[0]}; };
  draco::TriangleSoupMeshBuilder b;
  b.Start(2);
  int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  int ill = b.AddAttribute(draco::GeometryAttribute::GENERIC, 3, draco::DT_FLOAT32);
  for (int f = 0; f < 2; ++f) {
    b.SetAttributeValuesForFace(pos, draco::FaceIndex(f), P[3 * f], P[3 * f + 1], P[3 * f + 2]);
    auto a = lux(P[3 * f]), c = lux(P[3 * f + 1]), d = lux(P[3 * f + 2]);
    b.SetAttributeValuesForFace(ill, draco::FaceIndex(f), a.data(), c.data(), d.data());
  }
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  ASSERT_TRUE(mesh);
  draco::Encoder enc;
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 16);  // generic attributes stay lossless
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodeMeshToBuffer(*mesh, &buf).ok());

  test::GltfDoc d;
  int view = d.view(buf.data(), buf.size());
  size_t n = mesh->num_points();
  d.j["accessors"] = {{{"componentType", 5126}, {"type", "VEC3"}, {"count", n}, {"min", {0, 0, 0}}, {"max", {2, 1, 0}}},
                      {{"componentType", 5126}, {"type", "VEC3"}, {"count", n}},
                      {{"componentType", 5125}, {"type", "SCALAR"}, {"count", 6}}};
  json prim = {{"attributes", {{"POSITION", 0}, {"_ILLUMINANCE_FRONT", 1}}}, {"indices", 2}, {"mode", 4},
               {"extensions", {{"KHR_draco_mesh_compression", {{"bufferView", view},
                 {"attributes", {{"POSITION", mesh->attribute(pos)->unique_id()}, {"_ILLUMINANCE_FRONT", mesh->attribute(ill)->unique_id()}}}}}}}};
  d.j["meshes"] = {{{"name", "compressed"}, {"primitives", {prim}}}};
  d.node("compressed", 0);
  d.j["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  d.j["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  std::string dir = test::temp_dir("draco_in");
  StatusOr<Scene> r = read_gltf(d.save(dir + "/scene.gltf"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Primitive& p = r.value().primitives[0];
  ASSERT_EQ(p.triangle_count(), 2u);
  double area = 0;
  for (size_t t = 0; t < 2; ++t) {
    glm::dvec3 a = p.positions_m[p.indices[3 * t]], b2 = p.positions_m[p.indices[3 * t + 1]], c = p.positions_m[p.indices[3 * t + 2]];
    area += 0.5 * glm::cross(b2 - a, c - a).z;  // counter-clockwise kept: positive
  }
  EXPECT_NEAR(area, 2.0, 1e-3);
  for (size_t v = 0; v < p.positions_m.size(); ++v) {
    float x = float(p.positions_m[v].x);
    EXPECT_NEAR(p.illuminance_front_lux[v].r, 100 + 50 * x, 0.05) << v;  // position quantised to 16 bits
    EXPECT_NEAR(p.illuminance_front_lux[v].b, 300 + 50 * x, 0.05) << v;
  }
}
