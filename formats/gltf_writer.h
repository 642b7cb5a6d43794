// glTF 2.0 output: unlit materials whose base colour is an atlas, meshes
// compressed with KHR_draco_mesh_compression (or plain), node names and cameras.
#pragma once
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exporter/pipeline.h"
#include "exporter/status.h"
#include "formats/writer_common.h"

namespace lumitex {

struct GltfWriteOptions {
  bool draco = true;      // --no-draco writes plain accessors
  int draco_speed = 5;    // --draco-speed 0 (smallest) .. 10 (fastest)
  bool separate = false;  // --gltf-separate: .gltf + .bin + image files instead of one .glb
  int position_bits = 0, uv_bits = 0;  // --draco-bits P,T: Draco quantisation instead of the tolerances' (0: automatic)
};

struct GltfWriteStats {
  size_t triangles = 0, vertices = 0;
  int position_bits = 0, uv_bits = 0;            // Draco quantisation (0: not compressed)
  double position_tolerance_m = 0, uv_tolerance_texels = 0;
  double worst_position_error_m = 0;             // measured by decoding what was written
  double worst_uv_error_texels = 0;
};

class GltfBuilder;
// Adds the scene's cameras as nodes (world pose as translation + rotation) to `roots`.
void append_cameras(const Scene& scene, const OutputFrame& frame, GltfBuilder& builder, nlohmann::ordered_json& roots);

// Adds one node and mesh per source node (named as the node, placed at the frame's
// origin) from its primitives, the cameras, and the scene that lists them.
void append_scene(const Scene& scene, const OutputFrame& frame, const std::map<int, nlohmann::ordered_json>& prims_by_node,
                  const std::string& name, GltfBuilder& builder);

// Writes `path` (.glb, or .gltf with `bin_name` written to `bin_path`).
Status write_gltf_output(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                         const std::string& path, const std::string& bin_path, const std::string& bin_name,
                         const GltfWriteOptions& options, GltfWriteStats* stats);

}  // namespace lumitex
