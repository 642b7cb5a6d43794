// Tone-mapping operators: 0 maps to 0, monotone, their documented saturation, and
// parameters computed from a scene of known luminance; the sRGB encoder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "exporter/bake.h"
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

// The atlases' eight- and four-texel paths give map_tone_value's bytes and
// clip count: values from a millionth to a thousand nits (the toe, the table
// and the clip), zeros, one channel alone, infinity; runs of 0 to 13 texels
// (eight, then four, then the scalar tail) from every dither phase; white at
// the maximum and white disabled. The eight-texel path runs only on a CPU with
// AVX2; `wide` false keeps to the four-texel one.
TEST(Srgb, VectorRunsGiveEachTexelsBytes) {
  if (!__builtin_cpu_supports("avx2")) std::printf("note: no AVX2 here, the eight-texel path is not tested\n");
  SrgbEncoder enc;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> exponent(-6.0f, 3.0f);
  std::vector<glm::vec3> values;
  for (int i = 0; i < 4000; ++i) {
    glm::vec3 v(std::pow(10.0f, exponent(rng)), std::pow(10.0f, exponent(rng)), std::pow(10.0f, exponent(rng)));
    if (i % 7 == 0) v.g = 0.0f;
    if (i % 11 == 0) v = glm::vec3(0.0f);
    if (i % 13 == 0) v.r = v.b = 0.0f;
    if (i == 500) v.b = std::numeric_limits<float>::infinity();
    values.push_back(v);
  }
  for (bool wide : {false, true})
  for (double white : {30.0, std::numeric_limits<double>::infinity()}) {
    ToneMapper tone;
    tone.op = ToneOperator::Reinhard;
    tone.scale = 0.37;
    tone.white_nits = white;
    uint64_t clipped_total = 0;
    for (int n = 0; n <= 13; ++n)
      for (int px = 0; px < 8; ++px)
        for (int py = 0; py < 4; ++py)
          for (size_t from = 0; from + size_t(n) <= values.size(); from += 97) {
            // Four bytes past the run: they must keep their 7 (another chart's texels).
            std::vector<uint8_t> run(size_t(n) * 3 + 4, 7), each(size_t(n) * 3 + 4, 7);
            const uint64_t clipped = map_reinhard_run(tone, enc.table(), values.data() + from, n, px, py, run.data(), wide);
            uint64_t expected = 0;
            for (int k = 0; k < n; ++k)
              expected += map_tone_value(tone, enc.table(), values[from + size_t(k)], px + k, py, &each[size_t(k) * 3]);
            ASSERT_EQ(run, each) << "wide " << wide << ", white " << white << ", n " << n << ", px " << px << ", py " << py << ", from " << from;
            ASSERT_EQ(clipped, expected);
            clipped_total += clipped;
          }
    EXPECT_GT(clipped_total, 0u);  // the clip was met
    // One long run of 300,000 texels: a difference of one rounding in the
    // float arithmetic moves a byte only where v + d lands near an integer,
    // so it takes many values to see.
    std::vector<glm::vec3> many(300000);
    for (glm::vec3& v : many) v = glm::vec3(std::pow(10.0f, exponent(rng)), std::pow(10.0f, exponent(rng)), std::pow(10.0f, exponent(rng)));
    for (int px = 0; px < 4; ++px) {
      std::vector<uint8_t> run(many.size() * 3), each(many.size() * 3);
      const uint64_t clipped = map_reinhard_run(tone, enc.table(), many.data(), int(many.size()), px, 1, run.data(), wide);
      uint64_t expected = 0;
      for (size_t k = 0; k < many.size(); ++k)
        expected += map_tone_value(tone, enc.table(), many[k], px + int(k), 1, &each[k * 3]);
      EXPECT_TRUE(run == each) << "wide " << wide << ", white " << white << ", px " << px;
      EXPECT_EQ(clipped, expected);
    }
  }
}
