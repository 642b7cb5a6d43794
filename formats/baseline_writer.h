// The paper's Figure 1 approach, to compare with: the ordinary textures times the
// tone-mapped vertex illuminance in COLOR_0, unlit (`--baseline vertex-color`).
// Texture x colour can only darken, so bright spots on textured surfaces flatten.
#pragma once
#include <string>

#include "exporter/pipeline.h"
#include "exporter/status.h"

namespace lumitex {

struct BaselineStats {
  size_t triangles = 0, vertices = 0;
};

Status write_vertex_color_baseline(const Scene& scene, const BakedScene& baked, const std::string& path, BaselineStats* stats);

}  // namespace lumitex
