// libFuzzer target: the glTF reader on arbitrary bytes (glb or JSON), with
// external URIs resolved in an empty folder. Build: scripts/fuzz.sh.
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lumitex::StatusOr<lumitex::Scene> s = lumitex::fuzz::read(data, size);
  if (s.ok()) (void)s.value().triangle_count();
  return 0;
}
