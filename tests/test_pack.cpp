// Packing: no overlap (gutters included), everything inside its atlas,
// utilisation computed right, as few atlases as fit, the last one shrunk.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <tuple>

#include "exporter/bake.h"
#include "exporter/pack.h"
#include "exporter/pipeline.h"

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

// Stage 7 against the rule written out: each chart in turn appends its
// triangles to the primitive of (node, atlas, side), back sides wound the other
// way, a source vertex shared within a chart and copied across charts, with
// texture coordinates at the chart's place in its atlas. The scene has a chart
// that spans three primitives of two nodes and comes back to the first node,
// a primitive folded into two charts, and a double-sided one.
TEST(Pack, OutputMeshesAreEachChartsTrianglesInTurn) {
  Scene s;
  s.source = "test";
  Material one_sided, two_sided;
  two_sided.double_sided = true;
  s.materials = {one_sided, two_sided};
  s.nodes = {Node{"a"}, Node{"b"}, Node{"c"}};
  auto add = [&](int node, int material, std::vector<glm::dvec3> pos, std::vector<uint32_t> idx) {
    Primitive p;
    p.mesh_name = "m" + std::to_string(s.primitives.size());
    p.mesh = int(s.primitives.size());
    p.primitive = 0;
    p.node = node;
    p.material = material;
    for (const glm::dvec3& q : pos) p.illuminance_front_lux.push_back(glm::vec3(float(50 + 400 * q.x + 90 * q.y)));
    p.illuminance_back_lux.assign(pos.size(), glm::vec3(30.0f));
    p.positions_m = std::move(pos);
    p.indices = std::move(idx);
    s.primitives.push_back(std::move(p));
  };
  // Node a: a floor quad and a wall along its x = 0 edge (two charts).
  add(0, 0, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 1, 1}}, {0, 1, 2, 0, 2, 3, 0, 3, 5, 0, 5, 4});
  // Node b, then node a again: the floor goes on along x (the floor's chart).
  add(1, 0, {{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}}, {0, 1, 2, 0, 2, 3});
  add(0, 0, {{2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0}}, {0, 1, 2, 0, 2, 3});
  // Node c: a double-sided panel above.
  add(2, 1, {{0, 0, 2}, {2, 0, 2}, {2, 2, 2}, {0, 2, 2}}, {0, 1, 2, 0, 2, 3});

  ExportSettings settings;
  settings.simplify.enabled = false;
  settings.density.min_texels_per_metre = 8;
  StatusOr<BakedScene> baked = bake_scene(s, settings, nullptr);
  ASSERT_TRUE(baked.ok()) << baked.status().message();
  const BakedScene& b = baked.value();

  struct Expected {
    std::vector<glm::dvec3> positions;
    std::vector<glm::vec2> uv;
    std::vector<uint32_t> indices;
    std::vector<std::pair<uint32_t, uint32_t>> source;  // (primitive, triangle)
    std::vector<uint32_t> chart;
  };
  std::map<std::tuple<int, int, int>, Expected> expected;
  size_t spanning = 0;
  for (uint32_t ci = 0; ci < b.charts.size(); ++ci) {
    const Chart& c = b.charts[ci];
    const std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
    const double inv = 1.0 / (double(b.atlas_sizes[c.atlas]) * double(kSubpixel));
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> vertex;  // (primitive, vertex) -> output vertex
    std::map<int, int> nodes;
    for (size_t t = 0; t < c.triangles.size(); ++t) {
      const SurfaceTriangle& st = b.surface.triangles[c.triangles[t]];
      const Primitive& pr = s.primitives[st.prim];
      ++nodes[pr.node];
      Expected& e = expected[{pr.node, c.atlas, c.side}];
      uint32_t idx[3];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = pr.indices[3 * st.index + k];
        auto [it, added] = vertex.insert({{st.prim, v}, uint32_t(e.positions.size())});
        idx[k] = it->second;
        if (!added) continue;
        e.positions.push_back(pr.positions_m[v]);
        e.uv.push_back(glm::vec2(float(double(fixed[t].x[k] + int64_t(c.x) * kSubpixel) * inv),
                                 float(double(fixed[t].y[k] + int64_t(c.y) * kSubpixel) * inv)));
      }
      if (c.side == 0) e.indices.insert(e.indices.end(), {idx[0], idx[1], idx[2]});
      else e.indices.insert(e.indices.end(), {idx[0], idx[2], idx[1]});
      e.source.push_back({st.prim, st.index});
      e.chart.push_back(ci);
    }
    spanning += nodes.size() > 1;
  }
  ASSERT_EQ(spanning, 1u) << "the floor's chart should span nodes a and b";
  ASSERT_EQ(b.primitives.size(), expected.size());
  size_t i = 0, back = 0;
  for (const auto& [key, e] : expected) {
    const OutputPrimitive& op = b.primitives[i++];
    SCOPED_TRACE("node " + std::to_string(std::get<0>(key)) + " side " + std::to_string(std::get<2>(key)));
    EXPECT_EQ(std::make_tuple(op.node, op.atlas, op.side), key);
    back += op.side == 1;
    EXPECT_EQ(op.positions_m, e.positions);
    EXPECT_EQ(op.uv, e.uv);
    EXPECT_EQ(op.indices, e.indices);
    ASSERT_EQ(op.source.size(), e.source.size());
    for (size_t t = 0; t < e.source.size(); ++t)
      EXPECT_EQ(std::make_pair(op.source[t].prim, op.source[t].index), e.source[t]);
    EXPECT_EQ(op.chart, e.chart);
  }
  EXPECT_EQ(back, 1u) << "the panel's back side";
}
