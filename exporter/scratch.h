// Buffers that serve one chart at a time (a thread's texel values, its gutter
// distances) are kept for the next chart, so most charts allocate nothing. A
// chart larger than kKeptChartTexels gives them back once done: the threads then
// hold a few MB each, not a copy of the largest chart's (up to 16384^2 texels).
#pragma once
#include <cstddef>

namespace lumitex {

constexpr size_t kKeptChartTexels = size_t(1) << 18;

}  // namespace lumitex
