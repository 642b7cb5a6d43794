// Baking one chart: rasterize every triangle's image (conservatively), evaluate the
// luminance at each texel, map it to 8-bit display values in the atlas and fill
// the chart's gutter.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/charts.h"
#include "exporter/falsecolor.h"
#include "exporter/raster.h"
#include "exporter/scratch.h"
#include "exporter/shading.h"
#include "exporter/tonemap.h"

namespace lumitex {

// A chart's triangles in texel coordinates of its own rectangle (gutter
// included), snapped to the rasterizer's grid. Output texture coordinates come
// from the same snapped values, so what a viewer samples is what was baked.
std::vector<FixedTriangle> chart_triangles_fixed(const Chart& chart);

// The values of a chart's rectangle before mapping to display values. One
// ChartTexels can be reused chart after chart (bake_chart_values keeps its
// buffers): a value means something only where its state is not kEmpty, so
// an empty texel's value is whatever an earlier chart left there.
struct ChartTexels {
  int width = 0, height = 0;
  // nits (or lux for false colour of illuminance); read only where state !=
  // kEmpty, so never cleared (a fresh large chart's pages are not written twice)
  std::vector<glm::vec3, UninitializedAllocator<glm::vec3>> value;
  std::vector<uint8_t> state;     // kEmpty, kOwned, kEdge
  uint64_t owned = 0, edge = 0, degenerate_uv = 0, overlapping = 0;
};
enum TexelState : uint8_t { kEmpty = 0, kOwned = 1, kEdge = 2 };

// After a chart: its buffers go back if it was larger than kKeptChartTexels,
// so a thread keeps a few MB for the next chart, not the largest chart's.
inline void give_back_if_large(ChartTexels& tx) {
  if (tx.value.capacity() > kKeptChartTexels) tx = ChartTexels();
}

void bake_chart_values(const Scene& scene, const Surface& surface, const Chart& chart, BakeQuantity quantity,
                       ChartTexels* out);

// How baked values become 8-bit sRGB.
struct DisplayMapping {
  bool false_color = false;
  bool chart_colors = false;  // --chart-colors: each chart one flat colour (chart_color), no light
  ToneMapper tone;
  FalseColorTable table;
  SrgbEncoder encoder;
};

// map_display_value's tone-mapped case, with the mapper and the sRGB table
// passed in. A loop that writes bytes keeps them in locals: a byte store may
// alias anything, so the compiler would otherwise load a DisplayMapping's
// fields, and work out Reinhard's 1 / lw^2, again at every texel.
inline bool map_tone_value(const ToneMapper& tone, const float* srgb_table, const glm::vec3& value, int px, int py,
                           uint8_t* rgb) {
  const glm::vec3 v = tone.map(value);
  SrgbEncoder::encode_rgb(srgb_table, v, px, py, rgb);
  return v.r > 1.0f || v.g > 1.0f || v.b > 1.0f;
}

// One value (nits, or lux for false colour of illuminance) to 8-bit sRGB at
// display pixel (px, py), the dither's position. Returns whether it clipped.
// The atlases and `lumitex tonemap` both map through this, so a path-traced
// reference and the textures agree bit for bit on equal input.
inline bool map_display_value(const DisplayMapping& m, const glm::vec3& value, int px, int py, uint8_t* rgb) {
  if (m.false_color) {
    const glm::u8vec3& col = m.table.colors[m.table.band_of(luminance_y(value))];
    rgb[0] = col.r; rgb[1] = col.g; rgb[2] = col.b;
    return false;
  }
  return map_tone_value(m.tone, m.encoder.table(), value, px, py, rgb);
}

// A whole image of values (row-major, top row first) mapped pixel by pixel;
// `clipped` (optional) receives the number of clipped pixels.
RgbImage map_display_image(const std::vector<glm::vec3>& values, int width, int height, const DisplayMapping& mapping,
                           uint64_t* clipped = nullptr);

// The flat colour --chart-colors gives a chart: a hash of its place in the
// atlases, bright and saturated enough that two charts' colours and their
// mixes are told apart (tests/browser counts the mixed pixels a viewer shows).
glm::u8vec3 chart_color(const Chart& chart);

// map_tone_value for n consecutive texels of a row from display pixel (px,
// py), Reinhard's operator only: the same bytes, eight texels at a time on a
// CPU with AVX2 (unless `wide` is false), else four. Returns how many clipped.
uint64_t map_reinhard_run(const ToneMapper& tone, const float* srgb_table, const glm::vec3* values, int n, int px, int py,
                          uint8_t* rgb, bool wide = true);

// Writes the chart's texels into the atlas (3 bytes per texel, row stride
// atlas_size) at the chart's rectangle and fills its gutter; returns the number
// of baked texels whose display value clipped.
uint64_t map_chart_to_atlas(const ChartTexels& texels, const Chart& chart, const DisplayMapping& mapping,
                            uint8_t* atlas_rgb, int atlas_size);

}  // namespace lumitex
