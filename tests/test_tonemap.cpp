// Tone-mapping operators: 0 maps to 0, monotone, their documented saturation, and
// parameters computed from a scene of known luminance; the sRGB encoder.
#include <gtest/gtest.h>

#include <cmath>

#include "exporter/pipeline.h"
#include "exporter/tonemap.h"
#include "tests/test_util.h"

using namespace lumitex;

namespace {

SceneStats stats(double log_avg, double max) {
  SceneStats s;
  s.log_average_nits = log_avg;
  s.max_nits = max;
  return s;
}

}  // namespace

TEST(ToneMap, EveryOperatorMapsZeroToZeroAndIsMonotone) {
  for (ToneOperator op : {ToneOperator::Reinhard, ToneOperator::Ward, ToneOperator::Linear, ToneOperator::Aces}) {
    ToneMapSettings st;
    st.op = op;
    ToneMapper m = make_tone_mapper(st, stats(10.0, 5000.0));
    EXPECT_EQ(m.map(glm::vec3(0.0f)), glm::vec3(0.0f)) << to_string(op);
    EXPECT_EQ(m.map_y(0.0), 0.0) << to_string(op);
    double prev = -1;
    for (double y = 1e-4; y < 1e5; y *= 1.1) {
      double d = m.map_y(y);
      ASSERT_GT(d, prev) << to_string(op) << " at " << y;
      prev = d;
    }
  }
}

TEST(ToneMap, ReinhardKeyAndWhitePoint) {
  ToneMapSettings st;  // reinhard, key 0.18, white = scene maximum
  ToneMapper m = make_tone_mapper(st, stats(20.0, 2000.0));
  EXPECT_DOUBLE_EQ(m.scale, 0.18 / 20.0);
  EXPECT_NEAR(m.map_y(2000.0), 1.0, 1e-12);    // the white point maps to display white
  EXPECT_GT(m.map_y(2500.0), 1.0);             // brighter clips
  double ls = 0.18, lw = 0.18 / 20.0 * 2000.0;  // the log-average and the white point, scaled
  EXPECT_NEAR(m.map_y(20.0), ls * (1 + ls / (lw * lw)) / (1 + ls), 1e-12);
  // Chromaticity kept: rgb scaled by Ld / Y.
  glm::vec3 rgb(40, 20, 10);
  glm::vec3 d = m.map(rgb);
  EXPECT_NEAR(d.r / d.g, 2.0, 1e-5);
  EXPECT_NEAR(luminance_y(d), m.map_y(luminance_y(rgb)), 1e-6);
  st.white_nits = 500;
  EXPECT_NEAR(make_tone_mapper(st, stats(20.0, 2000.0)).map_y(500.0), 1.0, 1e-12);
}

TEST(ToneMap, WardScaleFactor) {
  ToneMapSettings st;
  st.op = ToneOperator::Ward;
  ToneMapper m = make_tone_mapper(st, stats(10.0, 1.0));
  double sf = std::pow((1.219 + std::pow(50.0, 0.4)) / (1.219 + std::pow(10.0, 0.4)), 2.5);
  EXPECT_NEAR(m.ward_sf, sf, 1e-12);
  EXPECT_NEAR(m.map_y(100.0 / sf), 1.0, 1e-12);  // saturates where sf * L = Ldmax
}

TEST(ToneMap, LinearAndAcesSaturation) {
  ToneMapSettings st;
  st.op = ToneOperator::Linear;
  st.exposure = 0.01;
  ToneMapper lin = make_tone_mapper(st, stats(10.0, 1.0));
  EXPECT_NEAR(lin.map_y(100.0), 1.0, 1e-12);
  EXPECT_NEAR(lin.map_y(50.0), 0.5, 1e-12);
  st.op = ToneOperator::Aces;
  ToneMapper aces = make_tone_mapper(st, stats(10.0, 1.0));
  // The fit rises to 2.51/2.43 (> 1, so it clips) and passes 1 at
  // x = (0.56 + sqrt(0.56^2 + 4 * 0.08 * 0.14)) / 0.16 = 7.24.
  EXPECT_LT(aces.map_y(100.0 * 7.2), 1.0);
  EXPECT_GT(aces.map_y(100.0 * 7.3), 1.0);
  EXPECT_NEAR(aces.map_y(1e12), 2.51 / 2.43, 1e-6);
  // Default exposure: key / log-average.
  ToneMapSettings d;
  d.op = ToneOperator::Linear;
  EXPECT_DOUBLE_EQ(make_tone_mapper(d, stats(4.0, 1.0)).scale, 0.18 / 4.0);
}

TEST(ToneMap, ParametersFromAKnownDistribution) {
  // Two 1 m^2 quads: 10 nits and 1000 nits (white, E = L * pi). The
  // area-weighted log-average is then sqrt(10 * 1000) = 100 nits.
  Scene s;
  s.source = "test";
  s.materials.push_back(Material());
  s.nodes.push_back({"n"});
  for (int k = 0; k < 2; ++k) {
    float e = float((k ? 1000.0 : 10.0) * M_PI);
    Primitive p;
    p.material = 0; p.node = 0; p.mesh = k;
    double x = k * 2.0;
    p.positions_m = {{x, 0, 0}, {x + 1, 0, 0}, {x + 1, 1, 0}, {x, 1, 0}};
    p.indices = {0, 1, 2, 0, 2, 3};
    p.illuminance_front_lux.assign(4, glm::vec3(e));
    p.illuminance_back_lux.assign(4, glm::vec3(0.0f));
    s.primitives.push_back(p);
  }
  Surface surf = collect_surface(s);
  SceneStats st = compute_scene_stats(s, surf, 1 << 12);
  EXPECT_NEAR(st.area_m2, 2.0, 1e-9);
  EXPECT_NEAR(st.log_average_nits, std::exp(0.5 * (std::log(10 + 1e-4) + std::log(1000 + 1e-4))), 1e-3);
  EXPECT_NEAR(st.max_nits, 1000.0, 1e-3);
  EXPECT_NEAR(st.luminance_percentiles_nits[0], 10.0, 10.0 * 0.04);    // p1 within one histogram bin
  EXPECT_NEAR(st.luminance_percentiles_nits[4], 1000.0, 1000.0 * 0.04);
  ToneMapper m = make_tone_mapper(ToneMapSettings(), st);
  EXPECT_NEAR(m.scale, 0.18 / 100.0, 1e-5);
}

TEST(Srgb, EncoderEndsAndAverage) {
  SrgbEncoder enc;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(enc.encode(0.0f, x, y), 0);
      EXPECT_EQ(enc.encode(1.0f, x, y), 255);
      EXPECT_EQ(enc.encode(7.0f, x, y), 255);
    }
  // Over a 4x4 block the dither averages to the exact encoded value.
  for (float v : {0.001f, 0.01f, 0.18f, 0.5f, 0.9f}) {
    double sum = 0;
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) sum += enc.encode(v, x, y);
    EXPECT_NEAR(sum / 16.0, 255.0 * SrgbEncoder::srgb_from_linear(v), 1.0 / 32.0 + 0.005) << v;  // half a sixteenth
  }
  EXPECT_NEAR(SrgbEncoder::linear_from_srgb(SrgbEncoder::srgb_from_linear(0.3f)), 0.3f, 1e-6);
  // Keyed by pixel, with a period of 4 texels across and 4 rows down.
  for (int k = 1; k < 200; ++k)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const float v = k / 200.0f;
        EXPECT_EQ(enc.encode(v, x, y), enc.encode(v, x + 4, y)) << v;
        EXPECT_EQ(enc.encode(v, x, y), enc.encode(v, x + 12, y + 4)) << v;
      }
}
