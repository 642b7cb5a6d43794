// Gutter filling: every texel of a chart's rectangle that no triangle baked takes
// the value of the nearest baked texel of the same chart, so bilinear sampling and
// the first mip levels never read background.
#pragma once
#include <cstdint>
#include <vector>

namespace lumitex {

// rgb: the atlas (3 bytes per texel, row stride atlas_width); the chart's
// rectangle is [x, x+w) x [y, y+h); filled[i] (w*h, row-major) is non-zero for
// the texels that were baked. "Nearest" is exact (Euclidean, in texel centres);
// ties go to the baked texel in the smaller column, then the smaller row. A
// rectangle with no baked texel is left as it is.
void fill_gutter(uint8_t* rgb, int atlas_width, int x, int y, int w, int h, const std::vector<uint8_t>& filled);

}  // namespace lumitex
