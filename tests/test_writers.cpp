// The two writers from one baked scene: the VRML file parses back to the baked
// geometry and texture coordinates; every Draco primitive decodes to the engine's
// result within the quantisation tolerance; tinygltf loads the .glb; both files
// use the same atlas images; --gzip is the plain file compressed; the Khronos
// validator and view3dscene's tovrmlx3d accept what is written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <zlib.h>

#include "formats/draco_codec.h"
#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "formats/tinygltf.h"
#include "formats/uri.h"
#include "formats/writer_common.h"
#include "tests/test_util.h"
#include "formats/vrml_reader.h"

using namespace lumitex;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using test::Glb;
using test::parse_glb;
using test::slurp;

// Exports an example with the CLI into a fresh folder; returns the folder.
std::string export_example(const std::string& ex, const std::string& extra, const std::string& tag) {
  std::string out = test::temp_dir("w_" + ex + "_" + tag);
  test::RunResult r = test::run_cli("export " + test::source_path("examples/" + ex + "/scene.gltf") + " -o " + out + " --quiet " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

BakedScene bake_example(const std::string& ex, Scene* scene) {
  StatusOr<Scene> s = read_gltf(test::source_path("examples/" + ex + "/scene.gltf"));
  EXPECT_TRUE(s.ok());
  *scene = s.take();
  StatusOr<BakedScene> b = bake_scene(*scene, ExportSettings(), nullptr);
  EXPECT_TRUE(b.ok());
  return b.take();
}

}  // namespace

TEST(Writers, VrmlParsesBackToTheBakedResult) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    Scene scene;
    BakedScene baked = bake_example(ex, &scene);
    std::string out = export_example(ex, "", "vrml");
    StatusOr<VrmlFile> parsed = parse_vrml(slurp(out + "/scene.wrl"));
    ASSERT_TRUE(parsed.ok()) << parsed.status().message();
    const VrmlFile& f = parsed.value();
    OutputFrame frame = output_frame(baked);
    EXPECT_EQ(f.header, "#VRML V2.0 utf8");
    EXPECT_FALSE(f.headlight);
    EXPECT_FALSE(f.has_material);
    EXPECT_FALSE(f.has_color);
    EXPECT_FALSE(f.has_normal);
    EXPECT_EQ(f.viewpoints, 1);  // the scene's camera
    // Expected: the written (simplified) meshes grouped by (atlas, side), in that order.
    ASSERT_TRUE(baked.is_simplified);
    std::map<std::pair<int, int>, std::vector<const OutputPrimitive*>> groups;
    for (const OutputPrimitive& p : baked.output_meshes()) groups[{p.atlas, p.side}].push_back(&p);
    ASSERT_EQ(f.shapes.size(), groups.size()) << ex;
    // Rounded to the decimals the report states, which must keep within the
    // writers' tolerances (extent / 2^17 and 1/8 texel).
    json rep = json::parse(slurp(out + "/scene.report.json"));
    int pd = rep["outputs"]["vrml"]["position_decimals"], ud = rep["outputs"]["vrml"]["texcoord_decimals"];
    double pos_tol = 0.5 * std::pow(10.0, -pd) * std::sqrt(3.0) + 1e-12, uv_tol = 0.5 * std::pow(10.0, -ud) + 1e-7;
    EXPECT_LE(pos_tol, position_tolerance_m(frame));
    EXPECT_LE(uv_tol, uv_tolerance(baked));
    size_t s = 0;
    for (const auto& kv : groups) {
      const VrmlShape& sh = f.shapes[s++];
      EXPECT_EQ(sh.url, "scene_atlas_0" + std::to_string(kv.first.first) + ".png");
      EXPECT_TRUE(sh.solid);
      EXPECT_TRUE(sh.ccw);
      EXPECT_FALSE(sh.repeat_s);
      EXPECT_FALSE(sh.repeat_t);
      ASSERT_EQ(sh.coord_index.size(), sh.tex_index.size());
      size_t k = 0;
      for (const OutputPrimitive* p : kv.second)
        for (size_t t = 0; t < p->indices.size(); t += 3, k += 4) {
          ASSERT_LT(k + 3, sh.coord_index.size());
          ASSERT_EQ(sh.coord_index[k + 3], -1);
          for (int c = 0; c < 3; ++c) {
            uint32_t v = p->indices[t + c];
            glm::dvec3 got = sh.coords.at(sh.coord_index[k + c]) + f.translation;
            glm::dvec2 uv = sh.texcoords.at(sh.tex_index[k + c]);
            ASSERT_LE(glm::length(got - p->positions_m[v]), pos_tol) << ex;
            // VRML's t axis starts at the image's bottom.
            ASSERT_NEAR(uv.x, p->uv[v].x, uv_tol);
            ASSERT_NEAR(uv.y, 1.0 - p->uv[v].y, uv_tol);
          }
        }
      EXPECT_EQ(k, sh.coord_index.size());
    }
  }
}

TEST(Writers, DracoPrimitivesDecodeToTheEngineResult) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    Scene scene;
    BakedScene baked = bake_example(ex, &scene);
    std::string out = export_example(ex, "", "draco");
    Glb g = parse_glb(slurp(out + "/scene.glb"));
    ASSERT_TRUE(std::find(g.j["extensionsRequired"].begin(), g.j["extensionsRequired"].end(), "KHR_draco_mesh_compression") !=
                g.j["extensionsRequired"].end());
    OutputFrame frame = output_frame(baked);
    double pos_tol = position_tolerance_m(frame);
    // glTF meshes follow the written (simplified) primitives by node, then (atlas, side).
    std::map<int, std::vector<const OutputPrimitive*>> by_node;
    for (const OutputPrimitive& p : baked.output_meshes()) by_node[p.node].push_back(&p);
    size_t mesh = 0, checked = 0;
    for (const auto& kv : by_node) {
      const json& m = g.j["meshes"][mesh++];
      EXPECT_EQ(m["name"], scene.nodes[kv.first].name);
      ASSERT_EQ(m["primitives"].size(), kv.second.size());
      for (size_t i = 0; i < kv.second.size(); ++i) {
        const OutputPrimitive& p = *kv.second[i];
        const json& ext = m["primitives"][i]["extensions"]["KHR_draco_mesh_compression"];
        const json& view = g.j["bufferViews"][ext["bufferView"].get<int>()];
        StatusOr<TexturedMesh> dec = draco_decode(reinterpret_cast<const uint8_t*>(g.bin.data()) + view["byteOffset"].get<size_t>(),
                                                  view["byteLength"], ext["attributes"]["POSITION"], ext["attributes"]["TEXCOORD_0"]);
        ASSERT_TRUE(dec.ok()) << dec.status().message();
        TexturedMesh want;
        for (const glm::dvec3& q : p.positions_m) want.positions.emplace_back(q - frame.origin);
        want.uv = p.uv;
        want.indices = p.indices;
        DecodeError e = compare_meshes(want, dec.value(), pos_tol);
        ASSERT_TRUE(e.matched);
        EXPECT_LE(e.position, pos_tol) << ex;
        EXPECT_LE(e.uv * baked.atlas_sizes[p.atlas], 0.125) << ex << ": within 1/8 texel";
        ++checked;
      }
    }
    EXPECT_EQ(checked, baked.output_meshes().size());
    // The report's figure is the one measured here.
    json rep = json::parse(slurp(out + "/scene.report.json"));
    EXPECT_LE(rep["outputs"]["gltf"]["quantization"]["worst_texcoord_error_texels"].get<double>(), 0.125);
  }
}

TEST(Writers, TinygltfLoadsTheGlbBack) {
  // tinygltf as lumitex builds it decodes no Draco (formats/tinygltf.h says
  // why): it reads the --no-draco glb; lumitex's own reader decodes the Draco
  // one to the same triangles.
  std::string draco = export_example("spot_room", "--formats gltf", "tinygltf_draco");
  std::string out = export_example("spot_room", "--no-draco", "tinygltf");
  ReadOptions shown;
  shown.shown_output = true;
  StatusOr<Scene> a = read_gltf(draco + "/scene.glb", shown), b = read_gltf(out + "/scene.glb", shown);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(a.value().triangle_count(), b.value().triangle_count());
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader([](tinygltf::Image* img, const int, std::string*, std::string*, int, int, const unsigned char* b, int n, void*) {
    img->image.assign(b, b + n);
    return true;
  }, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, out + "/scene.glb")) << err;
  ASSERT_FALSE(model.meshes.empty());
  const tinygltf::Primitive& p = model.meshes[0].primitives[0];
  const tinygltf::Accessor& pos = model.accessors[p.attributes.at("POSITION")];
  EXPECT_GE(pos.bufferView, 0);
  EXPECT_GT(pos.count, 0u);
  EXPECT_EQ(model.materials[0].extensions.count("KHR_materials_unlit"), 1u);
  EXPECT_EQ(model.cameras.size(), 1u);
  // The embedded image is the atlas file, byte for byte.
  EXPECT_EQ(std::string(model.images[0].image.begin(), model.images[0].image.end()), slurp(out + "/scene_atlas_00.png"));
}

TEST(Writers, BothFilesReferenceTheSameAtlases) {
  std::string out = export_example("lit_panel", "--gltf-separate", "separate");
  json g = json::parse(slurp(out + "/scene.gltf"));
  StatusOr<VrmlFile> pv = parse_vrml(slurp(out + "/scene.wrl"));
  ASSERT_TRUE(pv.ok()) << pv.status().message();
  const VrmlFile& v = pv.value();
  std::set<std::string> gl, vr;
  for (const json& im : g["images"]) gl.insert(im["uri"].get<std::string>());
  for (const auto& s : v.shapes) vr.insert(s.url);
  EXPECT_EQ(gl, vr);
  for (const std::string& f : gl) EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  EXPECT_TRUE(fs::exists(out + "/scene.bin"));
}

TEST(Writers, GzipIsThePlainFileCompressed) {
  std::string plain = export_example("lit_panel", "", "plain");
  std::string gz = export_example("lit_panel", "--gzip", "gzip");
  ASSERT_TRUE(fs::exists(gz + "/scene.wrz"));
  EXPECT_FALSE(fs::exists(gz + "/scene.wrl"));
  gzFile f = gzopen((gz + "/scene.wrz").c_str(), "rb");
  ASSERT_TRUE(f);
  std::string text;
  char buf[65536];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0) text.append(buf, n);
  gzclose(f);
  EXPECT_EQ(text, slurp(plain + "/scene.wrl"));
}

TEST(Writers, KhronosValidatorAcceptsEveryGltfOutput) {
  std::string files;
  for (const char* ex : {"spot_room", "lit_panel"}) {
    std::string a = export_example(ex, "--baseline vertex-color --lightmap-scene", "val_glb");
    std::string b = export_example(ex, "--gltf-separate --no-draco --formats gltf", "val_sep");
    files += " " + a + "/scene.glb " + a + "/scene.vertexcolor.glb " + a + "/scene.lightmap.glb " + b + "/scene.gltf";
  }
  std::string log = test::temp_dir("validator") + "/out.txt";
  std::string cmd = "LUMITEX_NPM_TOOLS=" + test::source_path(".npm-tools") + " node " + test::source_path("tests/gltf_validate.js") + files + " > " + log + " 2>&1";
  int rc = std::system(cmd.c_str());
  std::string out = slurp(log);
  EXPECT_EQ(rc, 0) << "glTF-Validator (installed by scripts/test.sh into .npm-tools/) reported:\n" << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 8) << out;  // one line per file: all ran
}

TEST(Writers, Tovrmlx3dReadsTheVrmlWithoutWarnings) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    std::string out = export_example(ex, "", "tovrmlx3d");
    std::string err = out + "/tovrmlx3d.err";
    std::string cmd = "tovrmlx3d " + out + "/scene.wrl --encoding classic > /dev/null 2> " + err;
    int rc = std::system(cmd.c_str());
    EXPECT_EQ(rc, 0) << "tovrmlx3d (Debian package view3dscene, installed by scripts/test.sh)";
    std::string text = slurp(err);
    EXPECT_EQ(text.find("Warning"), std::string::npos) << text;
    fs::remove(err);
  }
}

TEST(Writers, JpegAndWebpAtlases) {
  std::string j = export_example("spot_room", "--image-format jpeg --image-quality 85", "jpeg");
  ASSERT_TRUE(fs::exists(j + "/scene_atlas_00.jpg"));
  StatusOr<VrmlFile> pv = parse_vrml(slurp(j + "/scene.wrl"));
  ASSERT_TRUE(pv.ok()) << pv.status().message();
  const VrmlFile& v = pv.value();
  ASSERT_FALSE(v.shapes.empty());
  EXPECT_EQ(v.shapes[0].url, "scene_atlas_00.jpg");
  Glb g = parse_glb(slurp(j + "/scene.glb"));
  EXPECT_EQ(g.j["images"][0]["mimeType"], "image/jpeg");
  std::string w = export_example("spot_room", "--formats gltf --image-format webp", "webp");
  ASSERT_TRUE(fs::exists(w + "/scene_atlas_00.webp"));
  Glb gw = parse_glb(slurp(w + "/scene.glb"));
  EXPECT_EQ(gw.j["textures"][0]["extensions"]["EXT_texture_webp"]["source"], 0);
  EXPECT_TRUE(std::find(gw.j["extensionsRequired"].begin(), gw.j["extensionsRequired"].end(), "EXT_texture_webp") !=
              gw.j["extensionsRequired"].end());
  // Lossy, but close to the PNG's texels: mean absolute difference in 8-bit levels.
  std::string p = export_example("spot_room", "--formats gltf", "png_ref");
  StatusOr<RgbImage> a = read_image_rgb8(p + "/scene_atlas_00.png"), b = read_image_rgb8(j + "/scene_atlas_00.jpg"),
                     c = read_image_rgb8(w + "/scene_atlas_00.webp");
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  for (const RgbImage* lossy : {&b.value(), &c.value()}) {
    ASSERT_EQ(lossy->pixels.size(), a.value().pixels.size());
    double sum = 0;
    for (size_t i = 0; i < a.value().pixels.size(); ++i) sum += std::abs(int(a.value().pixels[i]) - int(lossy->pixels[i]));
    EXPECT_LT(sum / a.value().pixels.size(), 3.0);
  }
  EXPECT_LT(fs::file_size(j + "/scene_atlas_00.jpg"), fs::file_size(p + "/scene_atlas_00.png"));
  std::string cmd = "LUMITEX_NPM_TOOLS=" + test::source_path(".npm-tools") + " node " + test::source_path("tests/gltf_validate.js") + " " +
                    j + "/scene.glb " + w + "/scene.glb > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

TEST(Writers, OddFileAndObjectNamesGiveFilesEveryReaderOpens) {
  // spot_room with its file, buffer and texture named with a space, '#', '%',
  // '?' and non-ASCII letters (the input's uris percent-encoded, as glTF
  // wants), and node, material and camera names with quotes, braces,
  // backslashes and newlines.
  std::string dir = test::temp_dir("odd_names");
  const std::string stem = "scene #2 100% \xC3\xBCn\xC3\xAF?", bin = "data #1 %.bin", tex = "tiles \xC3\xA9#.png";
  json j = json::parse(std::ifstream(test::source_path("examples/spot_room/scene.gltf")));
  fs::copy_file(test::source_path("examples/spot_room/scene.bin"), dir + "/" + bin);
  fs::copy_file(test::source_path("examples/spot_room/floor_tiles.png"), dir + "/" + tex);
  j["buffers"][0]["uri"] = uri_encode(bin);
  j["images"][0]["uri"] = uri_encode(tex);
  const std::string odd = "say \"hi\" {brace} [list] back\\slash\nnew line # not a comment \xE2\x80\x94 ";
  for (const char* array : {"nodes", "materials", "cameras", "meshes"})
    if (j.contains(array))
      for (size_t i = 0; i < j[array].size(); ++i) j[array][i]["name"] = odd + std::to_string(i);
  std::ofstream(dir + "/" + stem + ".gltf") << j.dump();
  const std::string in = "\"" + dir + "/" + stem + ".gltf\"";
  test::RunResult r = test::run_cli("export " + in + " -o " + dir + "/out --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  test::RunResult rs = test::run_cli("export " + in + " -o " + dir + "/sep --formats gltf --gltf-separate --quiet");
  ASSERT_EQ(rs.exit_code, 0) << rs.err;
  ASSERT_TRUE(fs::exists(dir + "/out/" + stem + "_atlas_00.png"));

  // VRML: the url is the encoded name; tovrmlx3d reads the file without a warning.
  StatusOr<VrmlFile> v = parse_vrml(slurp(dir + "/out/" + stem + ".wrl"));
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_EQ(v.value().shapes[0].url, "scene%20%232%20100%25%20%C3%BCn%C3%AF%3F_atlas_00.png");
  EXPECT_GE(v.value().viewpoints, 1);
  // (tovrmlx3d takes its argument as a URL and cuts it at the '#', even encoded
  // as %23: it reads the file through a plain name.)
  std::string err = dir + "/tovrmlx3d.err";
  fs::create_symlink(stem + ".wrl", dir + "/out/plain.wrl");
  EXPECT_EQ(std::system(("tovrmlx3d " + dir + "/out/plain.wrl --encoding classic > /dev/null 2> " + err).c_str()), 0);
  EXPECT_EQ(slurp(err).find("Warning"), std::string::npos) << slurp(err);

  // glTF: the Khronos validator (which resolves the separate files' uris) finds nothing.
  std::string log = dir + "/validator.txt";
  std::string cmd = "LUMITEX_NPM_TOOLS=" + test::source_path(".npm-tools") + " node " + test::source_path("tests/gltf_validate.js") +
                    " \"" + dir + "/out/" + stem + ".glb\" \"" + dir + "/sep/" + stem + ".gltf\" > " + log + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(log);
  json sep = json::parse(std::ifstream(dir + "/sep/" + stem + ".gltf"));
  EXPECT_EQ(sep["buffers"][0]["uri"], uri_encode(stem + ".bin"));
  EXPECT_EQ(sep["nodes"][0]["name"].get<std::string>().substr(0, odd.size()), odd);

  // lumitex's own readers open both (measure decodes the VRML url, the glTF reader the uris).
  for (const char* out : {"out", "sep"}) {
    test::RunResult m = test::run_cli("measure " + in + " " + dir + "/" + out + " --quiet --samples 2000");
    EXPECT_EQ(m.exit_code, 0) << out << ": " << m.err;
  }
}
