// libFuzzer target: reader and the whole bake on small atlases (64 texels,
// densities capped), atlases discarded. Build: scripts/fuzz.sh.
#include <cstdint>
#include <filesystem>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    auto d = std::filesystem::temp_directory_path() / "lumitex_fuzz_empty";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  lumitex::ReadOptions opt;
  opt.max_memory_bytes = uint64_t(256) << 20;
  lumitex::StatusOr<lumitex::Scene> s = lumitex::read_gltf_memory(data, size, "fuzz-input", dir, opt);
  if (!s.ok() || s.value().triangle_count() > 20000) return 0;
  lumitex::ExportSettings st;
  st.pack.atlas_size = 64;
  st.pack.gutter = 1;
  st.density.max_texels_per_metre = 64;
  st.stats_samples = 1 << 12;
  st.threads = 1;
  uint64_t sum = 0;
  lumitex::AtlasSink sink = [&](const lumitex::AtlasImage& img) {
    for (int i = 0; i < img.size * img.size * 3; i += 97) sum += img.rgb[i];
    return lumitex::Status();
  };
  lumitex::StatusOr<lumitex::BakedScene> b = lumitex::bake_scene(s.value(), st, sink);
  (void)b;
  return int(sum & 0);
}
