// How lumitex asks glibc's malloc to treat freed memory (cli/main.cpp calls it
// once, before any thread exists; the engine itself sets no process policy).
#pragma once

namespace lumitex {

// Freed blocks stay in the process for the next allocation instead of going
// back to the kernel, so a buffer the export allocates again (a chart's texels,
// a decoded texture, a mesh's arrays) does not fault in and zero fresh pages:
// - every block comes from malloc's heaps, none is mapped on its own (by
//   default those above a threshold that starts at 128 KiB are, and are
//   unmapped when freed);
// - a heap's free top is not trimmed below 2 GiB;
// - a heap grows 64 MiB at a time.
// The untextured 2 M benchmark went from 8.2-9.6 to 7.5-7.9 s, the paper-scale
// one from 15.8-16.9 to 15.4-15.7 s, peak memory +1-6 % (docs/BENCHMARKS.md,
// "Freed memory kept"), with blocks up to 32 MiB from the heaps. With every
// block from them, the 10 M benchmark's system time went from 5.9-8.1 to
// 4.3-6.3 s, its peak +8 % (docs/BENCHMARKS.md, "Every block from malloc's
// heaps"). A setting the environment already names (GLIBC_TUNABLES or
// MALLOC_*_) is left as the user set it. Returns false if glibc refused one.
bool keep_freed_memory_for_reuse();

}  // namespace lumitex
