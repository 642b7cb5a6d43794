#include "exporter/shading.h"

#include <algorithm>
#include <cmath>

#include "exporter/texture.h"

namespace lumitex {

static constexpr float kInvPi = float(1.0 / M_PI);

TriangleShader::TriangleShader(const Scene& scene, const SurfaceTriangle& tri, int side, BakeQuantity quantity)
    : scene_(&scene), side_(side), quantity_(quantity) {
  const Primitive& pr = scene.primitives[tri.prim];
  material_ = &scene.materials[pr.material];
  for (int k = 0; k < 3; ++k) {
    uint32_t v = pr.indices[3 * tri.index + k];
    if (!pr.uv0.empty()) uv0_[k] = pr.uv0[v];
    e_front_[k] = pr.illuminance_front_lux[v];
    e_back_[k] = pr.illuminance_back_lux[v];
  }
  linear_ = quantity == BakeQuantity::Illuminance || !material_->textured();
  set_footprint(0.0);
  if (linear_)  // see vertex_value()
    for (int k = 0; k < 3; ++k) vertex_value_[k] = eval(k == 1, k == 2);
  const Material& m = *material_;
  color_only_ = !linear_ && m.color_texture >= 0 && m.ktd_texture < 0 && m.self_lum_texture < 0;
  const float kd = m.kd_from_ktd ? 1.0f - m.ktd : m.kd;
  for (int k = 0; k < 3; ++k) {
    glm::vec3 seen = side ? e_back_[k] : e_front_[k], through = side ? e_front_[k] : e_back_[k];
    factor_[k] = m.color * (kd * seen + m.ktd * through) * kInvPi;
  }
}

void TriangleShader::set_footprint(double out_texels_per_uv_area) {
  const int slots[3] = {material_->color_texture, material_->ktd_texture, material_->self_lum_texture};
  for (int i = 0; i < 3; ++i) {
    if (slots[i] < 0) continue;
    const Texture& t = scene_->textures[slots[i]];
    // Source texels covered by one output texel; above 1 the texture is finer than
    // the output and the mip chain filters over the footprint.
    float lod = 0.0f;
    if (out_texels_per_uv_area > 0) {
      double ratio = double(t.width()) * t.height() / out_texels_per_uv_area;
      lod = ratio > 1.0 ? float(0.5 * std::log2(ratio)) : 0.0f;
    }
    sampler_[i] = TextureSampler(t, lod);
  }
}

glm::vec3 TriangleShader::eval(double b1, double b2) const {
  float w1 = float(b1), w2 = float(b2), w0 = 1.0f - w1 - w2;
  glm::vec3 ef = w0 * e_front_[0] + w1 * e_front_[1] + w2 * e_front_[2];
  glm::vec3 eb = w0 * e_back_[0] + w1 * e_back_[1] + w2 * e_back_[2];
  return eval_with(b1, b2, ef, eb);
}

glm::vec3 TriangleShader::eval_with(double b1, double b2, const glm::vec3& ef, const glm::vec3& eb) const {
  float w1 = float(b1), w2 = float(b2), w0 = 1.0f - w1 - w2;
  if (quantity_ == BakeQuantity::Illuminance) return side_ ? eb : ef;
  const Material& m = *material_;
  glm::vec3 color = m.color, self = m.self_lum_nits;
  float ktd = m.ktd;
  if (m.textured()) {
    glm::vec2 uv = w0 * uv0_[0] + w1 * uv0_[1] + w2 * uv0_[2];
    if (m.color_texture >= 0) color *= glm::vec3(sampler_[0](uv));
    if (m.ktd_texture >= 0) ktd *= sampler_[1](uv).a;
    if (m.self_lum_texture >= 0) self *= glm::vec3(sampler_[2](uv));
  }
  float kd = m.kd_from_ktd ? 1.0f - ktd : m.kd;
  glm::vec3 e_seen = side_ ? eb : ef, e_through = side_ ? ef : eb;
  return color * (kd * e_seen + ktd * e_through) * kInvPi + self;
}

}  // namespace lumitex
