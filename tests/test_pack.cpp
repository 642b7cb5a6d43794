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
  // Charts of 1..200 texels a side kept apart down to mip level 3: each
  // rectangle is aligned to 2^K in position and size, K being the lower of 3
  // and the level where the chart's shorter side is kMipMinTexels wide, with a
  // gutter of at least 2^(K-1) (test_seams checks what a viewer then reads).
  for (unsigned seed = 1; seed <= 3; ++seed) {
    auto charts = random_charts(300, 200, seed);
    PackSettings st;
    st.atlas_size = 1024;
    st.gutter = 2;
    st.mip_levels = 3;
    PackResult r = pack_charts(charts, st);
    check_layout(charts, r);
    int levels[4] = {0, 0, 0, 0};
    for (const Chart& c : charts) {
      const int side = std::min(c.width_px, c.height_px);
      int k = 0;
      while (k < 3 && side / (2 << k) >= kMipMinTexels) ++k;
      ++levels[k];
      ASSERT_EQ(c.align, 1 << k) << c.width_px << " x " << c.height_px;
      EXPECT_EQ(c.gutter, std::max(2, k > 0 ? 1 << (k - 1) : 0));
      EXPECT_EQ(c.x % c.align, 0);
      EXPECT_EQ(c.y % c.align, 0);
      EXPECT_EQ(chart_rect_width(c) % c.align, 0);
      EXPECT_EQ(chart_rect_height(c) % c.align, 0);
      EXPECT_GE(chart_rect_width(c), (c.rotated ? c.height_px : c.width_px) + 2 * c.gutter);
    }
    for (int k = 0; k < 4; ++k) EXPECT_GT(levels[k], 0) << "no chart at level " << k;
    // Every chart fits an atlas: the overhead choose_densities leaves is enough.
    EXPECT_EQ(max_rect_overhead(st), 2 * 4 + 7);
  }
}
