// Texture sampling as a glTF viewer does it: bilinear within a level, linear
// between levels (trilinear), with the sampler's wrap modes.
#pragma once
#include <glm/glm.hpp>

#include "exporter/scene.h"

namespace lumitex {

// uv in glTF convention ((0,0) is the image's top-left corner); lod 0 is the full
// image, each step halves it; lod is clamped to the chain.
glm::vec4 sample_texture(const Texture& texture, glm::vec2 uv, float lod);

// Bilinear lookup in one level.
glm::vec4 sample_level(const TextureLevel& level, Wrap wrap_s, Wrap wrap_t, glm::vec2 uv);

}  // namespace lumitex
