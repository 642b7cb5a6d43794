// The density rule: never below the ordinary texture's density, dense where the
// illumination varies, one texel where nothing varies; clamps and splits.
#include <gtest/gtest.h>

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
  auto charts = densities(s, DensitySettings());
  ASSERT_EQ(charts.size(), 1u);
  EXPECT_NEAR(charts[0].texture_texels_per_metre, 256.0, 1e-6);
  EXPECT_GE(charts[0].texels_per_metre, 256.0);
  EXPECT_EQ(charts[0].width_px, 512);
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
  st.gutter = 2;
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
