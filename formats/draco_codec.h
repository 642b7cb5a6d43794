// Draco compression of output meshes (positions + one set of texture
// coordinates), and the measurement of what decoding gives back.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/status.h"

namespace lumitex {

struct TexturedMesh {
  std::vector<glm::vec3> positions;  // metres, relative to the output's origin
  std::vector<glm::vec2> uv;         // atlas coordinates, glTF convention
  std::vector<uint32_t> indices;
};

struct DracoSettings {
  int position_bits = 16;
  int uv_bits = 14;
  // One grid for every primitive of a file (Draco's explicit quantisation), so a
  // vertex two primitives share decodes to one position in both: no pinholes.
  // range 0: each primitive's own bounding box (Draco's default).
  glm::vec3 position_origin{0.0f};
  float position_range = 0.0f;
  glm::vec2 uv_origin{0.0f};
  float uv_range = 0.0f;
  int speed = 5;  // Draco's encoding/decoding speed 0 (smallest) .. 10 (fastest)
};

// Bits so that the quantisation error (half a step over the attribute's range)
// stays within `tolerance`; Draco accepts 1..30.
int quantization_bits(double range, double tolerance);

struct DracoEncoded {
  std::vector<uint8_t> bytes;
  int position_id = -1, uv_id = -1;  // Draco attribute unique ids for the glTF extension
  TexturedMesh decoded;              // what a decoder gets back (the file's truth)
};

StatusOr<DracoEncoded> draco_encode(const TexturedMesh& mesh, const DracoSettings& settings);
StatusOr<TexturedMesh> draco_decode(const uint8_t* data, size_t size, int position_id, int uv_id);

// Worst position error (metres) and texture-coordinate error (uv units) of a
// decoded mesh against the original, matching triangles by position (Draco may
// reorder triangles, their corners and vertices).
struct DecodeError {
  double position = 0.0;  // Euclidean
  double uv = 0.0;        // per axis (the larger of |du|, |dv|)
  bool matched = true;  // every decoded triangle found its original, facing the same way
  size_t flipped = 0;   // decoded triangles whose winding (facing) is reversed
};
DecodeError compare_meshes(const TexturedMesh& original, const TexturedMesh& decoded, double position_tolerance);

}  // namespace lumitex
