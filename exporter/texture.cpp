#include "exporter/texture.h"

namespace lumitex {

TextureSampler::TextureSampler(const Texture& t, float lod) {
  // lod counts from the source image; levels[i] is its level first_level + i.
  if (t.levels.empty()) return;  // not decoded (never sampled)
  const int first = t.first_level, last = first + int(t.levels.size()) - 1;
  if (!(lod > float(first)) || last == first) {
    a_ = level(t.levels[0], t.wrap_s, t.wrap_t);
  } else if (lod >= float(last)) {
    a_ = level(t.levels.back(), t.wrap_s, t.wrap_t);
  } else {
    const int l = int(lod);
    a_ = level(t.levels[l - first], t.wrap_s, t.wrap_t);
    f_ = lod - float(l);
    if (f_ != 0.0f) {
      b_ = level(t.levels[l - first + 1], t.wrap_s, t.wrap_t);
      two_ = true;
    }
  }
}

glm::vec4 sample_level(const TextureLevel& lv, Wrap ws, Wrap wt, glm::vec2 uv) {
  return TextureSampler::vec4_of(TextureSampler::bilinear<false>(TextureSampler::level(lv, ws, wt), uv));
}

glm::vec4 sample_texture(const Texture& t, glm::vec2 uv, float lod) { return TextureSampler(t, lod)(uv); }

}  // namespace lumitex
