// The seam check: on every example, bilinear sampling at points along every
// chart border never reads a texel that no triangle set (only the gutter fill).
// A viewer samples the atlas bilinearly; at a chart's border its footprint
// reaches one texel beyond the triangles, and those texels must hold the
// triangle's own values, not a copy from the fill.
#include <map>
#include <mutex>

#include <gtest/gtest.h>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "test_util.h"

using namespace lumitex;

namespace {

struct Coverage {
  std::vector<std::vector<uint8_t>> baked;
};

void check_seams(const Scene& scene, const ExportSettings& base, const std::string& what) {
  SCOPED_TRACE(what);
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
  ASSERT_TRUE(b.ok()) << b.status().message();
  size_t border_edges = 0, points = 0, bad = 0;
  for (const OutputPrimitive& p : b.value().primitives) {
    const int S = b.value().atlas_sizes[p.atlas];
    const std::vector<uint8_t>& mask = cov.baked[p.atlas];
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
      }
    }
  }
  EXPECT_GT(border_edges, 0u);
  EXPECT_EQ(bad, 0u) << "of " << points << " points on " << border_edges << " border edges";
  std::printf("%s: %zu border edges, %zu points, %zu taps on texels no triangle set\n", what.c_str(), border_edges,
              points, bad);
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
