// libFuzzer target: reader and the whole bake on small atlases (64 texels,
// densities capped), atlases discarded. Build: scripts/fuzz.sh.
#include "exporter/pipeline.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lumitex::StatusOr<lumitex::Scene> s = lumitex::fuzz::read(data, size);
  if (!s.ok() || s.value().triangle_count() > 20000) return 0;
  lumitex::ExportSettings st = lumitex::fuzz::small_bake(1 << 12);
  uint64_t sum = 0;
  lumitex::AtlasSink sink = [&](const lumitex::AtlasImage& img) {
    for (int i = 0; i < img.size * img.size * 3; i += 97) sum += img.rgb[i];
    return lumitex::Status();
  };
  lumitex::StatusOr<lumitex::BakedScene> b = lumitex::bake_scene(s.value(), st, sink);
  (void)b;
  return int(sum & 0);
}
