// The export pipeline, one flat function a reader can follow top to bottom:
//   statistics -> display mapping -> charts -> densities -> packing -> bake -> meshes -> simplify
// Writers in formats/ take the BakedScene unchanged; atlas images stream to a sink
// as they are finished, so only a few are in memory at once.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/bake.h"
#include "exporter/charts.h"
#include "exporter/density.h"
#include "exporter/falsecolor.h"
#include "exporter/pack.h"
#include "exporter/report.h"
#include "exporter/scene.h"
#include "exporter/simplify.h"
#include "exporter/status.h"
#include "exporter/tonemap.h"

namespace lumitex {

struct ExportSettings {
  ChartSettings charts;
  DensitySettings density;      // atlas_size and rect_overhead are set from `pack`
  PackSettings pack;
  ToneMapSettings tone;
  SimplifySettings simplify;    // stage 8: fewer triangles showing the same texels
  FalseColorQuantity false_color = FalseColorQuantity::None;
  FalseColorTable false_color_table;  // empty: the default logarithmic scale
  bool chart_colors = false;  // --chart-colors: each chart one flat colour; the layout is the same as without
  int threads = 0;                    // 0: all cores
  size_t stats_samples = size_t(1) << 20;  // area-weighted samples for the scene statistics
  bool keep_coverage = false;  // hand the sink which texels triangles set (not the gutter fill): seam checks
  // Progress: stage name and fraction done; may be called from worker threads.
  std::function<void(const std::string& stage, double fraction)> progress;
};

// One output primitive: the triangles of one source node shown with one atlas,
// on one side. Back-side triangles are wound so their baked side faces the viewer.
struct OutputPrimitive {
  int node = -1;
  int atlas = -1;
  int side = 0;
  std::vector<glm::dvec3> positions_m;  // world space
  std::vector<glm::vec2> uv;            // atlas coordinates, glTF convention (v down, [0,1])
  std::vector<uint32_t> indices;        // 3 per triangle
  std::vector<SurfaceTriangle> source;  // per triangle: where it came from (empty once simplified)
  std::vector<uint32_t> chart;          // per triangle: index into BakedScene::charts
};

// One finished atlas, handed to the sink (from a worker thread; the sink must be
// safe to call concurrently for different atlases). The pixels live until it returns.
struct AtlasImage {
  int index = 0;
  int size = 0;                  // width = height, texels
  const uint8_t* rgb = nullptr;  // size*size*3, sRGB 8-bit, top row first
  const uint8_t* baked = nullptr;  // with ExportSettings::keep_coverage: size*size, 1 where a triangle set the texel
};
using AtlasSink = std::function<Status(const AtlasImage&)>;

struct BakedScene {
  std::vector<OutputPrimitive> primitives;  // the illumination map's triangles on the atlases, with their sources
  std::vector<OutputPrimitive> simplified;  // stage 8's meshes (empty with simplification off)
  bool is_simplified = false;
  // What the VRML and glTF writers write: the simplified meshes, or the map's own.
  const std::vector<OutputPrimitive>& output_meshes() const { return is_simplified ? simplified : primitives; }
  std::vector<int> atlas_sizes;
  SceneStats stats;
  DisplayMapping mapping;        // the tone mapping (or false-colour table) every atlas used
  FalseColorQuantity false_color = FalseColorQuantity::None;
  std::vector<Chart> charts;     // placed charts (for tests and tools)
  Surface surface;
  Report report;
};

StatusOr<BakedScene> bake_scene(const Scene& scene, const ExportSettings& settings, const AtlasSink& sink);
// bake_scene, freeing each of the scene's source textures once the last chart
// that samples it is baked (a texture no chart samples, before the bake): the
// atlases baked after it and the simplification reuse its memory. The same
// BakedScene and atlases as bake_scene; afterwards scene.textures keep their
// names, sizes and wrap modes but no levels. For a caller that samples no
// source texture after the bake (the vertex-colour baseline and the lightmap
// scene do). On an error some textures may already have been freed.
StatusOr<BakedScene> bake_scene_freeing_textures(Scene& scene, const ExportSettings& settings, const AtlasSink& sink);

// Scene statistics from deterministic area-weighted samples (stage 1).
// Textures are sampled as a chart of max_texels_per_metre would sample them (0:
// at their finest level), so the statistics never need a level the bake cannot
// reach (texture_uv_per_metre, first_reachable_level).
SceneStats compute_scene_stats(const Scene& scene, const Surface& surface, size_t sample_budget,
                               double max_texels_per_metre = 0.0);

// The output meshes of placed charts (the last stage), in a fixed order.
std::vector<OutputPrimitive> build_output_primitives(const Scene& scene, const Surface& surface,
                                                     const std::vector<Chart>& charts,
                                                     const std::vector<int>& atlas_sizes);

}  // namespace lumitex
