// Simplification of the output meshes (stage 8 of bake_scene): once the light is
// in the atlas, a triangulation with fewer triangles shows the same texels.
//
// Planar regions, exactly: a region is a connected set of triangles of one output
// primitive and one chart that lie in one plane (within `planar_tolerance_m`) and
// whose atlas uv is one affine function of position (always true of a generated
// chart, whose uv is the projection onto its plane; checked to 1/16 texel on
// TEXCOORD_1 charts). Interior vertices of a region and vertices on a straight
// part of region borders are removed by half-edge collapses over the welded mesh
// of all primitives, so both sides of a border lose the same vertices and no
// T-junction opens. Kept vertices keep their positions and uv.
//
// Curved regions of generated charts, within `tolerance_m`: meshoptimizer's
// quadric simplification per (primitive, chart) with the chart's border locked,
// so neighbouring charts stay watertight. TEXCOORD_1 charts are never simplified
// beyond their affine regions.
#pragma once
#include <cstddef>
#include <vector>

#include "exporter/charts.h"

namespace lumitex {

struct OutputPrimitive;

struct SimplifySettings {
  bool enabled = true;
  double tolerance_m = 0.0;        // curved charts' geometric error; 0: automatic (half a texel, at most extent / 1000)
  double planar_tolerance_m = 0.0; // distance from a region's plane still "in" it; 0: extent / 2^20
};

struct SimplifyStats {
  size_t triangles_in = 0, triangles_planar = 0, triangles_out = 0;  // in, after the planar stage, after the curved one
  size_t vertices_in = 0, vertices_out = 0;
  size_t regions = 0;              // planar regions (one triangle or more)
  size_t curved_groups = 0;        // (primitive, chart) groups meshoptimizer simplified
  double planar_deviation_m = 0.0; // largest distance of a removed vertex from its region's plane
  double curved_deviation_m = 0.0; // largest error meshoptimizer reports for a group
  double tolerance_m = 0.0;        // the curved tolerance given (0: automatic, per chart)
  double seconds_planar = 0.0, seconds_curved = 0.0;
};

// The simplified copy of `in` (same primitives, same order; fewer triangles and
// vertices). Each triangle's chart is OutputPrimitive::chart, an index into `charts`.
std::vector<OutputPrimitive> simplify_meshes(const std::vector<OutputPrimitive>& in, const std::vector<Chart>& charts,
                                             const std::vector<int>& atlas_sizes, const SimplifySettings& settings,
                                             SimplifyStats* stats);

}  // namespace lumitex
