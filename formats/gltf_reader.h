// glTF 2.0 (.gltf or .glb, Draco-compressed or not) with illuminance attributes
// into the engine's Scene, as DESIGN.md's "Input" section says.
#pragma once
#include <cstdint>
#include <string>

#include "exporter/scene.h"
#include "exporter/status.h"

namespace lumitex {

struct ReadOptions {
  // External buffers and images must sit in the input's folder or below it;
  // absolute paths, '..' escapes and URLs are refused unless this is set.
  bool allow_outside_uris = false;
  // Inputs whose declared sizes (accessors, images) would need more memory than
  // this are refused before anything is allocated for them.
  uint64_t max_memory_bytes = uint64_t(8) << 30;
  // Reading an output to see what it shows (`lumitex measure`): illuminance is
  // optional (zeros when absent) and COLOR_0 is read into Primitive::color0.
  bool shown_output = false;
  // The densest chart the export may make (--max-texels-per-metre): texture
  // levels finer than it can reach are not kept (0: every level).
  double max_texels_per_metre = 0.0;
};

StatusOr<Scene> read_gltf(const std::string& path, const ReadOptions& options = ReadOptions());

// The same from bytes in memory (`name` for messages; external URIs resolve
// against `base_dir`). glb or JSON is told by the content.
StatusOr<Scene> read_gltf_memory(const uint8_t* data, size_t size, const std::string& name, const std::string& base_dir,
                                 const ReadOptions& options = ReadOptions());

}  // namespace lumitex
