// How lumitex asks glibc's malloc to treat freed memory (cli/main.cpp calls it
// once, before any thread exists; the engine itself sets no process policy).
#pragma once

namespace lumitex {

// Freed blocks stay in the process for the next allocation instead of going
// back to the kernel, so a buffer the export allocates again (a chart's texels,
// a decoded texture, a mesh's arrays) does not fault in and zero fresh pages:
// - blocks up to 32 MiB come from malloc's heaps (by default those above a
//   threshold that starts at 128 KiB are mapped on their own and unmapped when
//   freed);
// - a heap's free top is not trimmed below 2 GiB;
// - a heap grows 64 MiB at a time.
// The untextured 2 M benchmark went from 8.2-9.6 to 7.5-7.9 s, the paper-scale
// one from 15.8-16.9 to 15.4-15.7 s, peak memory +1-6 % (docs/BENCHMARKS.md,
// "Freed memory kept"). A setting the environment already names (GLIBC_TUNABLES
// or MALLOC_*_) is left as the user set it. Returns false if glibc refused one.
bool keep_freed_memory_for_reuse();

}  // namespace lumitex
