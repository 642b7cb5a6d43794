#include "formats/writer_common.h"

#include <charconv>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

namespace lumitex {

OutputFrame output_frame(const BakedScene& b) {
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const OutputPrimitive& p : b.output_meshes())
    for (const glm::dvec3& q : p.positions_m) { lo = glm::min(lo, q); hi = glm::max(hi, q); }
  OutputFrame f;
  if (lo.x > hi.x) return f;
  f.origin = 0.5 * (lo + hi);
  f.extent_m = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-9});
  double min_alt = 0.0;
  for (const OutputPrimitive& p : b.output_meshes())
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
      const glm::dvec3 &a = p.positions_m[p.indices[t]], &c = p.positions_m[p.indices[t + 1]], &d = p.positions_m[p.indices[t + 2]];
      double area2 = glm::length(glm::cross(c - a, d - a));
      double longest = std::max({glm::length(c - a), glm::length(d - c), glm::length(a - d)});
      if (!(area2 > 0) || !(longest > 0)) continue;
      double alt = area2 / longest;
      if (min_alt == 0.0 || alt < min_alt) min_alt = alt;
    }
  f.min_altitude_m = min_alt;
  return f;
}

double uv_tolerance(const BakedScene& b) {
  int s = 1;
  for (int a : b.atlas_sizes) s = std::max(s, a);
  return 1.0 / (8.0 * s);
}

void camera_pose(const Camera& c, glm::dvec3* t, glm::dquat* r) {
  *t = glm::dvec3(c.world[3]);
  glm::dmat3 m(c.world);
  for (int k = 0; k < 3; ++k) m[k] = glm::normalize(m[k]);
  *r = glm::normalize(glm::quat_cast(m));
}

std::string format_fixed(double v, int decimals) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string s(buf, res.ptr);
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  if (s == "-0" || s.empty()) s = "0";
  return s;
}

}  // namespace lumitex
