// Packing: no overlap (gutters included), everything inside its atlas,
// utilisation computed right, as few atlases as fit, the last one shrunk.
#include <gtest/gtest.h>

#include <random>

#include "exporter/pack.h"

using namespace lumitex;

namespace {

std::vector<Chart> random_charts(int n, int max_side, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> side(1, max_side);
  std::vector<Chart> v(n);
  for (Chart& c : v) { c.width_px = side(rng); c.height_px = side(rng); }
  return v;
}

void check_layout(const std::vector<Chart>& charts, const PackResult& r) {
  for (const Chart& c : charts) {
    ASSERT_GE(c.atlas, 0);
    ASSERT_LT(c.atlas, int(r.atlas_sizes.size()));
    int S = r.atlas_sizes[c.atlas];
    ASSERT_GE(c.x, 0);
    ASSERT_GE(c.y, 0);
    ASSERT_LE(c.x + chart_rect_width(c), S);
    ASSERT_LE(c.y + chart_rect_height(c), S);
  }
  // Rectangles with their gutters never overlap: paint them.
  std::vector<std::vector<uint8_t>> paint(r.atlas_sizes.size());
  for (size_t a = 0; a < r.atlas_sizes.size(); ++a) paint[a].assign(size_t(r.atlas_sizes[a]) * r.atlas_sizes[a], 0);
  for (const Chart& c : charts) {
    int S = r.atlas_sizes[c.atlas];
    for (int y = c.y; y < c.y + chart_rect_height(c); ++y)
      for (int x = c.x; x < c.x + chart_rect_width(c); ++x) {
        ASSERT_EQ(paint[c.atlas][size_t(y) * S + x], 0) << "overlap at " << x << "," << y;
        paint[c.atlas][size_t(y) * S + x] = 1;
      }
  }
  // Utilisation: the painted share.
  double used = 0, total = 0;
  for (size_t a = 0; a < paint.size(); ++a) {
    double u = 0;
    for (uint8_t p : paint[a]) u += p;
    EXPECT_NEAR(r.utilisation[a], u / paint[a].size(), 1e-12);
    used += u;
    total += paint[a].size();
  }
  EXPECT_NEAR(r.total_utilisation, used / total, 1e-12);
}

}  // namespace

TEST(Pack, RandomChartsNoOverlapInsideAtlas) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    auto charts = random_charts(400, 60, seed);
    PackSettings st;
    st.atlas_size = 256;
    st.gutter = 2;
    st.mip_levels = 0;
    PackResult r = pack_charts(charts, st);
    check_layout(charts, r);
    // As few atlases as fit: not more than the area bound says, plus slack for packing.
    double area = 0;
    for (const Chart& c : charts) area += double(c.width_px + 4) * (c.height_px + 4);
    EXPECT_LE(r.atlas_sizes.size(), size_t(std::ceil(area / (256.0 * 256.0) / 0.75)) + 1);
    EXPECT_GT(r.total_utilisation, 0.6);
  }
}

TEST(Pack, FullSizeChartsAndZeroGutter) {
  std::vector<Chart> charts(3);
  for (Chart& c : charts) { c.width_px = 64; c.height_px = 64; }
  PackSettings st;
  st.atlas_size = 64;
  st.gutter = 0;
  st.mip_levels = 0;
  PackResult r = pack_charts(charts, st);
  ASSERT_EQ(r.atlas_sizes.size(), 3u);
  check_layout(charts, r);
  EXPECT_DOUBLE_EQ(r.total_utilisation, 1.0);
}

TEST(Pack, RotatesWhenThatFits) {
  // A 10 x 60 chart fits a 64-texel atlas with gutter 2 either way; a 60 x 10
  // beside a 40 x 60 only fits rotated.
  std::vector<Chart> charts(2);
  charts[0].width_px = 40; charts[0].height_px = 60;
  charts[1].width_px = 60; charts[1].height_px = 10;
  PackSettings st;
  st.atlas_size = 64;
  st.gutter = 0;
  st.mip_levels = 0;
  st.shrink_last = false;
  PackResult r = pack_charts(charts, st);
  ASSERT_EQ(r.atlas_sizes.size(), 1u);
  EXPECT_TRUE(charts[1].rotated);
  check_layout(charts, r);
}

TEST(Pack, LastAtlasShrinks) {
  std::vector<Chart> charts(4);
  for (Chart& c : charts) { c.width_px = 20; c.height_px = 20; }
  PackSettings st;
  st.atlas_size = 2048;
  st.gutter = 2;
  st.mip_levels = 0;
  PackResult r = pack_charts(charts, st);
  ASSERT_EQ(r.atlas_sizes.size(), 1u);
  EXPECT_EQ(r.atlas_sizes[0], 64);  // 2 x 24 texels per side fits 64, not 32
  check_layout(charts, r);
}

TEST(Pack, MipSafeRectanglesAreAlignedAndApart) {
  // Charts of 1..1000 texels a side in 1024-texel atlases, at the default (no
  // limit) and at --mip-levels 3: each rectangle is aligned to 2^K in position
  // and size, K being the deepest level (up to the limit) where the chart's
  // shorter side is still kMipMinTexels texels and its rectangle still fits the
  // atlas, with a gutter of at least 2^(K-1) (test_seams checks what a viewer
  // then reads).
  for (int limit : {kMipLevelsMax, 3}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(testing::Message() << "limit " << limit << ", seed " << seed);
      auto charts = random_charts(300, 200, seed);
      auto big = random_charts(12, 1000, seed + 10);
      charts.insert(charts.end(), big.begin(), big.end());
      PackSettings st;
      st.atlas_size = 1024;
      st.gutter = 2;
      st.mip_levels = limit;
      PackResult r = pack_charts(charts, st);
      check_layout(charts, r);
      std::vector<size_t> levels(kMipLevelsMax + 1, 0);
      for (const Chart& c : charts) {
        const int side = std::min(c.width_px, c.height_px), longer = std::max(c.width_px, c.height_px);
        auto rect = [&](int k) {
          const int g = std::max(2, k > 0 ? 1 << (k - 1) : 0), a = 1 << k;
          return (longer + 2 * g + a - 1) / a * a;
        };
        int k = 0;
        while (k < limit && side / (2 << k) >= kMipMinTexels && rect(k + 1) <= st.atlas_size) ++k;
        ++levels[k];
        ASSERT_EQ(c.align, 1 << k) << c.width_px << " x " << c.height_px;
        EXPECT_EQ(c.gutter, std::max(2, k > 0 ? 1 << (k - 1) : 0));
        EXPECT_EQ(c.x % c.align, 0);
        EXPECT_EQ(c.y % c.align, 0);
        EXPECT_EQ(chart_rect_width(c) % c.align, 0);
        EXPECT_EQ(chart_rect_height(c) % c.align, 0);
        EXPECT_GE(chart_rect_width(c), (c.rotated ? c.height_px : c.width_px) + 2 * c.gutter);
      }
      for (int k = 0; k <= 3; ++k) EXPECT_GT(levels[k], 0u) << "no chart at level " << k;
      if (limit > 3) {
        // The big charts go deeper than 3, and one too big for its level-6
        // rectangle stops where its rectangle still fits.
        size_t deeper = 0;
        for (int k = 4; k <= kMipLevelsMax; ++k) deeper += levels[k];
        EXPECT_GT(deeper, 0u);
      }
      levels.resize(r.charts_by_mip_level.size() > levels.size() ? r.charts_by_mip_level.size() : levels.size(), 0);
      std::vector<size_t> reported = r.charts_by_mip_level;
      reported.resize(levels.size(), 0);
      EXPECT_EQ(reported, levels);
      // Every chart fits an atlas: the overhead choose_densities leaves covers
      // levels 0-3, deeper levels are only taken where they fit.
      EXPECT_EQ(max_rect_overhead(st), 2 * 4 + 7);
    }
  }
}

TEST(Pack, AChartTooBigForItsDeepestRectangleStopsWhereItFits) {
  // 1000 x 1000 texels in a 1024 atlas: level 7 (7.8 texels wide) would need
  // a 1152-texel rectangle; the deepest that fits is level 4 (1000 + 2 x 8,
  // rounded to 16: 1024); level 5 would need 1056.
  std::vector<Chart> charts(1);
  charts[0].width_px = charts[0].height_px = 1000;
  PackSettings st;
  st.atlas_size = 1024;
  PackResult r = pack_charts(charts, st);
  check_layout(charts, r);
  EXPECT_EQ(chart_mip_level(charts[0], st), 4);
  EXPECT_EQ(charts[0].align, 16);
  st.atlas_size = 2048;
  EXPECT_EQ(chart_mip_level(charts[0], st), 7);  // 1000 / 128 = 7.8 >= 4; 1000 + 128 fits 2048
}
