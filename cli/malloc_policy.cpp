#include "cli/malloc_policy.h"

#include <malloc.h>

#include <climits>
#include <cstdlib>
#include <cstring>

namespace lumitex {

namespace {

// The user's own setting stands: glibc read it from GLIBC_TUNABLES
// (glibc.malloc.NAME) or the older MALLOC_NAME_ variable when the process started.
bool named_by_environment(const char* tunable, const char* variable) {
  const char* t = std::getenv("GLIBC_TUNABLES");
  return (t != nullptr && std::strstr(t, tunable) != nullptr) || std::getenv(variable) != nullptr;
}

}  // namespace

bool keep_freed_memory_for_reuse() {
  // mallopt returns 1 on success. No block gets its own mapping (M_MMAP_MAX
  // 0), so no freed block goes back to the kernel: glibc serves a block too
  // large for a thread's arena from the main one. A user who names either
  // mapping setting keeps glibc's mappings.
  bool ok = true;
  if (!named_by_environment("glibc.malloc.mmap_threshold", "MALLOC_MMAP_THRESHOLD_") &&
      !named_by_environment("glibc.malloc.mmap_max", "MALLOC_MMAP_MAX_"))
    ok = mallopt(M_MMAP_MAX, 0) == 1 && ok;
  if (!named_by_environment("glibc.malloc.trim_threshold", "MALLOC_TRIM_THRESHOLD_"))
    ok = mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1 && ok;
  if (!named_by_environment("glibc.malloc.top_pad", "MALLOC_TOP_PAD_")) ok = mallopt(M_TOP_PAD, 64 << 20) == 1 && ok;
  return ok;
}

}  // namespace lumitex
