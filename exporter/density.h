// Texel density per chart (texels per metre), from what the scene needs:
//  - never below the density of the chart's ordinary textures (the paper's rule);
//  - high enough for the illumination's detail: the baked texture is sampled
//    bilinearly, so a piecewise-linear signal is reproduced exactly except at its
//    kinks, where a gradient jump dg costs about dg*h/4 at texel size h; |dg| is at
//    most 2|g|, so h <= 2*tol/|g| keeps that error under `tolerance` display units;
//    and along every edge the tone curve's bend (display value at the midpoint
//    against the mean of the ends, delta) is resolved when h <= edge * sqrt(tol/delta);
//  - a chart whose display value is constant (and untextured) collapses to one texel.
// Where the map gives its noise (_ILLUMINANCE_*_SIGMA), a step between two
// vertices counts only beyond kNoiseSigmas standard errors of that step.
// A generated chart whose need is concentrated in part of it is split so the
// rest gets a lower density. User bounds clamp it; a chart that does not fit an
// atlas is split.
#pragma once
#include <functional>
#include <vector>

#include "exporter/charts.h"
#include "exporter/scene.h"

namespace lumitex {

// 3: on the Blender spot_room at 64 samples, 2 left 2.3x the texels of the
// 1024-sample bake, 3 1.8x, 4 1.5x (but the spot rim's density fell to 0.72 of a
// clean map's); the error against the 1024-sample map was 10.5, 10.3, 10.2 levels.
constexpr double kNoiseSigmas = 3.0;

struct DensitySettings {
  double min_texels_per_metre = 0.0;     // --texels-per-metre: lower bound for every chart
  double max_texels_per_metre = 1000.0;  // --max-texels-per-metre: upper bound (1 mm texels)
  double tolerance = 2.0 / 255.0;        // --detail-tolerance, in display units (sRGB-encoded [0,1])
  double scale = 1.0;                    // --density-scale: multiplies what the scene needs (trade-off sweeps)
  // --texture-oversampling: textured charts get this many times their ordinary
  // textures' own density. At 1 the atlas grid resamples the texture at its own
  // rate with an arbitrary phase, and the viewer's bilinear filter samples that
  // again: the finest detail (a tiled ceiling's grout lines) loses contrast.
  double texture_oversampling = 1.25;
  int atlas_size = 2048;
  int rect_overhead = 4;  // texels a chart's atlas rectangle adds to its extent at most (pack.h, max_rect_overhead)
};

struct DensityStats {
  size_t clamped_to_maximum = 0, clamped_to_atlas = 0, split_to_fit = 0, collapsed = 0;
  size_t split_for_detail = 0;  // charts split because their need was concentrated in part of them
};

// `display(y)` maps a luminance (or illuminance, for false colour) to the display
// value a viewer sees, in [0,1]; the density rule measures detail in its units.
using DisplayScalar = std::function<double(double)>;

// Sets the densities and texel sizes of every chart; splits charts too large for
// an atlas (so the vector may grow).
void choose_densities(const Scene& scene, const Surface& surface, const DensitySettings& settings,
                      bool quantity_is_illuminance, const DisplayScalar& display, std::vector<Chart>& charts,
                      DensityStats* stats);

// Texel extent of a chart at a density (gutter excluded), at least 1x1.
void chart_size_px(const Chart& chart, double texels_per_metre, int* width, int* height);

// What of each texture the density rule can reach, known before any texture is
// decoded (the reader uses it to keep only those levels; docs/ENGINE.md,
// "Images"). Per texture of the scene's materials: the smallest
// sqrt(uv0 area / area), in uv units per metre, over the triangles whose
// material uses it; 0 where one has no uv area, -1 where none uses it.
std::vector<double> texture_uv_per_metre(const Scene& scene, size_t texture_count);

// The coarsest source mip level of a width x height texture, used at
// `uv_per_metre` at least, that still has at least `max_texels_per_metre`: no
// chart is denser, so no bake or statistic samples a finer level (1 % margin
// for the rasterizer's rounding of a triangle's texel area).
int first_reachable_level(int width, int height, double uv_per_metre, double max_texels_per_metre);

}  // namespace lumitex
