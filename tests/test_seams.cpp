// The seam check: on every example, bilinear sampling at points along every
// chart border never reads a texel that no triangle set (only the gutter fill).
// A viewer samples the atlas bilinearly; at a chart's border its footprint
// reaches one texel beyond the triangles, and those texels must hold the
// triangle's own values, not a copy from the fill.
// And at every level of the mip chain a viewer builds (box-filtered halvings)
// where the chart is still kMipMinTexels (4) texels wide (pack.h), the same points' bilinear taps read level-k texels whose
// 2^k x 2^k level-0 texels all lie in the chart's own rectangle: its own values
// and its gutter fill, never another chart's or unused atlas space.
#include <cstdlib>
#include <map>
#include <mutex>

#include <gtest/gtest.h>

#include "exporter/pack.h"
#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "test_util.h"

using namespace lumitex;

namespace {

struct Coverage {
  std::vector<std::vector<uint8_t>> baked;
};

constexpr int kLevels = kMipLevelsMax + 1;

struct SeamCount {
  size_t border_edges = 0, points = 0, bad = 0;
  size_t mip_taps[kLevels] = {}, mip_bad[kLevels] = {};  // level k >= 1
};

// Counts taps at the levels chart_mip_level gives each chart under `judge`
// (default: the settings' own packing).
SeamCount count_seams(const Scene& scene, const ExportSettings& base, const PackSettings* judge = nullptr) {
  ExportSettings st = base;
  st.keep_coverage = true;
  Coverage cov;
  std::mutex mu;
  StatusOr<BakedScene> b = bake_scene(scene, st, [&](const AtlasImage& img) {
    std::lock_guard<std::mutex> l(mu);
    if (cov.baked.size() <= size_t(img.index)) cov.baked.resize(img.index + 1);
    EXPECT_NE(img.baked, nullptr);
    if (img.baked) cov.baked[img.index].assign(img.baked, img.baked + size_t(img.size) * img.size);
    return Status();
  });
  SeamCount out;
  EXPECT_TRUE(b.ok()) << b.status().message();
  if (!b.ok()) return out;
  // Which chart's rectangle each texel lies in (-1: none).
  const std::vector<Chart>& charts = b.value().charts;
  std::vector<std::vector<int32_t>> owner(b.value().atlas_sizes.size());
  for (size_t a = 0; a < owner.size(); ++a) owner[a].assign(size_t(b.value().atlas_sizes[a]) * b.value().atlas_sizes[a], -1);
  for (size_t ci = 0; ci < charts.size(); ++ci) {
    const Chart& c = charts[ci];
    const int S = b.value().atlas_sizes[c.atlas];
    for (int y = c.y; y < c.y + chart_rect_height(c); ++y)
      for (int x = c.x; x < c.x + chart_rect_width(c); ++x) {
        int32_t& o = owner[c.atlas][size_t(y) * S + x];
        EXPECT_EQ(o, -1) << "two charts' rectangles overlap";
        o = int32_t(ci);
      }
  }
  size_t& border_edges = out.border_edges;
  size_t& points = out.points;
  size_t& bad = out.bad;
  for (const OutputPrimitive& p : b.value().primitives) {
    const int S = b.value().atlas_sizes[p.atlas];
    const std::vector<uint8_t>& mask = cov.baked[p.atlas];
    const std::vector<int32_t>& own = owner[p.atlas];
    // Border edges: used by one triangle only (by their atlas coordinates).
    std::map<std::pair<std::pair<float, float>, std::pair<float, float>>, int> uses;
    auto key = [&](uint32_t a, uint32_t c) {
      auto pa = std::make_pair(p.uv[a].x, p.uv[a].y), pc = std::make_pair(p.uv[c].x, p.uv[c].y);
      return pa < pc ? std::make_pair(pa, pc) : std::make_pair(pc, pa);
    };
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3)
      for (int k = 0; k < 3; ++k) ++uses[key(p.indices[t + k], p.indices[t + (k + 1) % 3])];
    for (const auto& [edge, n] : uses) {
      if (n != 1) continue;
      ++border_edges;
      glm::dvec2 a(edge.first.first, edge.first.second), c(edge.second.first, edge.second.second);
      a *= double(S);
      c *= double(S);
      const int steps = std::max(2, int(std::ceil(glm::length(c - a) * 4.0)));  // every quarter texel
      for (int i = 0; i <= steps; ++i) {
        glm::dvec2 q = a + (c - a) * (double(i) / steps);
        // The four taps of bilinear sampling (clamp to edge); a tap of zero weight is not read.
        double fx = q.x - 0.5, fy = q.y - 0.5;
        int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
        double wx = fx - x0, wy = fy - y0;
        ++points;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            double w = (dx ? wx : 1 - wx) * (dy ? wy : 1 - wy);
            if (w <= 1e-9) continue;
            int x = std::clamp(x0 + dx, 0, S - 1), y = std::clamp(y0 + dy, 0, S - 1);
            if (!mask[size_t(y) * S + x]) ++bad;
          }
        // The mip levels this chart is kept apart to.
        const int32_t ci = own[size_t(std::clamp(int(q.y), 0, S - 1)) * S + std::clamp(int(q.x), 0, S - 1)];
        if (ci < 0) { ++out.mip_bad[0]; continue; }
        const int levels = chart_mip_level(charts[ci], judge ? *judge : base.pack);
        for (int k = 1; k <= levels && k < kLevels; ++k) {
          const int Sk = S >> k;
          double gx = q.x / (1 << k) - 0.5, gy = q.y / (1 << k) - 0.5;
          int i0 = int(std::floor(gx)), j0 = int(std::floor(gy));
          double ux = gx - i0, uy = gy - j0;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) {
              double w = (dx ? ux : 1 - ux) * (dy ? uy : 1 - uy);
              if (w <= 1e-9) continue;
              int i = std::clamp(i0 + dx, 0, Sk - 1), j = std::clamp(j0 + dy, 0, Sk - 1);
              ++out.mip_taps[k];
              bool alone = true;
              for (int yy = j << k; yy < (j + 1) << k && alone; ++yy)
                for (int xx = i << k; xx < (i + 1) << k; ++xx)
                  if (own[size_t(yy) * S + xx] != ci) { alone = false; break; }
              if (!alone) ++out.mip_bad[k];
            }
        }
      }
    }
  }
  return out;
}

void check_seams(const Scene& scene, const ExportSettings& base, const std::string& what) {
  SCOPED_TRACE(what);
  SeamCount n = count_seams(scene, base);
  EXPECT_GT(n.border_edges, 0u);
  EXPECT_EQ(n.bad, 0u) << "of " << n.points << " points on " << n.border_edges << " border edges";
  std::printf("%s: %zu border edges, %zu points, %zu taps on texels no triangle set; mip levels (taps, taps reading "
              "past the chart):", what.c_str(), n.border_edges, n.points, n.bad);
  EXPECT_EQ(n.mip_bad[0], 0u) << "border points outside every chart rectangle";
  for (int k = 1; k < kLevels; ++k) {
    if (n.mip_taps[k] == 0) continue;
    std::printf(" %d: %zu, %zu", k, n.mip_taps[k], n.mip_bad[k]);
    EXPECT_EQ(n.mip_bad[k], 0u) << "mip level " << k << ": of " << n.mip_taps[k] << " taps";
  }
  std::printf("\n");
}

}  // namespace

TEST(Seams, BilinearSamplingAlongChartBordersReadsOnlyBakedTexels) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    StatusOr<Scene> s = read_gltf(test::source_path(std::string("examples/") + ex + "/scene.gltf"));
    ASSERT_TRUE(s.ok());
    check_seams(s.value(), ExportSettings(), ex);
    // Coarser and finer than the automatic density.
    ExportSettings coarse;
    coarse.density.max_texels_per_metre = 20;
    check_seams(s.value(), coarse, std::string(ex) + " at 20 texels/m");
    ExportSettings fine;
    fine.density.min_texels_per_metre = 300;
    check_seams(s.value(), fine, std::string(ex) + " at 300 texels/m");
  }
}

TEST(Seams, CurvedSpotAtEveryMipLevelItKeeps) {
  StatusOr<Scene> s = read_gltf(test::source_path("examples/curved_spot/scene.gltf"));
  ASSERT_TRUE(s.ok());
  check_seams(s.value(), ExportSettings(), "curved_spot");
}

TEST(Seams, SceneNamedByTheEnvironment) {
  // For measurements on large scenes (docs/BENCHMARKS.md, the 2 M benchmark):
  // LUMITEX_SEAMS_SCENE=scene.gltf [LUMITEX_SEAMS_TEXELS_PER_METRE=50]
  // build/lumitex_tests --gtest_filter=Seams.SceneNamedByTheEnvironment.
  // Not registered with ctest (tests/CMakeLists.txt), which would only see it skip.
  const char* path = std::getenv("LUMITEX_SEAMS_SCENE");
  if (!path) GTEST_SKIP() << "LUMITEX_SEAMS_SCENE not set";
  StatusOr<Scene> s = read_gltf(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ExportSettings st;
  if (const char* tpm = std::getenv("LUMITEX_SEAMS_TEXELS_PER_METRE"))
    st.density.min_texels_per_metre = st.density.max_texels_per_metre = std::atof(tpm);
  check_seams(s.value(), st, path);
}

TEST(Seams, WithoutMipMarginsDistantTexelsMixCharts) {
  // The check above can fail: with --mip-levels 0 (the 2-texel gutter alone),
  // judged at the levels the default would keep, taps at levels 2 and 3 read
  // other charts' or unused texels (measured on spot_room: 21 % and 36 % of
  // them; level 1 happened to stay clean, 0 of 470,530).
  StatusOr<Scene> s = read_gltf(test::source_path("examples/spot_room/scene.gltf"));
  ASSERT_TRUE(s.ok());
  ExportSettings st;
  st.pack.mip_levels = 0;
  const PackSettings judge;
  SeamCount with = count_seams(s.value(), ExportSettings());
  SeamCount without = count_seams(s.value(), st, &judge);
  EXPECT_EQ(without.bad, 0u);  // level 0 is as safe as before
  for (int k = 1; k <= 3; ++k) {
    EXPECT_GT(with.mip_taps[k], 0u) << k;
    EXPECT_EQ(with.mip_bad[k], 0u) << k;
    if (k >= 2) EXPECT_GT(without.mip_bad[k], without.mip_taps[k] / 10) << k;
    std::printf("level %d: %zu of %zu taps read past their chart with --mip-levels 0, %zu of %zu with the default\n",
                k, without.mip_bad[k], without.mip_taps[k], with.mip_bad[k], with.mip_taps[k]);
  }
}
