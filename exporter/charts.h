// Charts: connected pieces of surface, each flattened onto a plane (or taken from
// the user's TEXCOORD_1), that get one rectangle of texels in an atlas.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/scene.h"

namespace lumitex {

// Every triangle of the scene, in a fixed order (primitive, then index).
struct SurfaceTriangle {
  uint32_t prim;   // index into Scene::primitives
  uint32_t index;  // triangle index within the primitive
};

struct Surface {
  std::vector<SurfaceTriangle> triangles;  // non-degenerate in space
  std::vector<SurfaceTriangle> degenerate; // zero area in space: bake nothing, written nowhere
  double area_m2 = 0.0;
};

Surface collect_surface(const Scene& scene);

struct Chart {
  int side = 0;                      // 0: front (CCW normal's side), 1: back of a double-sided material
  bool from_uv1 = false;             // chart taken from the user's TEXCOORD_1
  std::vector<uint32_t> triangles;   // indices into Surface::triangles
  std::vector<glm::dvec2> corners_m; // 3 per triangle: chart-plane coordinates in metres, min corner at (0,0)
  glm::dvec2 extent_m{0.0};          // size of the chart's bounding rectangle, metres
  double area_m2 = 0.0;              // world-space area of its triangles

  // Set by choose_densities():
  double wanted_texels_per_metre = 0.0;  // what the scene needs (max of the rules below, user minimum)
  double texture_texels_per_metre = 0.0; // the ordinary textures' density (paper: never lower)
  double detail_texels_per_metre = 0.0;  // what the illumination's detail needs
  double texels_per_metre = 0.0;         // chosen, after clamps
  uint32_t clamps = 0;                   // ClampFlags
  int width_px = 1, height_px = 1;       // texel extent, gutter excluded

  // Set by pack_charts():
  int atlas = -1;
  int x = 0, y = 0;        // top-left of the chart's rectangle (gutter included) in the atlas
  bool rotated = false;    // rotated by 90 degrees in the atlas
  int gutter = 0;          // texels from the rectangle's left and top edges to the chart's texels
  int align = 1;           // the rectangle's position and size are multiples of this (mip safety)
};

enum ClampFlags : uint32_t {
  kClampedToMaximum = 1,   // --max-texels-per-metre lowered it
  kClampedToAtlas = 2,     // a single triangle larger than the atlas at the wanted density
};

struct ChartSettings {
  double cone_degrees = 30.0;  // a grown chart keeps every normal within this angle of its seed's
  bool use_uv1 = true;         // take charts from TEXCOORD_1 where a primitive has it
};

struct ChartStats {
  size_t generated = 0, from_uv1 = 0, back = 0;
  size_t overlap_splits = 0;  // growth stopped because the projection would overlap itself
};

std::vector<Chart> build_charts(const Scene& scene, const Surface& surface, const ChartSettings& settings,
                                ChartStats* stats);

// Recomputes corners' origin and extent after the triangle set changed.
void normalize_chart(Chart& chart);

// Splits a chart in two along its longer axis at the median triangle centroid.
// Returns false if the chart has a single triangle.
bool split_chart(const Chart& chart, Chart* a, Chart* b);

// World-space corner positions of a surface triangle.
inline void triangle_positions(const Scene& s, const SurfaceTriangle& t, glm::dvec3 p[3]) {
  const Primitive& pr = s.primitives[t.prim];
  for (int k = 0; k < 3; ++k) p[k] = pr.positions_m[pr.indices[3 * t.index + k]];
}

}  // namespace lumitex
