#include "exporter/scene.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lumitex {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Primitive& p : primitives) n += p.triangle_count();
  return n;
}

TextureLevel halve_level(const TextureLevel& src) {
  TextureLevel dst;
  dst.width = std::max(1, src.width / 2);
  dst.height = std::max(1, src.height / 2);
  dst.texels.resize(size_t(dst.width) * dst.height);
  // Box filter over the 2x2 source block (at an odd edge, the last column or
  // row counted twice).
  for (int y = 0; y < dst.height; ++y)
    for (int x = 0; x < dst.width; ++x) {
      const int x0 = std::min(src.width - 1, 2 * x), x1 = std::min(src.width - 1, 2 * x + 1);
      const int y0 = std::min(src.height - 1, 2 * y), y1 = std::min(src.height - 1, 2 * y + 1);
      auto at = [&](int sx, int sy) -> const glm::vec4& { return src.texels[size_t(sy) * src.width + sx]; };
      dst.texels[size_t(y) * dst.width + x] = box_average(at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
    }
  return dst;
}

void build_mips(Texture& t) {
  t.levels.resize(1);
  t.first_level = 0;
  t.source_width = t.levels[0].width;
  t.source_height = t.levels[0].height;
  while (t.levels.back().width > 1 || t.levels.back().height > 1) t.levels.push_back(halve_level(t.levels.back()));
}

void drop_finer_levels(Texture& t, int level) {
  const int drop = std::clamp(level - t.first_level, 0, int(t.levels.size()) - 1);
  if (drop == 0) return;
  t.levels.erase(t.levels.begin(), t.levels.begin() + drop);
  t.levels.shrink_to_fit();
  t.first_level += drop;
}

static std::string where(const Scene& s, const Primitive& p) {
  std::ostringstream o;
  o << s.source << ": mesh '" << p.mesh_name << "' (" << p.mesh << ") primitive " << p.primitive;
  return o.str();
}

static bool bad_lux(const glm::vec3& e) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(e[c]) || e[c] < 0.0f) return true;
  return false;
}

Status validate_scene(const Scene& s) {
  for (size_t t = 0; t < s.textures.size(); ++t) {
    const Texture& tx = s.textures[t];
    if (tx.levels.empty() || tx.width() <= 0 || tx.height() <= 0 || tx.levels[0].width <= 0 || tx.levels[0].height <= 0 ||
        tx.levels[0].texels.size() != size_t(tx.levels[0].width) * tx.levels[0].height)
      return Status::error(s.source + ": texture '" + tx.name + "' has no decoded image");
  }
  for (const Material& m : s.materials) {
    for (int ti : {m.color_texture, m.ktd_texture, m.self_lum_texture})
      if (ti >= int(s.textures.size())) return Status::error(s.source + ": material '" + m.name + "' names a missing texture");
  }
  for (const Primitive& p : s.primitives) {
    size_t n = p.positions_m.size();
    if (p.material < 0 || p.material >= int(s.materials.size())) return Status::error(where(s, p) + ": no material");
    if (p.illuminance_front_lux.size() != n || p.illuminance_back_lux.size() != n)
      return Status::error(where(s, p) + ": illuminance attributes do not match POSITION's count");
    if ((!p.illuminance_front_sigma_lux.empty() && p.illuminance_front_sigma_lux.size() != n) ||
        (!p.illuminance_back_sigma_lux.empty() && p.illuminance_back_sigma_lux.size() != n))
      return Status::error(where(s, p) + ": illuminance noise attributes do not match POSITION's count");
    if (!p.uv0.empty() && p.uv0.size() != n) return Status::error(where(s, p) + ": TEXCOORD_0 does not match POSITION's count");
    if (!p.uv1.empty() && p.uv1.size() != n) return Status::error(where(s, p) + ": TEXCOORD_1 does not match POSITION's count");
    if (p.indices.size() % 3) return Status::error(where(s, p) + ": index count is not a multiple of 3");
    if (s.materials[p.material].textured() && p.uv0.empty())
      return Status::error(where(s, p) + ": material '" + s.materials[p.material].name + "' is textured but the primitive has no TEXCOORD_0");
    for (size_t i = 0; i < p.indices.size(); ++i)
      if (p.indices[i] >= n) {
        std::ostringstream o;
        o << where(s, p) << ": index " << p.indices[i] << " at position " << i << " is out of range (" << n << " vertices)";
        return Status::error(o.str());
      }
    for (size_t v = 0; v < n; ++v) {
      const glm::dvec3& q = p.positions_m[v];
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
        std::ostringstream o;
        o << where(s, p) << ": POSITION of vertex " << v << " is not finite";
        return Status::error(o.str());
      }
      // Beyond this, squared distances overflow and no renderer could show it.
      if (std::fabs(q.x) > 1e12 || std::fabs(q.y) > 1e12 || std::fabs(q.z) > 1e12) {
        std::ostringstream o;
        o << where(s, p) << ": vertex " << v << " lies " << std::max({std::fabs(q.x), std::fabs(q.y), std::fabs(q.z)})
          << " m from the origin (after its node's transform); lumitex accepts up to 1e12 m";
        return Status::error(o.str());
      }
      for (int side = 0; side < 2; ++side) {
        const std::vector<glm::vec3>& sigma = side ? p.illuminance_back_sigma_lux : p.illuminance_front_sigma_lux;
        if (!sigma.empty() && bad_lux(sigma[v])) {
          std::ostringstream o;
          o << where(s, p) << ": " << (side ? "_ILLUMINANCE_BACK_SIGMA" : "_ILLUMINANCE_FRONT_SIGMA") << " of vertex " << v
            << " is " << sigma[v].x << ", " << sigma[v].y << ", " << sigma[v].z << " (must be finite and >= 0 lux)";
          return Status::error(o.str());
        }
        const glm::vec3& e = side ? p.illuminance_back_lux[v] : p.illuminance_front_lux[v];
        if (bad_lux(e)) {
          std::ostringstream o;
          o << where(s, p) << ": " << (side ? "_ILLUMINANCE_BACK" : "_ILLUMINANCE_FRONT") << " of vertex " << v
            << " is " << e.x << ", " << e.y << ", " << e.z << " (must be finite and >= 0 lux)";
          return Status::error(o.str());
        }
      }
      for (const auto* uv : {&p.uv0, &p.uv1})
        if (!uv->empty() && (!std::isfinite((*uv)[v].x) || !std::isfinite((*uv)[v].y))) {
          std::ostringstream o;
          o << where(s, p) << ": " << (uv == &p.uv0 ? "TEXCOORD_0" : "TEXCOORD_1") << " of vertex " << v << " is not finite";
          return Status::error(o.str());
        }
    }
  }
  return Status();
}

}  // namespace lumitex
