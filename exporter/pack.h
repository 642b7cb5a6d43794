// Packing chart rectangles into square atlases (skyline, bottom-left, with
// 90-degree rotation), as few atlases as fit.
#pragma once
#include <vector>

#include "exporter/charts.h"

namespace lumitex {

// The deepest --mip-levels (the default: no limit below the chart's own size).
constexpr int kMipLevelsMax = 14;
// The levels every chart that choose_densities lets through can be kept apart
// to; deeper levels only where the chart's rectangle still fits an atlas.
constexpr int kMipLevelsAlwaysFit = 3;

struct PackSettings {
  int atlas_size = 2048;  // --atlas-size, texels per side
  int gutter = 2;         // --gutter: each chart owns a ring at least this wide, so charts are >= 2*gutter apart
  // --mip-levels: a chart's texels stay apart from every other chart's at every
  // level of the mip chain a viewer builds (box-filtered halvings) where the
  // chart is still kMipMinTexels wide, down to this level at most.
  int mip_levels = kMipLevelsMax;
  bool shrink_last = true;  // the last atlas shrinks to the smallest power of two that holds its charts
};

// A chart narrower than this at a mip level is not kept apart there.
constexpr int kMipMinTexels = 4;

struct PackResult {
  std::vector<int> atlas_sizes;      // side of each atlas, texels
  std::vector<double> utilisation;   // per atlas: chart rectangles (gutters included) / atlas area
  double total_utilisation = 0.0;
  std::vector<size_t> charts_by_mip_level;  // [k]: charts kept apart down to level k (chart_mip_level)
};

// Places every chart (sets atlas, x, y, rotated). Charts must already have their
// texel size (choose_densities) and fit an atlas with their gutter.
PackResult pack_charts(std::vector<Chart>& charts, const PackSettings& settings);

// Mip safety. A viewer's bilinear tap at mip level k, at a point x (level-0
// texels), reads the level-k texels floor(x / 2^k - 1/2) and the one after,
// each the box-filtered average of a 2^k x 2^k block. In a rectangle aligned to
// 2^K in position and size, every such block at a level k <= K lies inside one
// rectangle, and the taps stay inside the chart's own while x is at least
// 2^(k-1) from its edges. So a chart aligned to 2^K with a gutter of
// max(--gutter, 2^(K-1)) of its own (filled) values is read alone at every
// level k <= K. (Unaligned, the gutter would have to be 1.5 * 2^K.)
// The level K a chart is kept apart to (0: only the level-0 gutter): the
// deepest level, up to --mip-levels, where its shorter side is still
// kMipMinTexels texels and its rectangle still fits an atlas.
int chart_mip_level(const Chart& c, const PackSettings& settings);
// Sets c.gutter and c.align for that level.
void set_chart_margins(Chart& c, const PackSettings& settings);
// The most texels a chart's rectangle adds to its larger extent (both gutters
// and the rounding to its alignment): choose_densities keeps charts this much
// smaller than an atlas.
int max_rect_overhead(const PackSettings& settings);

// Rectangle of a chart in its atlas (gutters and alignment included).
inline int round_up(int v, int a) { return (v + a - 1) / a * a; }
inline int chart_rect_width(const Chart& c) {
  return round_up((c.rotated ? c.height_px : c.width_px) + 2 * c.gutter, c.align);
}
inline int chart_rect_height(const Chart& c) {
  return round_up((c.rotated ? c.width_px : c.height_px) + 2 * c.gutter, c.align);
}

}  // namespace lumitex
