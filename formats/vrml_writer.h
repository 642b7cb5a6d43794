// VRML97 output: one Shape per atlas and side, the atlas as an ImageTexture and
// no Material, so browsers show the texels as they are (VRML's unlit rule).
#pragma once
#include <string>
#include <vector>

#include "exporter/pipeline.h"
#include "exporter/status.h"
#include "formats/writer_common.h"

namespace lumitex {

struct VrmlWriteOptions {
  bool gzip = false;  // --gzip: write .wrz (gzip-compressed VRML)
};

struct VrmlWriteStats {
  size_t triangles = 0, coordinates = 0, texture_coordinates = 0;
  int position_decimals = 0, uv_decimals = 0;
};

// The whole file as text.
std::string vrml_text(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                      VrmlWriteStats* stats);

Status write_vrml_output(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                         const std::string& path, const VrmlWriteOptions& options, VrmlWriteStats* stats);

}  // namespace lumitex
