// glTF 2.0 (.gltf or .glb, Draco-compressed or not) with illuminance attributes
// into the engine's Scene, as DESIGN.md's "Input" section says.
#pragma once
#include <string>

#include "exporter/scene.h"
#include "exporter/status.h"

namespace lumitex {

StatusOr<Scene> read_gltf(const std::string& path);

}  // namespace lumitex
