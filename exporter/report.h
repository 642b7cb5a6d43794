// What an export did and measured; formats/report_json.cpp writes it as JSON.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "exporter/simplify.h"

namespace lumitex {

struct DensitySummary {
  double min = 0, median = 0, max = 0;  // chosen texels per metre over charts
};

struct Report {
  std::string input;
  size_t input_primitives = 0, input_triangles = 0;
  size_t primitives_with_noise = 0;   // with _ILLUMINANCE_*_SIGMA: noise not taken as detail
  size_t degenerate_in_space = 0;     // zero-area triangles: baked nothing, not written
  size_t degenerate_in_uv = 0;        // zero area in the chart: baked nothing (still written)
  size_t output_triangles = 0, output_vertices = 0;  // as written (after simplification)
  bool simplified = false;
  SimplifyStats simplify;             // stage 8, when it ran
  size_t charts = 0, charts_from_uv1 = 0, charts_generated = 0, charts_back = 0;
  size_t charts_split_to_fit = 0, chart_overlap_splits = 0, charts_collapsed = 0;
  size_t charts_split_for_detail = 0;
  size_t clamped_to_maximum = 0, clamped_to_atlas = 0;
  DensitySummary density, wanted_density;
  std::vector<int> atlas_sizes;
  std::vector<double> atlas_utilisation;
  std::vector<size_t> charts_by_mip_level;  // [k]: charts kept apart from all others down to mip level k
  double utilisation = 0.0;
  uint64_t texels_owned = 0;      // texel centres inside a triangle
  uint64_t texels_edge = 0;       // touched texels whose centre is outside every triangle
  uint64_t texels_overlapping = 0;  // centres claimed twice within a chart (overlapping user UVs)
  double clipped_share = 0.0;     // share of baked texels with a channel above display white
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> timings_s;  // per stage, seconds
  uint64_t texels_baked() const { return texels_owned + texels_edge; }
};

}  // namespace lumitex
