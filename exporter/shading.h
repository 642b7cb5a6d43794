// The paper's luminance at a point of a triangle (section 2.2):
//   L = color * (kd * E+ + ktd * E-) / pi + SelfLum          (front)
//   L = color * (kd * E- + ktd * E+) / pi + SelfLum          (back of a double-sided surface)
// with E+/E- interpolated linearly from the vertices and textures sampled at the
// interpolated TEXCOORD_0. Or, for false colour of illuminance, the illuminance on
// the side being shown.
#pragma once
#include <glm/glm.hpp>

#include "exporter/charts.h"
#include "exporter/scene.h"
#include "exporter/texture.h"

namespace lumitex {

enum class BakeQuantity { Luminance, Illuminance };

class TriangleShader {
public:
  TriangleShader(const Scene& scene, const SurfaceTriangle& tri, int side, BakeQuantity quantity);

  // Value at barycentric coordinates (b1, b2) for corners 1 and 2 (b0 = 1 - b1 - b2),
  // sampling each texture slot (color, ktd, SelfLum) at the mip level set_footprint chose.
  glm::vec3 eval(double b1, double b2) const;
  // The same with the illuminance on both sides given (lux), not interpolated:
  // `lumitex measure` evaluates an analytic light this way.
  glm::vec3 eval_with(double b1, double b2, const glm::vec3& e_front, const glm::vec3& e_back) const;

  // True when the value is linear over the triangle (no texture involved): then it
  // equals the interpolation of vertex_value(), which the bake's fast path uses.
  // Only a linear shader's corners are evaluated (zero otherwise): a textured
  // triangle's three lookups at level 0 were 6 % of the textured kernel at 50
  // texels/m, for values nothing read.
  bool linear() const { return linear_; }
  glm::vec3 vertex_value(int k) const { return vertex_value_[k]; }

  // When only the base colour is textured, L = tex(uv) * A + SelfLum with A
  // linear over the triangle: the bake's textured fast path uses these.
  bool color_texture_only() const { return color_only_; }
  glm::vec3 color_factor(int k) const { return factor_[k]; }  // A at corner k
  glm::vec2 uv0(int k) const { return uv0_[k]; }
  glm::vec3 self_luminance() const { return material_->self_lum_nits; }
  const TextureSampler& color_sampler() const { return sampler_[0]; }

  // Per texture slot: source texels per unit of uv0 area, for the footprint filter.
  // Set the mip level of each slot from the ratio of output texel area to uv0 area.
  void set_footprint(double output_texels_per_uv0_area);
  const Material& material() const { return *material_; }

private:
  const Scene* scene_;
  const Material* material_;
  int side_;
  BakeQuantity quantity_;
  bool linear_;
  bool color_only_ = false;
  glm::vec3 factor_[3];
  glm::vec2 uv0_[3]{};
  glm::vec3 e_front_[3], e_back_[3];
  glm::vec3 vertex_value_[3]{};
  TextureSampler sampler_[3];  // per textured slot, at the level set_footprint chose
};

}  // namespace lumitex
