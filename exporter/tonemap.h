// Mapping luminance to display values (paper 2.3), with parameters computed once
// for the whole scene so every atlas and both writers agree.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace lumitex {

enum class ToneOperator { Reinhard, Ward, Linear, Aces };
const char* to_string(ToneOperator op);
bool parse_tone_operator(const std::string& name, ToneOperator* op);

// Photometric luminance (CIE Y) of linear Rec.709/sRGB primaries.
constexpr float kLumaR = 0.2126f, kLumaG = 0.7152f, kLumaB = 0.0722f;
inline float luminance_y(const glm::vec3& rgb) { return kLumaR * rgb.r + kLumaG * rgb.g + kLumaB * rgb.b; }

// What the user asked for; a negative value means "compute it from the scene".
struct ToneMapSettings {
  ToneOperator op = ToneOperator::Reinhard;
  double key = -1.0;               // Reinhard/linear/ACES: the log-average maps to this (default 0.18)
  double white_nits = -1.0;        // Reinhard: luminance that maps to display white (default: scene maximum)
  double exposure = -1.0;          // linear/ACES: display value per nit (default key / log-average)
  double display_max_nits = 100.0; // Ward: the display's maximum luminance
};

// Area-weighted statistics of the scene's luminance (nits) and illuminance on the
// visible sides (lux), from deterministic samples over every surface.
struct SceneStats {
  double area_m2 = 0.0;
  size_t samples = 0;
  double log_average_nits = 0.0;  // exp(mean(log(delta + Y))), delta = 1e-4 nits
  double max_nits = 0.0;
  double max_lux = 0.0;
  // Area-weighted percentiles of Y: index 0..4 = 1st, 5th, 50th, 95th, 99th.
  std::array<double, 5> luminance_percentiles_nits{};
  std::array<double, 5> illuminance_percentiles_lux{};
  double min_positive_nits = 0.0, min_positive_lux = 0.0;
};

// The resolved operator: everything needed to map one texel.
struct ToneMapper {
  ToneOperator op = ToneOperator::Reinhard;
  double log_average_nits = 1.0;
  double key = 0.18;
  double scale = 1.0;        // nits -> operator input (Reinhard: key/Lavg; linear/ACES: exposure; Ward: sf/Ldmax)
  double white_nits = 0.0;   // Reinhard only; +inf when disabled
  double ward_sf = 0.0;      // Ward only: the contrast-based scale factor, display nits per world nit
  double display_max_nits = 100.0;

  // Display-linear RGB; may exceed 1 (the caller clips and counts). Inline,
  // so that a loop over texels holding the mapper in a local copy works out
  // the parameters' part (1 / lw^2 below) once, not per texel.
  glm::vec3 map(const glm::vec3& nits) const {
    switch (op) {
      case ToneOperator::Reinhard: {
        // Compress the luminance, keep the chromaticity: rgb * Ld / Y.
        // map_y(y) / y with one division per texel, not three:
        // ls (1 + ls / lw^2) / (1 + ls) / y = scale (1 + ls / lw^2) / (1 + ls).
        double y = luminance_y(nits);
        if (!(y > 0)) return glm::vec3(0.0f);
        const double ls = scale * y, lw = scale * white_nits, inv_lw2 = 1.0 / (lw * lw);
        return nits * float(scale * (1.0 + ls * inv_lw2) / (1.0 + ls));
      }
      case ToneOperator::Ward:
      case ToneOperator::Linear: return nits * float(scale);
      case ToneOperator::Aces:
        return glm::vec3(aces_fit(scale * nits.r), aces_fit(scale * nits.g), aces_fit(scale * nits.b));
    }
    return glm::vec3(0.0f);
  }
  // Narkowicz 2015, a fit of the ACES reference rendering transform.
  static double aces_fit(double x) { return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14); }
  // Same on the luminance alone (for density decisions).
  double map_y(double nits) const;
};

ToneMapper make_tone_mapper(const ToneMapSettings& settings, const SceneStats& stats);

// Display-linear [0,1] to sRGB-encoded 8 bits, with a 4x4 ordered dither keyed by
// the atlas pixel, so banding breaks up and output stays deterministic. 0 maps to
// 0 and anything >= 1 to 255 exactly.
class SrgbEncoder {
public:
  SrgbEncoder();
  uint8_t encode(float linear, int px, int py) const { return encode_dithered(lut_.data(), linear, threshold(px, py)); }
  // The three channels of one pixel, the same bytes as three encode() calls
  // (inline, and the dither threshold looked up once: the atlases' hot path).
  void encode_rgb(const glm::vec3& linear, int px, int py, uint8_t* rgb) const {
    encode_rgb(lut_.data(), linear, px, py, rgb);
  }
  // The same with the table's address in hand (table()), for loops that store
  // bytes: a byte store may alias anything, so the compiler would otherwise
  // load the vector's pointer again at every texel.
  const float* table() const { return lut_.data(); }
  static void encode_rgb(const float* table, const glm::vec3& linear, int px, int py, uint8_t* rgb) {
    const float d = threshold(px, py);
    rgb[0] = encode_dithered(table, linear.r, d);
    rgb[1] = encode_dithered(table, linear.g, d);
    rgb[2] = encode_dithered(table, linear.b, d);
  }
  // Bayer 4x4 thresholds b; a pixel's dither offset is (b + 0.5) / 16. A
  // period of 4 puts an atlas's repeats 4 texels left and 4 rows up, both
  // within deflate's 32 KB window at 2048 texels a row (8 rows up is not), so
  // smooth light compresses 20 % smaller than under an 8x8 dither; 16
  // thresholds still split a level in sixteenths (docs/BENCHMARKS.md).
  static constexpr int kDitherPeriod = 4;  // texels across and rows down
  static float threshold(int px, int py) { return (kBayer4[(py & 3) * kDitherPeriod + (px & 3)] + 0.5f) / 16.0f; }
  static float srgb_from_linear(float linear);  // exact curve, for tests and the LUT
  static float linear_from_srgb(float encoded);
  static constexpr int kLutSize = 4096;
  static constexpr float kToeEnd = 0.0031308f;  // below it the curve is linear:
  static constexpr float kToeScale = 255.0f * 12.92f;  // 8-bit levels per unit there

private:
  static constexpr uint8_t kBayer4[16] = {0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5};
  static uint8_t encode_dithered(const float* lut, float c, float d) {
    if (!(c > 0.0f)) return 0;
    if (c >= 1.0f) return 255;
    // The sRGB curve is steep near 0; the exact toe keeps the LUT's error there small.
    const float f = c * kLutSize;
    const int i = int(f);
    const float t = f - float(i);
    const float v = c < kToeEnd ? kToeScale * c : lut[i] + t * (lut[i + 1] - lut[i]);
    const int q = int(v + d);
    return uint8_t(q < 255 ? q : 255);
  }
  std::vector<float> lut_;  // kLutSize + 1 samples of 255 * srgb(i / kLutSize)
};

}  // namespace lumitex
