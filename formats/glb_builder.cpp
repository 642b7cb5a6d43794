#include "formats/glb_builder.h"

#include "formats/uri.h"

#include "formats/output_dir.h"

#include <algorithm>
#include <cstring>
#include <fstream>

namespace lumitex {

using nlohmann::ordered_json;

GltfBuilder::GltfBuilder() {
  j_["asset"] = {{"version", "2.0"}, {"generator", "lumitex 0.1.0"}};
}

int GltfBuilder::add(const char* array, ordered_json item) {
  ordered_json& a = j_[array];
  if (a.is_null()) a = ordered_json::array();
  a.push_back(std::move(item));
  return int(a.size()) - 1;
}

void GltfBuilder::use_extension(const std::string& name, bool required) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (std::string(key) == "extensionsRequired" && !required) continue;
    ordered_json& a = j_[key];
    if (a.is_null()) a = ordered_json::array();
    if (std::find(a.begin(), a.end(), name) == a.end()) a.push_back(name);
  }
}

int GltfBuilder::add_view(const void* data, size_t bytes, int target) {
  while (bin_.size() % 4) bin_.push_back(0);
  ordered_json v = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes}};
  if (target) v["target"] = target;
  bin_.insert(bin_.end(), (const uint8_t*)data, (const uint8_t*)data + bytes);
  return add("bufferViews", v);
}

int GltfBuilder::add_floats(const std::vector<float>& values, int n, bool min_max, int target) {
  int view = add_view(values.data(), values.size() * sizeof(float), target);
  const char* type = n == 2 ? "VEC2" : n == 3 ? "VEC3" : "VEC4";
  ordered_json a = {{"bufferView", view}, {"componentType", 5126}, {"count", values.size() / n}, {"type", type}};
  if (min_max && !values.empty()) {
    std::vector<float> lo(n, 1e30f), hi(n, -1e30f);
    for (size_t i = 0; i < values.size(); ++i) {
      lo[i % n] = std::min(lo[i % n], values[i]);
      hi[i % n] = std::max(hi[i % n], values[i]);
    }
    a["min"] = lo;
    a["max"] = hi;
  }
  return add("accessors", a);
}

int GltfBuilder::add_indices(const std::vector<uint32_t>& idx) {
  int view = add_view(idx.data(), idx.size() * 4, 34963);
  return add("accessors", {{"bufferView", view}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
}

int GltfBuilder::add_empty_accessor(int component_type, const char* type, size_t count) {
  return add("accessors", {{"componentType", component_type}, {"count", count}, {"type", type}});
}

Status GltfBuilder::write_glb(const std::string& path) const {
  ordered_json j = j_;
  j["buffers"] = ordered_json::array({{{"byteLength", bin_.size()}}});
  std::string text = j.dump();
  while (text.size() % 4) text.push_back(' ');
  // The BIN chunk is the buffer and its padding, written without a copy (the
  // atlases make it hundreds of MB at the paper's scale).
  const size_t pad = (4 - bin_.size() % 4) % 4;
  const uint32_t bin_size = uint32_t(bin_.size() + pad);
  uint32_t total = 12 + 8 + uint32_t(text.size()) + (bin_.empty() ? 0 : 8 + bin_size);
  std::ofstream f(path, std::ios::binary);
  auto u32 = [&](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(total);
  u32(uint32_t(text.size()));
  u32(0x4E4F534A);  // "JSON"
  f.write(text.data(), text.size());
  if (!bin_.empty()) {
    u32(bin_size);
    u32(0x004E4942);  // "BIN\0"
    f.write(reinterpret_cast<const char*>(bin_.data()), bin_.size());
    const char zeros[4] = {0, 0, 0, 0};
    f.write(zeros, std::streamsize(pad));
  }
  return closed(f, path);
}

Status GltfBuilder::write_gltf(const std::string& path, const std::string& bin_path, const std::string& bin_name) const {
  ordered_json j = j_;
  j["buffers"] = ordered_json::array({{{"byteLength", bin_.size()}, {"uri", uri_encode(bin_name)}}});
  std::ofstream f(path, std::ios::binary);
  f << j.dump(1) << "\n";
  LUMITEX_RETURN_IF_ERROR(closed(f, path));
  std::ofstream b(bin_path, std::ios::binary);
  b.write(reinterpret_cast<const char*>(bin_.data()), bin_.size());
  return closed(b, bin_path);
}

}  // namespace lumitex
