// Packing chart rectangles into square atlases (skyline, bottom-left, with
// 90-degree rotation), as few atlases as fit.
#pragma once
#include <vector>

#include "exporter/charts.h"

namespace lumitex {

struct PackSettings {
  int atlas_size = 2048;  // --atlas-size, texels per side
  int gutter = 2;         // --gutter: each chart owns a ring this wide, so charts are >= 2*gutter apart
  bool shrink_last = true;  // the last atlas shrinks to the smallest power of two that holds its charts
};

struct PackResult {
  std::vector<int> atlas_sizes;      // side of each atlas, texels
  std::vector<double> utilisation;   // per atlas: chart rectangles (gutters included) / atlas area
  double total_utilisation = 0.0;
};

// Places every chart (sets atlas, x, y, rotated). Charts must already have their
// texel size (choose_densities) and fit an atlas with their gutter.
PackResult pack_charts(std::vector<Chart>& charts, const PackSettings& settings);

// Rectangle of a chart in its atlas, gutter included.
inline int chart_rect_width(const Chart& c, int gutter) { return (c.rotated ? c.height_px : c.width_px) + 2 * gutter; }
inline int chart_rect_height(const Chart& c, int gutter) { return (c.rotated ? c.width_px : c.height_px) + 2 * gutter; }

}  // namespace lumitex
