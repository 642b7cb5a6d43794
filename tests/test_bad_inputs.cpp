// The bad-input catalogue: malformed or hostile inputs and contradictory options,
// each run through the CLI with the exit code and the message it must produce.
// Nothing may crash or hang, nothing may be written, and every message names
// what is wrong and where.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <chrono>
#include <functional>
#include <thread>

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

#include "tests/test_util.h"

using namespace lumitex;
using test::GltfDoc;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct BadCase {
  const char* name;
  // Writes the input into `dir` and returns the command-line arguments after "export".
  std::function<std::string(const std::string& dir)> make;
  int exit_code;
  std::vector<const char*> message;  // substrings the message must hold
};

json quad(GltfDoc& d, std::vector<float> e = std::vector<float>(12, 100.0f)) {
  std::vector<float> pos = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  return {{"POSITION", d.floats(pos, "VEC3")}, {"_ILLUMINANCE_FRONT", d.floats(e, "VEC3")}};
}

std::string save(GltfDoc& d, const std::string& dir, const std::string& name = "in.gltf") {
  d.save(dir + "/" + name);
  return dir + "/" + name + " -o " + dir + "/out";
}

std::string write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// A valid .glb of one lit quad.
std::string glb_bytes() {
  GltfDoc d;
  test::add_quad(d, "q", 100.0f);
  json j = d.j;
  j["buffers"] = {{{"byteLength", d.bin.size()}}};
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  std::string bin(d.bin.begin(), d.bin.end());
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  return u32(0x46546C67) + u32(2) + u32(uint32_t(28 + text.size() + bin.size())) + u32(uint32_t(text.size())) + u32(0x4E4F534A) + text +
         u32(uint32_t(bin.size())) + u32(0x004E4942) + bin;
}

std::string with_texture(GltfDoc& d, const std::string& uri) {
  d.j["images"] = {{{"uri", uri}}};
  d.j["textures"] = {{{"source", 0}}};
  int m = d.material({{"name", "tiled"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}}}});
  test::add_quad(d, "q", 100.0f, m);
  return "";
}

// A Draco-compressed lit quad (POSITION and _ILLUMINANCE_FRONT encoded by
// Draco's own encoder) as a KHR_draco_mesh_compression primitive; `edit` may
// break the primitive or its accessors before the mesh is added.
std::string draco_case(GltfDoc& g, const std::string& dir, const std::function<void(GltfDoc&, json& prim)>& edit,
                       const std::vector<uint8_t>* bytes = nullptr) {
  const float P[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}};
  const float E[3] = {100, 100, 100};
  draco::TriangleSoupMeshBuilder b;
  b.Start(2);
  int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  int ill = b.AddAttribute(draco::GeometryAttribute::GENERIC, 3, draco::DT_FLOAT32);
  for (int f = 0; f < 2; ++f) {
    b.SetAttributeValuesForFace(pos, draco::FaceIndex(f), P[f][0], P[f][1], P[f][2]);
    b.SetAttributeValuesForFace(ill, draco::FaceIndex(f), E, E, E);
  }
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  draco::Encoder enc;
  draco::EncoderBuffer buf;
  if (!mesh || !enc.EncodeMeshToBuffer(*mesh, &buf).ok()) return "draco-encoding-failed";
  int view = bytes ? g.view(bytes->data(), bytes->size()) : g.view(buf.data(), buf.size());
  size_t n = mesh->num_points();
  int a0 = int(g.j["accessors"].size());
  g.j["accessors"].push_back({{"componentType", 5126}, {"type", "VEC3"}, {"count", n}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}});
  g.j["accessors"].push_back({{"componentType", 5126}, {"type", "VEC3"}, {"count", n}});
  g.j["accessors"].push_back({{"componentType", 5125}, {"type", "SCALAR"}, {"count", 6}});
  json prim = {{"attributes", {{"POSITION", a0}, {"_ILLUMINANCE_FRONT", a0 + 1}}}, {"indices", a0 + 2}, {"mode", 4},
               {"extensions", {{"KHR_draco_mesh_compression", {{"bufferView", view},
                 {"attributes", {{"POSITION", mesh->attribute(pos)->unique_id()}, {"_ILLUMINANCE_FRONT", mesh->attribute(ill)->unique_id()}}}}}}}};
  edit(g, prim);
  g.j["meshes"].push_back({{"name", "compressed"}, {"primitives", {prim}}});
  g.node("compressed", int(g.j["meshes"].size()) - 1);
  g.j["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  g.j["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  return save(g, dir);
}

// A quad whose accessor `which` ("POSITION", "_ILLUMINANCE_FRONT", "indices")
// `edit` changes.
std::string quad_case(const std::string& dir, const char* which, const std::function<void(GltfDoc&, json& acc)>& edit) {
  GltfDoc g;
  json a = quad(g);
  int idx = g.indices({0, 1, 2, 0, 2, 3});
  int target = std::string(which) == "indices" ? idx : int(a[which]);
  edit(g, g.j["accessors"][target]);
  g.mesh("m", a, idx, -1);
  return save(g, dir);
}

// A sparse substitution on the quad's illuminance: indices (uint32) and values.
std::string sparse_case(const std::string& dir, std::vector<uint32_t> at, size_t values) {
  GltfDoc g;
  json a = quad(g);
  int ai = a["_ILLUMINANCE_FRONT"];
  int iv = g.view(at.data(), at.size() * 4);
  std::vector<float> v(values * 3, 500.0f);
  int vv = g.view(v.data(), v.size() * 4);
  g.j["accessors"][ai]["sparse"] = {{"count", at.size()}, {"indices", {{"bufferView", iv}, {"componentType", 5125}}},
                                    {"values", {{"bufferView", vv}}}};
  g.mesh("m", a, g.indices({0, 1, 2}), -1);
  return save(g, dir);
}

// A textured quad whose image, texture or sampler `edit` changes.
std::string texture_case(const std::string& dir, const std::function<void(GltfDoc&)>& edit) {
  GltfDoc g;
  std::ifstream png(test::source_path("examples/lit_panel/panel_print.png"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(png)), std::istreambuf_iterator<char>());
  int view = g.view(bytes.data(), bytes.size());
  g.j["images"] = {{{"bufferView", view}, {"mimeType", "image/png"}}};
  g.j["samplers"] = {{{"wrapS", 10497}, {"wrapT", 10497}}};
  g.j["textures"] = {{{"source", 0}, {"sampler", 0}}};
  int m = g.material({{"name", "printed"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}}}});
  test::add_quad(g, "q", 100.0f, m);
  edit(g);
  return save(g, dir);
}

std::vector<BadCase> catalogue() {
  return {
      {"empty file", [](const std::string& d) { write(d + "/in.gltf", ""); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "empty"}},
      {"a folder named like a glTF file", [](const std::string& d) { fs::create_directories(d + "/in.gltf"); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "is a folder"}},
      {"truncated glb", [](const std::string& d) { std::string b = glb_bytes(); write(d + "/in.glb", b.substr(0, b.size() / 2)); return d + "/in.glb -o " + d + "/out"; }, 1, {"in.glb", "cannot be read as glTF"}},
      {"glb chunk length past the end", [](const std::string& d) { std::string b = glb_bytes(); uint32_t big = 1u << 30; std::memcpy(&b[12], &big, 4); write(d + "/in.glb", b); return d + "/in.glb -o " + d + "/out"; }, 1, {"in.glb"}},
      {"glb JSON chunk is not JSON", [](const std::string& d) { std::string b = glb_bytes(); for (int i = 20; i < 40; ++i) b[i] = '#'; write(d + "/in.glb", b); return d + "/in.glb -o " + d + "/out"; }, 1, {"in.glb", "cannot be read as glTF"}},
      {"glb with a wrong version", [](const std::string& d) { std::string b = glb_bytes(); b[4] = 1; write(d + "/in.glb", b); return d + "/in.glb -o " + d + "/out"; }, 1, {"in.glb", "container version 1"}},
      {"JSON that is not glTF", [](const std::string& d) { write(d + "/in.gltf", "{\"hello\": \"world\"}"); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "cannot be read as glTF"}},
      {"JSON syntax error", [](const std::string& d) { write(d + "/in.gltf", "{\"asset\": {\"version\": \"2.0\""); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "cannot be read as glTF"}},
      {"not a glTF file name", [](const std::string& d) { write(d + "/in.obj", "v 0 0 0"); return d + "/in.obj -o " + d + "/out"; }, 1, {"in.obj", "not a .gltf or .glb"}},
      {"missing input", [](const std::string& d) { return d + "/nothing.gltf -o " + d + "/out"; }, 1, {"nothing.gltf", "cannot be opened"}},
      {"accessor past its buffer", [](const std::string& d) { GltfDoc g; json a = quad(g); g.j["accessors"][int(a["POSITION"])]["count"] = 5000; g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "POSITION", "past the end of its buffer"}},
      {"absurd accessor count", [](const std::string& d) { GltfDoc g; json a = quad(g); g.j["accessors"][int(a["POSITION"])]["count"] = 4000000000000.0; g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"in.gltf", "--max-memory"}},
      {"buffer view past its buffer", [](const std::string& d) { GltfDoc g; json a = quad(g); g.j["bufferViews"][0]["byteLength"] = 100000; g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"in.gltf"}},
      {"illuminance of the wrong component type", [](const std::string& d) { GltfDoc g; json a = quad(g); g.j["accessors"][int(a["_ILLUMINANCE_FRONT"])]["componentType"] = 5125; g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT must be VEC3 FLOAT"}},
      {"illuminance of the wrong type", [](const std::string& d) { GltfDoc g; json a = quad(g); a["_ILLUMINANCE_FRONT"] = g.floats(std::vector<float>(8, 1.0f), "VEC2"); g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT", "expected 3"}},
      {"float indices", [](const std::string& d) { GltfDoc g; json a = quad(g); int ia = g.floats({0, 1, 2}, "SCALAR"); g.mesh("m", a, ia, -1); return save(g, d); }, 1, {"mesh 'm'", "indices must be unsigned integers"}},
      {"index out of range", [](const std::string& d) { GltfDoc g; g.mesh("m", quad(g), g.indices({0, 1, 9}), -1); return save(g, d); }, 1, {"mesh 'm'", "primitive 0", "index 9 at position 2"}},
      {"indices not a whole number of triangles", [](const std::string& d) { GltfDoc g; g.mesh("m", quad(g), g.indices({0, 1, 2, 3}), -1); return save(g, d); }, 1, {"mesh 'm'", "not a whole number of triangles"}},
      {"illuminance count differs from POSITION", [](const std::string& d) { GltfDoc g; json a = quad(g); a["_ILLUMINANCE_FRONT"] = g.floats(std::vector<float>(9, 1.0f), "VEC3"); g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT has 3 elements, POSITION 4"}},
      {"negative illuminance noise", [](const std::string& d) { GltfDoc g; json a = quad(g); std::vector<float> e(12, 1.0f); e[7] = -2.0f; a["_ILLUMINANCE_FRONT_SIGMA"] = g.floats(e, "VEC3"); g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT_SIGMA of vertex 2", ">= 0 lux"}},
      {"illuminance noise count differs from POSITION", [](const std::string& d) { GltfDoc g; json a = quad(g); a["_ILLUMINANCE_BACK_SIGMA"] = g.floats(std::vector<float>(9, 1.0f), "VEC3"); g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_BACK_SIGMA has 3 elements, POSITION 4"}},
      {"illuminance noise of the wrong type", [](const std::string& d) { GltfDoc g; json a = quad(g); a["_ILLUMINANCE_FRONT_SIGMA"] = g.floats(std::vector<float>(8, 1.0f), "VEC2"); g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT_SIGMA", "expected 3"}},
      {"NaN illuminance", [](const std::string& d) { GltfDoc g; std::vector<float> e(12, 1.0f); e[4] = std::nanf(""); g.mesh("m", quad(g, e), g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT of vertex 1", "finite"}},
      {"infinite illuminance", [](const std::string& d) { GltfDoc g; std::vector<float> e(12, 1.0f); e[9] = INFINITY; g.mesh("m", quad(g, e), g.indices({0, 1, 2, 0, 2, 3}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT of vertex 3"}},
      {"negative illuminance", [](const std::string& d) { GltfDoc g; std::vector<float> e(12, 1.0f); e[0] = -0.5f; g.mesh("m", quad(g, e), g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT of vertex 0", ">= 0 lux"}},
      {"non-finite position", [](const std::string& d) { GltfDoc g; json a = {{"POSITION", g.floats({0, 0, 0, 1, NAN, 0, 1, 1, 0}, "VEC3")}, {"_ILLUMINANCE_FRONT", g.floats(std::vector<float>(9, 1.0f), "VEC3")}}; g.mesh("m", a, -1, -1); return save(g, d); }, 1, {"mesh 'm'", "POSITION of vertex 1 is not finite"}},
      {"no POSITION", [](const std::string& d) { GltfDoc g; g.mesh("m", {{"_ILLUMINANCE_FRONT", g.floats(std::vector<float>(9, 1.0f), "VEC3")}}, -1, -1); return save(g, d); }, 1, {"mesh 'm'", "no POSITION"}},
      {"no illuminance", [](const std::string& d) { GltfDoc g; g.mesh("m", {{"POSITION", g.floats(std::vector<float>(9, 1.0f), "VEC3")}}, -1, -1); return save(g, d); }, 1, {"mesh 'm'", "no _ILLUMINANCE_FRONT"}},
      // glTF 2.0's rules on buffer views and accessors (the Khronos validator's issue codes in brackets).
      {"byteStride not a multiple of 4 [BUFFER_VIEW_INVALID_BYTE_STRIDE]", [](const std::string& d) { return quad_case(d, "POSITION", [](GltfDoc& g, json& a) { g.j["bufferViews"][int(a["bufferView"])]["byteStride"] = 14; }); }, 1, {"in.gltf", "byteStride", "multiple of 4"}},
      {"byteStride below the element size [BUFFER_VIEW_TOO_SMALL_STRIDE]", [](const std::string& d) { return quad_case(d, "POSITION", [](GltfDoc& g, json& a) { g.j["bufferViews"][int(a["bufferView"])]["byteStride"] = 8; }); }, 1, {"mesh 'm'", "byteStride 8", "less than an element's 12 bytes"}},
      {"indices in a strided buffer view [MESH_PRIMITIVE_INDICES_ACCESSOR_WITH_BYTESTRIDE]", [](const std::string& d) { return quad_case(d, "indices", [](GltfDoc& g, json& a) { g.j["bufferViews"][int(a["bufferView"])]["byteStride"] = 4; }); }, 1, {"mesh 'm'", "indices' buffer view has a byteStride"}},
      {"accessor offset not aligned [ACCESSOR_TOTAL_OFFSET_ALIGNMENT]", [](const std::string& d) { return quad_case(d, "_ILLUMINANCE_FRONT", [](GltfDoc&, json& a) { a["byteOffset"] = 2; a["count"] = 3; }); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT", "not a multiple of its component size 4"}},
      {"accessor count 0", [](const std::string& d) { return quad_case(d, "POSITION", [](GltfDoc&, json& a) { a["count"] = 0; }); }, 1, {"mesh 'm'", "POSITION", "count 0"}},
      {"normalized float accessor [ACCESSOR_NORMALIZED_INVALID]", [](const std::string& d) { return quad_case(d, "_ILLUMINANCE_FRONT", [](GltfDoc&, json& a) { a["normalized"] = true; }); }, 1, {"mesh 'm'", "_ILLUMINANCE_FRONT", "is normalized"}},
      {"component type INT, not glTF 2.0", [](const std::string& d) { return quad_case(d, "indices", [](GltfDoc&, json& a) { a["componentType"] = 5124; }); }, 1, {"mesh 'm'", "component type 5124"}},
      {"component type DOUBLE, not glTF 2.0", [](const std::string& d) { return quad_case(d, "_ILLUMINANCE_FRONT", [](GltfDoc&, json& a) { a["componentType"] = 5130; a["count"] = 2; }); }, 1, {"mesh 'm'", "component type 5130"}},
      {"integer positions without KHR_mesh_quantization", [](const std::string& d) { return quad_case(d, "POSITION", [](GltfDoc&, json& a) { a["componentType"] = 5123; a["normalized"] = true; a["count"] = 2; }); }, 1, {"mesh 'm'", "POSITION must be VEC3 FLOAT", "KHR_mesh_quantization"}},
      {"unnormalized byte texture coordinates [MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_INVALID_FORMAT]", [](const std::string& d) { GltfDoc g; json a = quad(g); std::vector<uint8_t> uv = {0, 1, 1, 1, 1, 0, 0, 0}; int v = g.view(uv.data(), uv.size()); g.j["accessors"].push_back({{"bufferView", v}, {"componentType", 5121}, {"type", "VEC2"}, {"count", 4}}); a["TEXCOORD_0"] = int(g.j["accessors"].size()) - 1; g.mesh("m", a, g.indices({0, 1, 2}), -1); return save(g, d); }, 1, {"mesh 'm'", "TEXCOORD_0 must be FLOAT or normalized"}},
      {"primitive-restart index [ACCESSOR_INDEX_PRIMITIVE_RESTART]", [](const std::string& d) { GltfDoc g; json a = quad(g); std::vector<uint8_t> ix = {0, 1, 255, 0}; int v = g.view(ix.data(), ix.size()); g.j["accessors"].push_back({{"bufferView", v}, {"componentType", 5121}, {"type", "SCALAR"}, {"count", 3}}); g.mesh("m", a, int(g.j["accessors"].size()) - 1, -1); return save(g, d); }, 1, {"mesh 'm'", "index 255 at position 2", "primitive-restart"}},
      // Sparse accessors are read; their rules hold.
      {"sparse indices that do not increase [ACCESSOR_SPARSE_INDICES_NON_INCREASING]", [](const std::string& d) { return sparse_case(d, {2, 1}, 2); }, 1, {"mesh 'm'", "sparse substitution", "index 1 at position 1 does not increase"}},
      {"sparse index beyond the count [ACCESSOR_SPARSE_INDEX_OOB]", [](const std::string& d) { return sparse_case(d, {1, 4}, 2); }, 1, {"mesh 'm'", "index 4 at position 1 is not below the accessor's count"}},
      {"sparse values past their buffer view", [](const std::string& d) { return sparse_case(d, {0, 1, 2}, 2); }, 1, {"mesh 'm'", "sparse substitution (3 elements) reaches past the end"}},
      {"sparse count above the accessor's", [](const std::string& d) { return sparse_case(d, {0, 1, 2, 3, 4}, 5); }, 1, {"mesh 'm'", "sparse substitution has count 5"}},
      // Nodes.
      {"node with a matrix and a translation [NODE_MATRIX_TRS]", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; g.j["nodes"][0]["translation"] = {1, 0, 0}; return save(g, d); }, 1, {"node 'q' (0)", "both a matrix and translation"}},
      {"rotation not a unit quaternion [ROTATION_NON_UNIT]", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["nodes"][0]["rotation"] = {0, 0, 0, 2}; return save(g, d); }, 1, {"node 'q' (0)", "not a unit quaternion"}},
      {"projective node matrix [NODE_MATRIX_NON_TRS]", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["nodes"][0]["matrix"] = {1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; return save(g, d); }, 1, {"node 'q' (0)", "not an affine transform"}},
      {"node with two parents [NODE_PARENT_OVERRIDE]", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); int a = g.node("a", -1); int b = g.node("b", -1); g.j["nodes"][a]["children"] = {0}; g.j["nodes"][b]["children"] = {0}; g.j["scenes"][0]["nodes"] = {a, b}; return save(g, d); }, 1, {"node 0 is a child of nodes 1 and 2", "one parent"}},
      {"scene lists a child node [SCENE_NON_ROOT_NODE]", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); int a = g.node("a", -1); g.j["nodes"][a]["children"] = {0}; return save(g, d); }, 1, {"the scene lists node 0, which is a child of node 1"}},
      {"skinned mesh", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); int j = g.node("joint", -1); g.j["skins"] = {{{"joints", {j}}}}; g.j["nodes"][0]["skin"] = 0; return save(g, d); }, 1, {"node 'q' (0)", "skinned", "apply the pose"}},
      {"morph targets with weights", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); int t = g.floats(std::vector<float>(12, 0.1f), "VEC3"); g.j["meshes"][0]["primitives"][0]["targets"] = {{{"POSITION", t}}}; g.j["meshes"][0]["weights"] = {0.5}; return save(g, d); }, 1, {"node 'q' (0)", "morph-target weights", "shape keys"}},
      {"mesh with no primitives", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["meshes"].push_back({{"name", "hollow"}, {"primitives", json::array()}}); g.node("hollow", 1); return save(g, d); }, 1, {"in.gltf"}},
      // Images, textures, samplers, materials.
      {"sampler with an unknown wrap mode", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["samplers"][0]["wrapS"] = 12345; }); }, 1, {"sampler 0", "wrap mode 12345"}},
      {"sampler with an unknown minFilter", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["samplers"][0]["minFilter"] = 9990; }); }, 1, {"sampler 0", "minFilter 9990"}},
      {"texture naming a sampler that does not exist", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["textures"][0]["sampler"] = 3; }); }, 1, {"material 'printed'", "names sampler 3, which does not exist"}},
      {"image with a uri and a bufferView", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["images"][0]["uri"] = "print.png"; }); }, 1, {"in.gltf", "Only one of `bufferView` or `uri`"}},
      {"image in a bufferView without a mimeType", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["images"][0].erase("mimeType"); }); }, 1, {"image 'image 0' (0)", "without a mimeType"}},
      {"image of an unknown mimeType", [](const std::string& d) { return texture_case(d, [](GltfDoc& g) { g.j["images"][0]["mimeType"] = "image/gif"; }); }, 1, {"mimeType 'image/gif'"}},
      {"base colour above 1", [](const std::string& d) { GltfDoc g; int m = g.material({{"name", "bright"}, {"pbrMetallicRoughness", {{"baseColorFactor", {1.5, 1, 1, 1}}, {"metallicFactor", 0}}}}); test::add_quad(g, "q", 100.0f, m); return save(g, d); }, 1, {"material 'bright'", "baseColorFactor and emissiveFactor components must lie in [0, 1]"}},
      {"emissive factor above 1", [](const std::string& d) { GltfDoc g; int m = g.material({{"name", "lamp"}, {"emissiveFactor", {40, 40, 40}}}); test::add_quad(g, "q", 100.0f, m); return save(g, d); }, 1, {"material 'lamp'", "KHR_materials_emissive_strength"}},
      // KHR_draco_mesh_compression: decoded by lumitex, never a silent fallback.
      {"Draco data that does not decode", [](const std::string& d) { GltfDoc g; std::vector<uint8_t> junk(64, 0x5a); return draco_case(g, d, [](GltfDoc&, json&) {}, &junk); }, 1, {"mesh 'compressed'", "KHR_draco_mesh_compression data does not decode"}},
      {"Draco attribute id the data lacks", [](const std::string& d) { GltfDoc g; return draco_case(g, d, [](GltfDoc&, json& p) { p["extensions"]["KHR_draco_mesh_compression"]["attributes"]["_ILLUMINANCE_FRONT"] = 7; }); }, 1, {"mesh 'compressed'", "names Draco attribute id 7"}},
      {"Draco accessor count that disagrees", [](const std::string& d) { GltfDoc g; return draco_case(g, d, [](GltfDoc& gg, json& p) { gg.j["accessors"][int(p["attributes"]["POSITION"])]["count"] = 9; }); }, 1, {"mesh 'compressed'", "declares 9 vertices, the data decodes to 4"}},
      {"Draco on a triangle strip", [](const std::string& d) { GltfDoc g; return draco_case(g, d, [](GltfDoc&, json& p) { p["mode"] = 5; }); }, 1, {"mesh 'compressed'", "not a triangle list"}},
      {"Draco naming an attribute the primitive lacks", [](const std::string& d) { GltfDoc g; return draco_case(g, d, [](GltfDoc&, json& p) { p["extensions"]["KHR_draco_mesh_compression"]["attributes"]["TEXCOORD_0"] = 0; }); }, 1, {"mesh 'compressed'", "names attribute TEXCOORD_0, which the primitive does not have"}},
      {"Draco buffer view past its buffer", [](const std::string& d) { GltfDoc g; return draco_case(g, d, [](GltfDoc& gg, json& p) { gg.j["bufferViews"][int(p["extensions"]["KHR_draco_mesh_compression"]["bufferView"])]["byteLength"] = 1 << 20; }); }, 1, {"in.gltf"}},
      {"missing image", [](const std::string& d) { GltfDoc g; with_texture(g, "tiles.png"); return save(g, d); }, 1, {"tiles.png"}},
      {"corrupt image", [](const std::string& d) { write(d + "/tiles.png", "\x89PNG\r\n\x1a\n garbage garbage"); GltfDoc g; with_texture(g, "tiles.png"); return save(g, d); }, 1, {"tiles.png", "cannot be decoded"}},
      {"image that is not an image", [](const std::string& d) { write(d + "/tiles.png", "hello"); GltfDoc g; with_texture(g, "tiles.png"); return save(g, d); }, 1, {"tiles.png", "not a PNG, JPEG or WebP"}},
      {"URI escaping the input's folder", [](const std::string& d) { GltfDoc g; with_texture(g, "../secret.png"); return save(g, d); }, 1, {"images[0] uri '../secret.png'", "leaves the input's folder"}},
      {"absolute path URI", [](const std::string& d) { GltfDoc g; with_texture(g, "/etc/passwd"); return save(g, d); }, 1, {"images[0] uri '/etc/passwd'", "absolute path"}},
      {"URL", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.save(d + "/in.gltf"); json f = json::parse(std::ifstream(d + "/in.gltf")); f["buffers"][0]["uri"] = "http://example.com/scene.bin"; std::ofstream(d + "/in.gltf") << f.dump(); return d + "/in.gltf -o " + d + "/out"; }, 1, {"buffers[0] uri 'http://example.com/scene.bin'", "URL"}},
      {"missing buffer file", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.save(d + "/in.gltf"); json f = json::parse(std::ifstream(d + "/in.gltf")); f["buffers"][0]["uri"] = "scene.bin"; std::ofstream(d + "/in.gltf") << f.dump(); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "scene.bin"}},
      {"mesh used by two nodes", [](const std::string& d) { GltfDoc g; int m = test::add_quad(g, "shared", 100.0f); g.node("copy", m); return save(g, d); }, 1, {"mesh 'shared'", "used by nodes 0 and 1"}},
      {"zero triangles", [](const std::string& d) { GltfDoc g; g.mesh("dots", quad(g), -1, -1, 0); return save(g, d); }, 1, {"no triangles"}},
      {"empty scene", [](const std::string& d) { write(d + "/in.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 0, \"scenes\": [{\"nodes\": []}]}"); return d + "/in.gltf -o " + d + "/out"; }, 1, {"in.gltf", "no triangles"}},
      {"glTF 1.0 asset", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["asset"]["version"] = "1.0"; return save(g, d); }, 1, {"in.gltf", "version"}},
      {"only degenerate triangles", [](const std::string& d) { GltfDoc g; json a = {{"POSITION", g.floats({0, 0, 0, 1, 1, 1, 2, 2, 2}, "VEC3")}, {"_ILLUMINANCE_FRONT", g.floats(std::vector<float>(9, 1.0f), "VEC3")}}; g.mesh("line", a, -1, -1); return save(g, d); }, 1, {"no triangle with area"}},
      {"unsupported required extension", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["extensionsUsed"] = {"EXT_mesh_gpu_instancing"}; g.j["extensionsRequired"] = {"EXT_mesh_gpu_instancing"}; return save(g, d); }, 1, {"requires extension EXT_mesh_gpu_instancing"}},
      {"node that is its own ancestor", [](const std::string& d) { GltfDoc g; test::add_quad(g, "q", 100.0f); g.j["nodes"][0]["children"] = {0}; return save(g, d); }, 1, {"in.gltf"}},
      {"material index out of range", [](const std::string& d) { GltfDoc g; g.mesh("m", quad(g), g.indices({0, 1, 2}), 7); return save(g, d); }, 1, {"in.gltf"}},
      {"kd above 1", [](const std::string& d) { GltfDoc g; int m = g.material({{"name", "glow"}, {"extras", {{"lumitex", {{"kd", 1.5}}}}}}); test::add_quad(g, "q", 100.0f, m); return save(g, d); }, 1, {"material 'glow'", "kd and ktd must lie in [0, 1]"}},
      {"texture on TEXCOORD_1", [](const std::string& d) { GltfDoc g; write(d + "/t.png", ""); g.j["images"] = {{{"uri", "t.png"}}}; g.j["textures"] = {{{"source", 0}}}; int m = g.material({{"name", "lm"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}, {"texCoord", 1}}}}}}); test::add_quad(g, "q", 100.0f, m); return save(g, d); }, 1, {"material 'lm'", "TEXCOORD_1", "TEXCOORD_0 only"}},
      {"declared sizes above --max-memory", [](const std::string& d) { return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --max-memory 0.001"; }, 1, {"scene.gltf", "more than --max-memory"}},
      {"contradictory options: table without false colour", [](const std::string& d) { return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --false-color-table t.txt"; }, 2, {"--false-color-table needs --false-color"}},
      {"contradictory options: webp with VRML", [](const std::string& d) { return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --image-format webp"; }, 2, {"VRML97 browsers read PNG and JPEG"}},
      {"Draco bits too few to keep the triangles", [](const std::string& d) { return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --formats gltf --draco-bits 8,8"; }, 3, {"out/scene.glb: Draco changed the mesh's triangles", "at 8 position bits", "--draco-bits more"}},
      {"unknown option", [](const std::string& d) { return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --colour"; }, 2, {"unknown option --colour"}},
      {"bad false-colour table", [](const std::string& d) { write(d + "/t.txt", "0 0 0 0\n10 300 0 0\n"); return test::source_path("examples/spot_room/scene.gltf") + " -o " + d + "/out --false-color luminance --false-color-table " + d + "/t.txt"; }, 1, {"t.txt:2", "0..255"}},
  };
}

}  // namespace

TEST(BadInputs, CatalogueHasClearErrorsAndNoOutput) {
  std::vector<BadCase> cases = catalogue();
  ASSERT_GE(cases.size(), 70u);
  int i = 0;
  for (const BadCase& c : cases) {
    std::string dir = test::temp_dir("bad_" + std::to_string(i++));
    std::string args = c.make(dir);
    test::RunResult r = test::run_cli("export " + args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.name << ": " << r.err;
    for (const char* part : c.message) EXPECT_NE(r.err.find(part), std::string::npos) << c.name << ": '" << part << "' not in: " << r.err;
    EXPECT_NE(r.err.find("lumitex: "), std::string::npos) << c.name;
    EXPECT_EQ(r.err.find("Assertion"), std::string::npos) << c.name;
    EXPECT_EQ(r.err.find(".lumitex-tmp"), std::string::npos) << c.name << ": names the temporary folder: " << r.err;
    EXPECT_FALSE(fs::exists(dir + "/out")) << c.name << ": left output behind";
  }
}

TEST(BadInputs, OutputThatWouldReplaceAnInputIsRefused) {
  // The input's texture is named like an atlas and the output folder is the
  // input's folder: refused, nothing replaced.
  std::string dir = test::temp_dir("overwrite");
  fs::copy_file(test::source_path("examples/spot_room/floor_tiles.png"), dir + "/scene_atlas_00.png");
  json j = json::parse(std::ifstream(test::source_path("examples/spot_room/scene.gltf")));
  j["images"][0]["uri"] = "scene_atlas_00.png";
  fs::copy_file(test::source_path("examples/spot_room/scene.bin"), dir + "/scene.bin");
  std::ofstream(dir + "/scene.gltf") << j.dump();
  auto before = fs::file_size(dir + "/scene_atlas_00.png");
  test::RunResult r = test::run_cli("export " + dir + "/scene.gltf -o " + dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("would overwrite an input"), std::string::npos) << r.err;
  EXPECT_EQ(fs::file_size(dir + "/scene_atlas_00.png"), before);
  EXPECT_FALSE(fs::exists(dir + "/scene.wrl"));
  EXPECT_FALSE(fs::exists(dir + "/scene.report.json"));
}

TEST(BadInputs, OutputThatIsAHardLinkToAnInputIsRefused) {
  // The same file under another name: the output folder already holds a hard
  // link to the input's texture, named like an atlas. Refused by the file's
  // identity, not its name, and nothing replaced.
  std::string dir = test::temp_dir("overwrite_link");
  fs::create_directories(dir + "/out");
  fs::copy_file(test::source_path("examples/spot_room/floor_tiles.png"), dir + "/tiles.png");
  fs::create_hard_link(dir + "/tiles.png", dir + "/out/scene_atlas_00.png");
  json j = json::parse(std::ifstream(test::source_path("examples/spot_room/scene.gltf")));
  j["images"][0]["uri"] = "tiles.png";
  fs::copy_file(test::source_path("examples/spot_room/scene.bin"), dir + "/scene.bin");
  std::ofstream(dir + "/scene.gltf") << j.dump();
  auto before = fs::file_size(dir + "/tiles.png");
  test::RunResult r = test::run_cli("export " + dir + "/scene.gltf -o " + dir + "/out");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("scene_atlas_00.png would overwrite an input"), std::string::npos) << r.err;
  EXPECT_EQ(fs::file_size(dir + "/tiles.png"), before);
  EXPECT_EQ(fs::hard_link_count(dir + "/tiles.png"), 2u);
  EXPECT_FALSE(fs::exists(dir + "/out/scene.wrl"));
}

TEST(BadInputs, AllowOutsideUrisReadsAParentFolder) {
  std::string dir = test::temp_dir("outside");
  fs::create_directories(dir + "/sub");
  fs::copy_file(test::source_path("examples/spot_room/floor_tiles.png"), dir + "/tiles.png");
  GltfDoc g;
  with_texture(g, "../tiles.png");
  g.save(dir + "/sub/in.gltf");
  EXPECT_EQ(test::run_cli("export " + dir + "/sub/in.gltf -o " + dir + "/out --quiet").exit_code, 1);
  test::RunResult ok = test::run_cli("export " + dir + "/sub/in.gltf -o " + dir + "/out --quiet --allow-outside-uris");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST(BadInputs, InterruptLeavesTheFolderAsItWas) {
  // A long export (dense texels, many atlases), interrupted once its temporary
  // folder exists.
  std::string dir = test::temp_dir("interrupt");
  fs::create_directories(dir + "/out");
  std::ofstream(dir + "/out/keep.txt") << "mine";
  std::string cmd = std::string(LUMITEX_BINARY) + " export " + test::source_path("examples/spot_room/scene.gltf") + " -o " + dir +
                    "/out --texels-per-metre 900 --max-texels-per-metre 900 --atlas-size 1024 --quiet 2> " + dir + "/err.txt & echo $! > " +
                    dir + "/pid.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::string pid;
  bool saw_tmp = false;
  for (int i = 0; i < 400 && !saw_tmp; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    for (auto& e : fs::directory_iterator(dir + "/out"))
      if (e.path().filename().string().rfind(".lumitex-tmp-", 0) == 0) saw_tmp = true;
  }
  std::ifstream(dir + "/pid.txt") >> pid;
  ASSERT_TRUE(saw_tmp) << "the export never started writing";
  ASSERT_EQ(std::system(("kill -INT " + pid).c_str()), 0);
  for (int i = 0; i < 400 && std::system(("kill -0 " + pid + " 2>/dev/null").c_str()) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  std::vector<std::string> left;
  for (auto& e : fs::directory_iterator(dir + "/out")) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"keep.txt"});
  std::ifstream ef(dir + "/err.txt");
  std::string err((std::istreambuf_iterator<char>(ef)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
}

namespace {

std::vector<std::string> listing(const std::string& dir) {
  std::vector<std::string> out;
  for (auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(BadInputs, FileSizeLimitEndsInExitThreeAndLeavesTheFolderAsItWas) {
  // ulimit -f (RLIMIT_FSIZE): without SIGXFSZ ignored the kernel kills the
  // process mid-write and the temporary folder stays behind. Limits in KiB:
  // the atlas (353 KiB) fails; the atlas fits and the VRML file (503 KiB) fails.
  std::string dir = test::temp_dir("fsize");
  fs::create_directories(dir + "/out");
  std::ofstream(dir + "/out/keep.txt") << "mine";
  for (const char* limit : {"16", "400"}) {
    SCOPED_TRACE(limit);
    std::string err = dir + "/err.txt";
    std::string cmd = std::string("bash -c 'ulimit -f ") + limit + "; exec " + LUMITEX_BINARY + " export " +
                      test::source_path("examples/spot_room/scene.gltf") + " -o " + dir + "/out --quiet --no-simplify' 2> " + err;
    int rc = std::system(cmd.c_str());
    std::string text = test::slurp(err);
    ASSERT_TRUE(WIFEXITED(rc)) << "killed by a signal: " << text;
    EXPECT_EQ(WEXITSTATUS(rc), 3) << text;
    EXPECT_NE(text.find(dir + "/out/scene"), std::string::npos) << "names the file: " << text;
    EXPECT_NE(text.find("File too large"), std::string::npos) << "says why: " << text;
    EXPECT_EQ(text.find(".lumitex-tmp"), std::string::npos) << text;
    EXPECT_EQ(listing(dir + "/out"), std::vector<std::string>{"keep.txt"});
  }
}

TEST(BadInputs, FullFilesystemEndsInExitThreeAndLeavesTheFolderAsItWas) {
  // A 256 KiB tmpfs as the output folder, where the machine allows mounting one.
  std::string dir = test::temp_dir("fullfs");
  fs::create_directories(dir + "/out");
  if (std::system(("mount -t tmpfs -o size=256k lumitex-test " + dir + "/out 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount permission): the full-disk case is not run";
  std::ofstream(dir + "/out/keep.txt") << "mine";
  test::RunResult r = test::run_cli("export " + test::source_path("examples/spot_room/scene.gltf") + " -o " + dir + "/out --quiet");
  std::vector<std::string> left = listing(dir + "/out");
  EXPECT_EQ(std::system(("umount " + dir + "/out").c_str()), 0);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find(dir + "/out/scene"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(left, std::vector<std::string>{"keep.txt"});
}
