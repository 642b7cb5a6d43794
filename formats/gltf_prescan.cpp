// What the reader checks and rewrites in a glTF's JSON before tinygltf reads
// it (formats/gltf_prescan.h).
#include "formats/gltf_prescan.h"

#include <cstdio>
#include <cstring>

#include "formats/uri.h"

namespace lumitex::prescan {

namespace {

double number_or(const nlohmann::json& o, const char* key, double fallback) {
  return o.is_object() && o.contains(key) && o[key].is_number() ? o[key].get<double>() : fallback;
}

}  // namespace


// The JSON of a .gltf or the JSON chunk of a .glb, or empty if there is none.
std::string json_text(const uint8_t* d, size_t n) {
  if (n >= 20 && std::memcmp(d, "glTF", 4) == 0) {
    uint32_t len;
    std::memcpy(&len, d + 12, 4);
    if (len > n - 20) return std::string();
    return std::string(reinterpret_cast<const char*>(d + 20), len);
  }
  return std::string(reinterpret_cast<const char*>(d), n);
}

// Bytes in a glb's BIN chunk, or -1 if it has none.
int64_t glb_bin_bytes(const uint8_t* d, size_t n) {
  if (n < 20 || std::memcmp(d, "glTF", 4) != 0) return -1;
  uint32_t jlen;
  std::memcpy(&jlen, d + 12, 4);
  size_t at = 20 + size_t(jlen);
  if (at + 8 > n) return -1;
  uint32_t blen;
  std::memcpy(&blen, d + at, 4);
  return int64_t(std::min<size_t>(blen, n - at - 8));
}

// Refuses external URIs outside the input's folder, declared sizes beyond the
// memory limit, and image buffer views outside their buffers (tinygltf 2.7 reads
// those without a bounds check), before tinygltf reads anything for them.
Status check_declarations(const std::string& path, const nlohmann::json& j, int64_t bin_bytes, const ReadOptions& opt) {
  if (j.is_discarded() || !j.is_object()) return Status();  // tinygltf reports the syntax error
  if (j.contains("images") && j["images"].is_array()) {
    const nlohmann::json empty = nlohmann::json::array();
    const nlohmann::json& views = j.contains("bufferViews") && j["bufferViews"].is_array() ? j["bufferViews"] : empty;
    const nlohmann::json& buffers = j.contains("buffers") && j["buffers"].is_array() ? j["buffers"] : empty;
    for (size_t i = 0; i < j["images"].size(); ++i) {
      const nlohmann::json& im = j["images"][i];
      if (!im.is_object() || !im.contains("bufferView")) continue;
      std::string where = path + ": images[" + std::to_string(i) + "]";
      double v = number_or(im, "bufferView", -1);
      if (!(v >= 0 && v < double(views.size()))) return Status::error(where + " names a buffer view that does not exist");
      const nlohmann::json& bv = views[size_t(v)];
      double b = number_or(bv, "buffer", -1);
      if (!(b >= 0 && b < double(buffers.size()))) return Status::error(where + "'s buffer view names a buffer that does not exist");
      double end = number_or(bv, "byteOffset", 0) + number_or(bv, "byteLength", 0);
      double have = number_or(buffers[size_t(b)], "byteLength", 0);
      const nlohmann::json& buf = buffers[size_t(b)];
      if (b == 0 && !(buf.is_object() && buf.contains("uri")) && bin_bytes >= 0) have = std::min(have, double(bin_bytes));
      if (!(end <= have) || number_or(bv, "byteOffset", 0) < 0)
        return Status::error(where + "'s buffer view reaches past the end of its buffer");
    }
  }
  // glTF 3.5.2: a node has a matrix or translation / rotation / scale, not both
  // (tinygltf keeps one of them without a word).
  if (j.contains("nodes") && j["nodes"].is_array())
    for (size_t i = 0; i < j["nodes"].size(); ++i) {
      const nlohmann::json& n = j["nodes"][i];
      if (n.is_object() && n.contains("matrix") && (n.contains("translation") || n.contains("rotation") || n.contains("scale"))) {
        std::string name = n.contains("name") && n["name"].is_string() ? n["name"].get<std::string>() : std::string();
        return Status::error(path + ": node '" + name + "' (" + std::to_string(i) +
                             ") has both a matrix and translation / rotation / scale");
      }
    }
  for (const char* array : {"buffers", "images"}) {
    if (!j.contains(array) || !j[array].is_array()) continue;
    for (size_t i = 0; i < j[array].size(); ++i) {
      const nlohmann::json& e = j[array][i];
      if (!e.is_object() || !e.contains("uri") || !e["uri"].is_string()) continue;
      std::string uri = e["uri"];
      if (uri.rfind("data:", 0) == 0 || opt.allow_outside_uris) continue;
      uri = uri_decode(uri);  // what is opened: "%2e%2e/" leaves the folder as "../" does
      std::string where = path + ": " + array + "[" + std::to_string(i) + "] uri '" + uri + "'";
      if (uri.find("://") != std::string::npos)
        return Status::error(where + " is a URL; lumitex reads local files only");
      if (!uri.empty() && (uri[0] == '/' || uri[0] == '\\' || (uri.size() > 1 && uri[1] == ':')))
        return Status::error(where + " is an absolute path; refused (--allow-outside-uris to read it)");
      int depth = 0;
      size_t start = 0;
      while (start <= uri.size()) {
        size_t end = uri.find_first_of("/\\", start);
        std::string part = uri.substr(start, end == std::string::npos ? std::string::npos : end - start);
        if (part == "..") --depth;
        else if (!part.empty() && part != ".") ++depth;
        if (depth < 0) return Status::error(where + " leaves the input's folder; refused (--allow-outside-uris to read it)");
        if (end == std::string::npos) break;
        start = end + 1;
      }
    }
  }
  // Declared sizes: what the accessors would become once read (doubles while
  // converting, then the engine's arrays), and the buffers themselves.
  double need = 0;
  if (j.contains("accessors") && j["accessors"].is_array())
    for (const nlohmann::json& a : j["accessors"])
      if (a.is_object() && a.contains("count") && a["count"].is_number()) need += a["count"].get<double>() * 4 * 8 * 2;
  if (j.contains("buffers") && j["buffers"].is_array())
    for (const nlohmann::json& b : j["buffers"])
      if (b.is_object() && b.contains("byteLength") && b["byteLength"].is_number()) need += b["byteLength"].get<double>();
  if (need > double(opt.max_memory_bytes)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": its declared sizes need about %.1f GiB, more than --max-memory (%.1f GiB)",
                  need / double(1 << 30), double(opt.max_memory_bytes) / double(1 << 30));
    return Status::error(path + buf);
  }
  return Status();
}

// tinygltf 2.7 without its own Draco decoding refuses an indices accessor with
// no buffer view, which is what a KHR_draco_mesh_compression primitive has. The
// JSON handed to tinygltf therefore carries such a primitive's indices inside
// the extension ("lumitex_indices"), where read_primitive finds them. Returns
// false (and leaves `out` alone) when nothing needs moving.
bool move_draco_indices(const uint8_t* d, size_t n, nlohmann::json& j, std::vector<uint8_t>* out) {
  const bool glb = n >= 20 && std::memcmp(d, "glTF", 4) == 0;
  if (j.is_discarded() || !j.is_object() || !j.contains("meshes") || !j["meshes"].is_array()) return false;
  bool moved = false;
  for (nlohmann::json& mesh : j["meshes"]) {
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
    for (nlohmann::json& prim : mesh["primitives"]) {
      if (!prim.is_object() || !prim.contains("indices") || !prim.contains("extensions") || !prim["extensions"].is_object())
        continue;
      nlohmann::json& ext = prim["extensions"];
      if (!ext.contains("KHR_draco_mesh_compression") || !ext["KHR_draco_mesh_compression"].is_object()) continue;
      ext["KHR_draco_mesh_compression"]["lumitex_indices"] = prim["indices"];
      prim.erase("indices");
      moved = true;
    }
  }
  if (!moved) return false;
  std::string text = j.dump();
  if (!glb) {
    out->assign(text.begin(), text.end());
    return true;
  }
  while (text.size() % 4) text += ' ';
  uint32_t old_len;
  std::memcpy(&old_len, d + 12, 4);
  const size_t rest = 20 + size_t(old_len);  // json_text() has checked that it lies inside
  out->assign(d, d + 12);
  const uint32_t len = uint32_t(text.size()), type = 0x4E4F534A;
  const uint8_t* l = reinterpret_cast<const uint8_t*>(&len);
  const uint8_t* t = reinterpret_cast<const uint8_t*>(&type);
  out->insert(out->end(), l, l + 4);
  out->insert(out->end(), t, t + 4);
  out->insert(out->end(), text.begin(), text.end());
  out->insert(out->end(), d + rest, d + n);
  const uint32_t total = uint32_t(out->size());
  std::memcpy(out->data() + 8, &total, 4);
  return true;
}

}  // namespace lumitex::prescan
