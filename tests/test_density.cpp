// The density rule: never below the ordinary texture's density, dense where the
// illumination varies, one texel where nothing varies; clamps and splits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "exporter/density.h"
#include "exporter/pipeline.h"
#include "tests/test_util.h"

using namespace lumitex;

namespace {

// A w x h metre rectangle in the z = 0 plane, n x n quads, illuminance from f(x, y).
Scene plane(double w, double h, int n, const std::function<float(double, double)>& f) {
  std::vector<glm::dvec3> pos;
  std::vector<glm::vec3> e;
  std::vector<uint32_t> idx;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = w * i / n, y = h * j / n;
      pos.push_back({x, y, 0});
      e.push_back(glm::vec3(f(x, y)));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i;
      idx.insert(idx.end(), {a, a + 1, a + n + 2, a, a + n + 2, a + n + 1});
    }
  return test::one_primitive_scene(pos, idx, e);
}

std::vector<Chart> densities(const Scene& s, DensitySettings st, DensityStats* ds = nullptr) {
  Surface surf = collect_surface(s);
  std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), nullptr);
  ToneMapper tm = make_tone_mapper(ToneMapSettings(), compute_scene_stats(s, surf, 1 << 14));
  DisplayScalar display = [tm](double y) { return double(SrgbEncoder::srgb_from_linear(float(std::min(1.0, tm.map_y(y))))); };
  DensityStats local;
  choose_densities(s, surf, st, false, display, charts, ds ? ds : &local);
  return charts;
}

}  // namespace

TEST(Density, ConstantChartCollapsesToOneTexel) {
  Scene s = plane(3, 2, 6, [](double, double) { return 500.0f; });
  DensityStats ds;
  auto charts = densities(s, DensitySettings(), &ds);
  ASSERT_EQ(charts.size(), 1u);
  EXPECT_EQ(charts[0].width_px, 1);
  EXPECT_EQ(charts[0].height_px, 1);
  EXPECT_EQ(ds.collapsed, 1u);
}

TEST(Density, NeverBelowTheTexture) {
  Scene s = plane(2, 2, 2, [](double, double) { return 500.0f; });
  // A 256 x 256 texture repeated twice across 2 m: 256 texels per metre.
  Texture t;
  TextureLevel lv;
  lv.width = lv.height = 256;
  lv.texels.assign(256 * 256, glm::vec4(0.5f));
  t.levels.push_back(lv);
  build_mips(t);
  s.textures.push_back(t);
  s.materials[0].color_texture = 0;
  for (const glm::dvec3& p : s.primitives[0].positions_m) s.primitives[0].uv0.push_back(glm::vec2(p.x, p.y));
  DensitySettings own;
  own.texture_oversampling = 1.0;
  auto charts = densities(s, own);
  ASSERT_EQ(charts.size(), 1u);
  EXPECT_NEAR(charts[0].texture_texels_per_metre, 256.0, 1e-6);
  EXPECT_GE(charts[0].texels_per_metre, 256.0);
  EXPECT_EQ(charts[0].width_px, 512);
  // By default a texture is sampled 1.25 times as finely as its own texels, so
  // the atlas's resampling does not blur its finest detail.
  charts = densities(s, DensitySettings());
  ASSERT_EQ(charts.size(), 1u);
  EXPECT_NEAR(charts[0].texture_texels_per_metre, 256.0, 1e-6);
  EXPECT_NEAR(charts[0].texels_per_metre, 320.0, 1e-6);
  EXPECT_EQ(charts[0].width_px, 640);
}

TEST(Density, GradientsNeedTexelsAndTighterToleranceMeansMore) {
  Scene s = plane(2, 2, 8, [](double x, double) { return float(10.0 + 400.0 * x); });
  DensitySettings st;
  auto loose = densities(s, st);
  st.tolerance = 0.5 / 255;
  auto tight = densities(s, st);
  EXPECT_GT(loose[0].detail_texels_per_metre, 1.0);
  EXPECT_NEAR(tight[0].detail_texels_per_metre / loose[0].detail_texels_per_metre, 4.0, 0.5);
}

TEST(Density, UserBoundsClampAndAreCounted) {
  Scene s = plane(2, 2, 8, [](double x, double) { return float(10.0 + 400.0 * x); });
  DensitySettings st;
  st.max_texels_per_metre = 3;
  DensityStats ds;
  auto charts = densities(s, st, &ds);
  EXPECT_DOUBLE_EQ(charts[0].texels_per_metre, 3.0);
  EXPECT_TRUE(charts[0].clamps & kClampedToMaximum);
  EXPECT_EQ(ds.clamped_to_maximum, 1u);
  st.max_texels_per_metre = 1000;
  st.min_texels_per_metre = 50;
  auto lo = densities(s, st);
  EXPECT_GE(lo[0].texels_per_metre, 50.0);
}

TEST(Density, ChartLargerThanAnAtlasIsSplit) {
  Scene s = plane(10, 1, 20, [](double, double) { return 100.0f; });
  DensitySettings st;
  st.min_texels_per_metre = 40;  // 400 texels across, atlas 128
  st.atlas_size = 128;
  st.rect_overhead = 4;
  DensityStats ds;
  auto charts = densities(s, st, &ds);
  EXPECT_GT(charts.size(), 3u);
  EXPECT_GT(ds.split_to_fit, 0u);
  size_t tris = 0;
  for (const Chart& c : charts) {
    EXPECT_LE(c.width_px + 4, 128);
    EXPECT_LE(c.height_px + 4, 128);
    EXPECT_DOUBLE_EQ(c.texels_per_metre, 40.0);
    tris += c.triangles.size();
  }
  EXPECT_EQ(tris, 800u);  // every triangle in exactly one piece
}

namespace {

// Uniform noise in [-1, 1) from a vertex index (deterministic).
double hash_noise(uint32_t i) {
  uint32_t x = i * 2654435761u;
  x ^= x >> 15; x *= 2246822519u; x ^= x >> 13; x *= 3266489917u; x ^= x >> 16;
  return double(x) / 2147483648.0 - 1.0;
}

struct Baked { uint64_t texels; size_t charts, split; double rim_density; };

// A 6 x 6 m floor of 60 x 60 quads: a smooth gradient and a spot whose rim
// (200 -> 2000 lux over 0.3 m around 0.5 m from the centre) is real detail.
// `noise`: each vertex's value times 1 + noise * U[-1, 1); `sigma`: the
// _ILLUMINANCE_FRONT_SIGMA a bake with that noise would report.
Baked bake_floor(double noise, bool sigma) {
  auto clean = [](double x, double y) {
    double r = std::hypot(x - 3.0, y - 3.0);
    double t = std::clamp((r - 0.35) / 0.3, 0.0, 1.0);
    return (200.0 + 20.0 * x) + 1800.0 * (1.0 - t);
  };
  Scene s = plane(6, 6, 60, [&](double x, double y) { return float(clean(x, y)); });
  Primitive& p = s.primitives[0];
  for (uint32_t v = 0; v < p.positions_m.size(); ++v) {
    double e = clean(p.positions_m[v].x, p.positions_m[v].y);
    p.illuminance_front_lux[v] = glm::vec3(float(e * (1.0 + noise * hash_noise(v))));
    if (sigma) p.illuminance_front_sigma_lux.push_back(glm::vec3(float(e * noise / std::sqrt(3.0))));
  }
  EXPECT_TRUE(validate_scene(s).ok());
  StatusOr<BakedScene> b = bake_scene(s, ExportSettings(), nullptr);
  EXPECT_TRUE(b.ok());
  Baked r{b.value().report.texels_baked(), b.value().charts.size(), b.value().report.charts_split_for_detail, 0.0};
  // Density of the chart holding the spot's rim (0.5 m from the centre).
  for (const Chart& c : b.value().charts)
    for (uint32_t t : c.triangles) {
      glm::dvec3 q[3];
      triangle_positions(s, b.value().surface.triangles[t], q);
      glm::dvec3 m = (q[0] + q[1] + q[2]) / 3.0;
      if (std::fabs(std::hypot(m.x - 3.0, m.y - 3.0) - 0.5) < 0.05) r.rim_density = std::max(r.rim_density, c.texels_per_metre);
    }
  return r;
}

}  // namespace

// Monte-Carlo noise is not detail: with its standard error given, a noisy map
// gets about the texels and charts of the clean one, and the spot's rim keeps
// its density; without it, the noise is bought as texels.
TEST(Density, NoiseWithinItsStandardErrorIsNotDetail) {
  Baked clean = bake_floor(0.0, false), noisy = bake_floor(0.2, false), measured = bake_floor(0.2, true);
  EXPECT_GT(double(noisy.texels), 2.0 * double(clean.texels)) << "the noise alone must cost texels, or this test shows nothing";
  EXPECT_LE(double(measured.texels), 1.5 * double(clean.texels));
  EXPECT_LE(measured.split, clean.split + 2);
  EXPECT_GE(measured.rim_density, 0.7 * clean.rim_density) << "the real edge keeps its texels";
  std::printf("texels clean %llu noisy %llu measured %llu; splits %zu %zu %zu; rim %.0f %.0f %.0f texels/m\n",
              (unsigned long long)clean.texels, (unsigned long long)noisy.texels, (unsigned long long)measured.texels,
              clean.split, noisy.split, measured.split, clean.rim_density, noisy.rim_density, measured.rim_density);
}
