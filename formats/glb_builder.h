// A glTF 2.0 document under construction: JSON plus one binary buffer, written
// as .glb (one file) or .gltf + .bin. Shared by the glTF writer and the
// vertex-colour baseline.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporter/status.h"

namespace lumitex {

class GltfBuilder {
public:
  GltfBuilder();
  nlohmann::ordered_json& json() { return j_; }

  // Appends bytes (4-byte aligned) as a buffer view; target 0 leaves it unset.
  int add_view(const void* data, size_t bytes, int target = 0);
  // A buffer view whose bytes are the file's, `bytes` long, copied into the .glb
  // by write_glb (in the kernel where it can: copy_file_range) after every
  // in-memory view; never held in memory. For the atlases, hundreds of MB at the
  // paper's scale. .glb only.
  int add_file_view(const std::string& file, size_t bytes);
  // A float accessor (VEC2/VEC3/VEC4) over its own view, with min/max for POSITION.
  int add_floats(const std::vector<float>& values, int components, bool min_max, int target = 34962);
  int add_indices(const std::vector<uint32_t>& indices);
  // An accessor without data (Draco decodes it); `count` elements.
  int add_empty_accessor(int component_type, const char* type, size_t count);
  int add(const char* array, nlohmann::ordered_json item);  // appends, returns the index
  void use_extension(const std::string& name, bool required);

  // .glb: JSON and BIN chunks; or .gltf with `bin_name` beside it.
  Status write_glb(const std::string& path) const;
  Status write_gltf(const std::string& path, const std::string& bin_path, const std::string& bin_name) const;

private:
  struct FileView {
    int view;
    std::string file;
    size_t bytes;
  };
  nlohmann::ordered_json j_;
  std::vector<uint8_t> bin_;
  std::vector<FileView> files_;
};

}  // namespace lumitex
