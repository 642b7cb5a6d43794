// Helpers for tests: glTF documents built in memory, scenes built by hand,
// temporary folders and running the CLI.
#pragma once
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporter/scene.h"

namespace lumitex::test {

inline std::string base64(const std::vector<uint8_t>& d) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  for (size_t i = 0; i < d.size(); i += 3) {
    uint32_t v = uint32_t(d[i]) << 16 | (i + 1 < d.size() ? uint32_t(d[i + 1]) << 8 : 0) | (i + 2 < d.size() ? d[i + 2] : 0);
    o += t[v >> 18 & 63];
    o += t[v >> 12 & 63];
    o += i + 1 < d.size() ? t[v >> 6 & 63] : '=';
    o += i + 2 < d.size() ? t[v & 63] : '=';
  }
  return o;
}

// A glTF document with one buffer (embedded as a data URI on save).
struct GltfDoc {
  nlohmann::json j = {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", {{{"nodes", nlohmann::json::array()}}}},
                      {"nodes", nlohmann::json::array()}, {"meshes", nlohmann::json::array()},
                      {"accessors", nlohmann::json::array()}, {"bufferViews", nlohmann::json::array()},
                      {"materials", nlohmann::json::array()}};
  std::vector<uint8_t> bin;

  int view(const void* data, size_t n) {
    while (bin.size() % 4) bin.push_back(0);
    size_t off = bin.size();
    bin.insert(bin.end(), (const uint8_t*)data, (const uint8_t*)data + n);
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", off}, {"byteLength", n}});
    return int(j["bufferViews"].size()) - 1;
  }
  int floats(const std::vector<float>& v, const char* type) {
    int bv = view(v.data(), v.size() * 4);
    int n = std::strcmp(type, "VEC3") == 0 ? 3 : std::strcmp(type, "VEC2") == 0 ? 2 : 1;
    j["accessors"].push_back({{"bufferView", bv}, {"componentType", 5126}, {"type", type}, {"count", v.size() / n}});
    return int(j["accessors"].size()) - 1;
  }
  int indices(const std::vector<uint32_t>& v) {
    int bv = view(v.data(), v.size() * 4);
    j["accessors"].push_back({{"bufferView", bv}, {"componentType", 5125}, {"type", "SCALAR"}, {"count", v.size()}});
    return int(j["accessors"].size()) - 1;
  }
  int material(nlohmann::json m) {
    j["materials"].push_back(std::move(m));
    return int(j["materials"].size()) - 1;
  }
  // A mesh with one primitive and a node that places it; returns the mesh index.
  int mesh(const std::string& name, nlohmann::json attributes, int indices_acc, int material_index, int mode = 4) {
    nlohmann::json prim = {{"attributes", attributes}, {"mode", mode}};
    if (indices_acc >= 0) prim["indices"] = indices_acc;
    if (material_index >= 0) prim["material"] = material_index;
    j["meshes"].push_back({{"name", name}, {"primitives", {prim}}});
    int m = int(j["meshes"].size()) - 1;
    node(name, m);
    return m;
  }
  int node(const std::string& name, int mesh_index, nlohmann::json extra = nlohmann::json::object()) {
    nlohmann::json n = extra;
    n["name"] = name;
    if (mesh_index >= 0) n["mesh"] = mesh_index;
    j["nodes"].push_back(n);
    int id = int(j["nodes"].size()) - 1;
    j["scenes"][0]["nodes"].push_back(id);
    return id;
  }
  std::string save(const std::string& path) {
    nlohmann::json out = j;
    out["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}};
    std::ofstream(path) << out.dump(1);
    return path;
  }
};

// A unit quad (two triangles) in the z = 0 plane, facing +z, with illuminance.
inline int add_quad(GltfDoc& d, const std::string& name, float lux, int material = -1, float size = 1.0f) {
  std::vector<float> pos = {0, 0, 0, size, 0, 0, size, size, 0, 0, size, 0};
  std::vector<float> e = {lux, lux, lux, lux, lux, lux, lux, lux, lux, lux, lux, lux};
  std::vector<float> uv = {0, 1, 1, 1, 1, 0, 0, 0};
  nlohmann::json attrs = {{"POSITION", d.floats(pos, "VEC3")}, {"_ILLUMINANCE_FRONT", d.floats(e, "VEC3")},
                          {"TEXCOORD_0", d.floats(uv, "VEC2")}};
  return d.mesh(name, attrs, d.indices({0, 1, 2, 0, 2, 3}), material);
}

// A fresh empty folder under the test's temporary directory.
inline std::string temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("lumitex_test_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

struct RunResult {
  int exit_code;
  std::string err;
};

// Runs the lumitex binary with arguments (a shell-quoted string), capturing stderr.
inline RunResult run_cli(const std::string& args) {
  std::string errfile = std::filesystem::temp_directory_path() / ("lumitex_cli_" + std::to_string(::getpid()) + ".err");
  std::string cmd = std::string(LUMITEX_BINARY) + " " + args + " 2>" + errfile + " >/dev/null";
  int rc = std::system(cmd.c_str());
  std::ifstream f(errfile);
  std::string err((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::filesystem::remove(errfile);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, err};
}

// A .glb's JSON and BIN chunks (tests read what the writers wrote).
struct Glb {
  nlohmann::json j;
  std::string bin;
};
inline Glb parse_glb(const std::string& bytes) {
  Glb g;
  uint32_t jlen = 0;
  std::memcpy(&jlen, bytes.data() + 12, 4);
  g.j = nlohmann::json::parse(bytes.substr(20, jlen));
  if (bytes.size() > 20 + jlen + 8) {
    uint32_t blen = 0;
    std::memcpy(&blen, bytes.data() + 20 + jlen, 4);
    g.bin = bytes.substr(20 + jlen + 8, blen);
  }
  return g;
}
inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

inline std::string source_path(const std::string& rel) { return std::string(LUMITEX_SOURCE_DIR) + "/" + rel; }

// A scene made by hand: one primitive of the given triangles, uniform material.
inline Scene one_primitive_scene(const std::vector<glm::dvec3>& pos, const std::vector<uint32_t>& idx,
                                 const std::vector<glm::vec3>& front, Material m = Material()) {
  Scene s;
  s.source = "test";
  s.materials.push_back(m);
  s.nodes.push_back(Node{"n"});
  Primitive p;
  p.mesh_name = "m";
  p.mesh = 0; p.primitive = 0; p.node = 0; p.material = 0;
  p.positions_m = pos;
  p.indices = idx;
  p.illuminance_front_lux = front;
  p.illuminance_back_lux.assign(pos.size(), glm::vec3(0.0f));
  s.primitives.push_back(p);
  return s;
}

// Calls f(x, y, b) for every texel centre (x + 0.5, y + 0.5) of an atlas whose
// barycentric coordinates b in the triangle q (atlas texels) are all at least
// `margin`. A triangle with no area in the atlas visits nothing.
template <class F>
void for_each_texel_centre(const glm::dvec2 q[3], double margin, F&& f) {
  const double D = (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[1].y - q[0].y) * (q[2].x - q[0].x);
  if (std::fabs(D) < 1e-9) return;
  glm::dvec2 lo = glm::min(q[0], glm::min(q[1], q[2])), hi = glm::max(q[0], glm::max(q[1], q[2]));
  for (int y = int(lo.y); y <= int(hi.y); ++y)
    for (int x = int(lo.x); x <= int(hi.x); ++x) {
      glm::dvec2 c(x + 0.5, y + 0.5);
      double b[3];
      b[1] = ((c.x - q[0].x) * (q[2].y - q[0].y) - (c.y - q[0].y) * (q[2].x - q[0].x)) / D;
      b[2] = ((q[1].x - q[0].x) * (c.y - q[0].y) - (q[1].y - q[0].y) * (c.x - q[0].x)) / D;
      b[0] = 1 - b[1] - b[2];
      if (b[0] < margin || b[1] < margin || b[2] < margin) continue;
      f(x, y, b);
    }
}

}  // namespace lumitex::test
