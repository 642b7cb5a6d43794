#include "formats/glb_builder.h"

#include "formats/uri.h"

#include "formats/output_dir.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <fcntl.h>
#include <unistd.h>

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

int GltfBuilder::add_file_view(const std::string& file, size_t bytes) {
  // byteOffset is set by write_glb, once the in-memory views' size is known.
  files_.push_back({add("bufferViews", {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", bytes}}), file, bytes});
  return files_.back().view;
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

namespace {

// A file written through its descriptor, so file views can be copied into it by
// the kernel. The first failure is kept, with the file's name and errno's text.
class FdFile {
public:
  explicit FdFile(const std::string& path) : path_(path), fd_(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)) {
    if (fd_ < 0) fail(path_ + ": cannot write");
  }
  ~FdFile() { if (fd_ >= 0) ::close(fd_); }
  bool ok() const { return status_.ok(); }
  void write(const void* data, size_t n) {
    const char* p = static_cast<const char*>(data);
    while (ok() && n > 0) {
      ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) { fail(path_ + ": cannot write"); return; }
      p += w;
      n -= size_t(w);
    }
  }
  // Appends `bytes` bytes of `file`: copy_file_range, or read and write where the
  // kernel cannot copy between these files.
  void append_file(const std::string& file, size_t bytes) {
    if (!ok()) return;
    int in = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) { fail(file + ": cannot be read back"); return; }
    size_t left = bytes;
    bool kernel = true;
    std::vector<char> buf;
    while (ok() && left > 0) {
      if (kernel) {
        ssize_t c = ::copy_file_range(in, nullptr, fd_, nullptr, left, 0);
        if (c > 0) { left -= size_t(c); continue; }
        if (c < 0 && errno == EINTR) continue;
        if (c < 0 && (errno == EXDEV || errno == ENOSYS || errno == EINVAL || errno == EOPNOTSUPP) && left == bytes) {
          kernel = false;
          continue;
        }
        if (c == 0) break;  // the file is shorter than it was
        // A failure of the copy is the output's (a full disk, a file size limit).
        fail(path_ + ": cannot write");
        break;
      }
      if (buf.empty()) buf.resize(size_t(1) << 20);
      ssize_t r = ::read(in, buf.data(), std::min(left, buf.size()));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) { fail(file + ": cannot be read back"); break; }
      if (r == 0) break;
      write(buf.data(), size_t(r));
      left -= size_t(r);
    }
    ::close(in);
    if (ok() && left > 0) status_ = Status::error(file + ": cannot be read back (shorter than it was)");
  }
  Status close() {
    if (fd_ >= 0 && ::close(fd_) != 0 && ok()) fail(path_ + ": cannot write");
    fd_ = -1;
    return status_;
  }

private:
  void fail(const std::string& what) {
    const int e = errno;
    if (ok()) status_ = Status::error(what + (e ? std::string(": ") + std::strerror(e) : std::string()));
  }
  std::string path_;
  int fd_;
  Status status_;
};

}  // namespace

Status GltfBuilder::write_glb(const std::string& path) const {
  ordered_json j = j_;
  // The file views follow the in-memory ones, each 4-byte aligned.
  auto align4 = [](size_t v) { return (v + 3) / 4 * 4; };
  size_t end = bin_.size();
  for (const FileView& f : files_) {
    const size_t at = align4(end);
    j["bufferViews"][size_t(f.view)]["byteOffset"] = at;
    end = at + f.bytes;
  }
  j["buffers"] = ordered_json::array({{{"byteLength", end}}});
  std::string text = j.dump();
  while (text.size() % 4) text.push_back(' ');
  const uint32_t bin_size = uint32_t(align4(end));
  uint32_t total = 12 + 8 + uint32_t(text.size()) + (end == 0 ? 0 : 8 + bin_size);
  FdFile f(path);
  auto u32 = [&](uint32_t v) { f.write(&v, 4); };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(total);
  u32(uint32_t(text.size()));
  u32(0x4E4F534A);  // "JSON"
  f.write(text.data(), text.size());
  if (end > 0) {
    u32(bin_size);
    u32(0x004E4942);  // "BIN\0"
    const char zeros[4] = {0, 0, 0, 0};
    f.write(bin_.data(), bin_.size());
    size_t at = bin_.size();
    for (const FileView& fv : files_) {
      f.write(zeros, align4(at) - at);
      f.append_file(fv.file, fv.bytes);
      at = align4(at) + fv.bytes;
    }
    f.write(zeros, bin_size - at);
  }
  return f.close();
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
