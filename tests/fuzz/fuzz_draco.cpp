// libFuzzer target: the Draco input path (KHR_draco_mesh_compression, decoded by
// Draco through tinygltf, then lumitex's checks of what came out) on arbitrary
// bytes as the compressed bufferView, and the bake of what reads. Seeds:
// tests/fuzz/seeds_draco/ (scripts/fuzz.sh; made by fuzz_make_draco_seeds).
#include "exporter/pipeline.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> glb = lumitex::fuzz::draco_glb(data, size);
  lumitex::StatusOr<lumitex::Scene> s = lumitex::fuzz::read(glb.data(), glb.size());
  if (!s.ok() || s.value().triangle_count() > 20000) return 0;
  lumitex::ExportSettings st = lumitex::fuzz::small_bake(1 << 10);
  lumitex::StatusOr<lumitex::BakedScene> b = lumitex::bake_scene(s.value(), st, nullptr);
  (void)b;
  return 0;
}
