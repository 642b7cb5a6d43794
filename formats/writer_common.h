// What both writers need from the baked scene: where its origin is (outputs are
// written relative to it, so single-precision viewers keep their precision far
// from the world origin) and how finely to write numbers.
#pragma once
#include <algorithm>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/pipeline.h"

namespace lumitex {

// One atlas image as written: its file name in the output folder and where its
// bytes are now (the temporary folder, before the outputs are committed).
struct AtlasFile {
  std::string name, path, mime;
};

struct OutputFrame {
  glm::dvec3 origin{0.0};   // centre of the output's bounding box, metres
  double extent_m = 1.0;    // largest side of that box
  double min_altitude_m = 0.0;  // smallest altitude of any output triangle with area (0: none)
};
OutputFrame output_frame(const BakedScene& baked);

// Position tolerance of both writers: extent / 2^17 (7.6 um per metre of scene),
// or an eighth of the thinnest triangle's altitude if that is smaller (a sliver
// must not collapse or turn over when quantised), but not below extent / 2^30
// (Draco's finest quantisation).
inline double position_tolerance_m(const OutputFrame& f) {
  double t = f.extent_m / 131072.0;
  if (f.min_altitude_m > 0) t = std::min(t, f.min_altitude_m / 8.0);
  return std::max(t, f.extent_m / 1073741824.0);
}

// Texture-coordinate tolerance in uv units: 1/8 texel of the largest atlas.
double uv_tolerance(const BakedScene& baked);

// A camera's pose as translation and unit quaternion (x, y, z, w).
void camera_pose(const Camera& c, glm::dvec3* translation, glm::dquat* rotation);

// Shortest decimal text with `decimals` digits after the point at most (trailing
// zeros dropped, "-0" written as "0").
std::string format_fixed(double v, int decimals);

}  // namespace lumitex
