#include "cli/malloc_policy.h"

#include <malloc.h>

#include <climits>

namespace lumitex {

bool keep_freed_memory_for_reuse() {
  // mallopt returns 1 on success. Setting M_MMAP_THRESHOLD also stops glibc
  // moving the threshold (and the trim threshold with it) on its own.
  bool ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1;
  ok = mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1 && ok;
  ok = mallopt(M_TOP_PAD, 64 << 20) == 1 && ok;
  return ok;
}

}  // namespace lumitex
