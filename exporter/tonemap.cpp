#include "exporter/tonemap.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lumitex {

const char* to_string(ToneOperator op) {
  switch (op) {
    case ToneOperator::Reinhard: return "reinhard";
    case ToneOperator::Ward: return "ward";
    case ToneOperator::Linear: return "linear";
    case ToneOperator::Aces: return "aces";
  }
  return "?";
}

bool parse_tone_operator(const std::string& name, ToneOperator* op) {
  for (ToneOperator o : {ToneOperator::Reinhard, ToneOperator::Ward, ToneOperator::Linear, ToneOperator::Aces})
    if (name == to_string(o)) { *op = o; return true; }
  return false;
}

ToneMapper make_tone_mapper(const ToneMapSettings& s, const SceneStats& stats) {
  ToneMapper m;
  m.op = s.op;
  m.log_average_nits = std::max(stats.log_average_nits, 1e-9);
  m.key = s.key > 0 ? s.key : 0.18;
  m.display_max_nits = s.display_max_nits > 0 ? s.display_max_nits : 100.0;
  switch (s.op) {
    case ToneOperator::Reinhard:
      m.scale = m.key / m.log_average_nits;
      // Reinhard et al. 2002: by default the white point is the scene's maximum
      // luminance, so the brightest point maps exactly to display white.
      m.white_nits = s.white_nits > 0 ? s.white_nits : std::max(stats.max_nits, 1e-9);
      break;
    case ToneOperator::Ward: {
      // Ward 1994: sf = [(1.219 + (Ldmax/2)^0.4) / (1.219 + Lwa^0.4)]^2.5 maps world
      // nits to display nits; divided by Ldmax it gives display-linear values.
      double num = 1.219 + std::pow(m.display_max_nits / 2.0, 0.4);
      double den = 1.219 + std::pow(m.log_average_nits, 0.4);
      m.ward_sf = std::pow(num / den, 2.5);
      m.scale = m.ward_sf / m.display_max_nits;
      break;
    }
    case ToneOperator::Linear:
    case ToneOperator::Aces:
      m.scale = s.exposure > 0 ? s.exposure : m.key / m.log_average_nits;
      break;
  }
  return m;
}

double ToneMapper::map_y(double y) const {
  if (!(y > 0)) return 0.0;
  switch (op) {
    case ToneOperator::Reinhard: {
      double ls = scale * y, lw = scale * white_nits;
      return ls * (1.0 + ls / (lw * lw)) / (1.0 + ls);
    }
    case ToneOperator::Ward:
    case ToneOperator::Linear: return scale * y;
    case ToneOperator::Aces: return aces_fit(scale * y);
  }
  return 0.0;
}

float SrgbEncoder::srgb_from_linear(float c) {
  if (!(c > 0.0f)) return 0.0f;
  if (c >= 1.0f) return 1.0f;
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float SrgbEncoder::linear_from_srgb(float e) {
  if (!(e > 0.0f)) return 0.0f;
  if (e >= 1.0f) return 1.0f;
  return e <= 0.04045f ? e / 12.92f : std::pow((e + 0.055f) / 1.055f, 2.4f);
}

SrgbEncoder::SrgbEncoder() : lut_(kLutSize + 1) {
  for (int i = 0; i <= kLutSize; ++i) lut_[i] = 255.0f * srgb_from_linear(float(i) / kLutSize);
}

}  // namespace lumitex
