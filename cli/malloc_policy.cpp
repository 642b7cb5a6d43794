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
  // mallopt returns 1 on success. Setting M_MMAP_THRESHOLD also stops glibc
  // moving the threshold (and the trim threshold with it) on its own.
  bool ok = true;
  if (!named_by_environment("glibc.malloc.mmap_threshold", "MALLOC_MMAP_THRESHOLD_"))
    ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && ok;
  if (!named_by_environment("glibc.malloc.trim_threshold", "MALLOC_TRIM_THRESHOLD_"))
    ok = mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1 && ok;
  if (!named_by_environment("glibc.malloc.top_pad", "MALLOC_TOP_PAD_")) ok = mallopt(M_TOP_PAD, 64 << 20) == 1 && ok;
  return ok;
}

}  // namespace lumitex
