// Rasterization of a triangle's image on the texture (paper 2.1), watertight.
//
// Vertices are snapped to 1/256 texel; edge functions are then exact in 64-bit
// integers, so two triangles sharing an edge see exactly opposite values on it
// and the fixed tie rule gives every texel centre on the edge to exactly one of
// them. Rows are walked as the paper does (texel row by texel row, span ends from
// the edges), in any orientation, without splitting the triangle.
#pragma once
#include <cstdint>

namespace lumitex {

constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixel = int64_t(1) << kSubpixelBits;

struct FixedTriangle {
  int64_t x[3], y[3];  // texel units * kSubpixel; +y is down the image
};

// Snaps a coordinate in texels to the fixed-point grid.
int64_t snap_to_subpixel(double texels);

// Twice the signed area in fixed-point units squared; 0 for a triangle degenerate in UV.
int64_t doubled_area(const FixedTriangle& t);

// One row of texels: texel centres owned by the triangle are [own_begin, own_end);
// texels whose square the triangle touches are [touch_begin, touch_end).
struct RowSpans {
  int y;
  int own_begin, own_end;
  int touch_begin, touch_end;
};

// Calls row(RowSpans) for every texel row the triangle touches, clipped to the
// grid [0,width) x [0,height). A degenerate triangle (zero area) calls nothing.
template <class F>
void rasterize(const FixedTriangle& t, int width, int height, F&& row);

}  // namespace lumitex

#include "exporter/raster_impl.h"
