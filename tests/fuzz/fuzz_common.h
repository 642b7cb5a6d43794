// What both fuzz targets share: an empty folder for external URIs to resolve in
// (so no fuzz input reads the machine's files) and read options that keep a run
// within libFuzzer's memory limit.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "formats/gltf_reader.h"

namespace lumitex::fuzz {

inline lumitex::StatusOr<lumitex::Scene> read(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    auto d = std::filesystem::temp_directory_path() / "lumitex_fuzz_empty";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  lumitex::ReadOptions opt;
  opt.max_memory_bytes = uint64_t(256) << 20;
  return lumitex::read_gltf_memory(data, size, "fuzz-input", dir, opt);
}

}  // namespace lumitex::fuzz
