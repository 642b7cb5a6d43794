// libFuzzer target: the glTF reader on arbitrary bytes (glb or JSON), with
// external URIs resolved in an empty folder. Build: scripts/fuzz.sh.
#include <cstdint>
#include <cstdlib>
#include <filesystem>

#include "formats/gltf_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    auto d = std::filesystem::temp_directory_path() / "lumitex_fuzz_empty";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  lumitex::ReadOptions opt;
  opt.max_memory_bytes = uint64_t(256) << 20;  // keep the fuzzer within its memory limit
  lumitex::StatusOr<lumitex::Scene> s = lumitex::read_gltf_memory(data, size, "fuzz-input", dir, opt);
  if (s.ok()) (void)s.value().triangle_count();
  return 0;
}
