// The rasterizer is watertight: every texel centre inside a chart has exactly one
// owner, shared edges and vertices leave no gap and no double ownership, and the
// conservative spans hold every texel whose square the triangle's interior meets.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/raster.h"

using namespace lumitex;

namespace {

FixedTriangle tri(double x0, double y0, double x1, double y1, double x2, double y2) {
  return {{snap_to_subpixel(x0), snap_to_subpixel(x1), snap_to_subpixel(x2)},
          {snap_to_subpixel(y0), snap_to_subpixel(y1), snap_to_subpixel(y2)}};
}

// Owner counts per texel of a W x H grid for a set of triangles.
std::vector<int> owners(const std::vector<FixedTriangle>& tris, int W, int H) {
  std::vector<int> count(W * H, 0);
  for (const FixedTriangle& t : tris)
    rasterize(t, W, H, [&](const RowSpans& r) {
      for (int i = r.own_begin; i < r.own_end; ++i) ++count[r.y * W + i];
    });
  return count;
}

// A jittered grid of vertices tessellating [0,W] x [0,H], split along alternating diagonals.
std::vector<FixedTriangle> tessellation(int W, int H, int n, unsigned seed, bool snap_to_centres) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);  // small enough that no quad folds
  std::vector<glm::dvec2> v((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(W) * i / n, y = double(H) * j / n;
      if (i > 0 && i < n) x += jitter(rng) * W / n;
      if (j > 0 && j < n) y += jitter(rng) * H / n;
      if (snap_to_centres && i > 0 && i < n && j > 0 && j < n) { x = std::floor(x) + 0.5; y = std::floor(y) + 0.5; }
      v[j * (n + 1) + i] = {x, y};
    }
  std::vector<FixedTriangle> out;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      glm::dvec2 a = v[j * (n + 1) + i], b = v[j * (n + 1) + i + 1], c = v[(j + 1) * (n + 1) + i], d = v[(j + 1) * (n + 1) + i + 1];
      if ((i + j) % 2) {
        out.push_back(tri(a.x, a.y, b.x, b.y, d.x, d.y));
        out.push_back(tri(a.x, a.y, d.x, d.y, c.x, c.y));
      } else {
        out.push_back(tri(a.x, a.y, b.x, b.y, c.x, c.y));
        out.push_back(tri(b.x, b.y, d.x, d.y, c.x, c.y));
      }
    }
  // The tessellation must not fold over itself, or "one owner" would be wrong to ask.
  for (const FixedTriangle& t : out) EXPECT_GT(doubled_area(t), 0);
  return out;
}

// Interiors of a triangle (doubles, texel units) and the open square of texel (i, j) meet.
bool square_meets_triangle(const FixedTriangle& f, int i, int j) {
  const double s = 1.0 / kSubpixel;
  glm::dvec2 t[3] = {{f.x[0] * s, f.y[0] * s}, {f.x[1] * s, f.y[1] * s}, {f.x[2] * s, f.y[2] * s}};
  glm::dvec2 q[4] = {{double(i), double(j)}, {i + 1.0, double(j)}, {i + 1.0, j + 1.0}, {double(i), j + 1.0}};
  std::vector<glm::dvec2> axes = {{1, 0}, {0, 1}};
  for (int k = 0; k < 3; ++k) { glm::dvec2 e = t[(k + 1) % 3] - t[k]; axes.push_back({-e.y, e.x}); }
  for (const glm::dvec2& ax : axes) {
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    for (auto& p : t) { a0 = std::min(a0, glm::dot(ax, p)); a1 = std::max(a1, glm::dot(ax, p)); }
    for (auto& p : q) { b0 = std::min(b0, glm::dot(ax, p)); b1 = std::max(b1, glm::dot(ax, p)); }
    double tol = 1e-9 * glm::length(ax);
    if (a1 <= b0 + tol || b1 <= a0 + tol) return false;
  }
  return true;
}

}  // namespace

TEST(Raster, TessellationHasExactlyOneOwnerPerCentre) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const int W = 37, H = 29;
    auto tris = tessellation(W, H, 7, seed, false);
    auto count = owners(tris, W, H);
    for (int k = 0; k < W * H; ++k) ASSERT_EQ(count[k], 1) << "seed " << seed << " texel " << k % W << "," << k / W;
  }
}

TEST(Raster, VerticesAndEdgesThroughTexelCentresStillOneOwner) {
  // Every interior vertex sits exactly on a texel centre, so edges and fans
  // pass through centres: only the tie rule decides.
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const int W = 24, H = 24;
    auto tris = tessellation(W, H, 6, seed, true);
    auto count = owners(tris, W, H);
    for (int k = 0; k < W * H; ++k) ASSERT_EQ(count[k], 1) << "seed " << seed << " texel " << k % W << "," << k / W;
  }
  // An axis-aligned grid of squares cut into triangles with corners on centres.
  std::vector<FixedTriangle> tris;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      double x0 = i * 2.5, y0 = j * 2.5, x1 = x0 + 2.5, y1 = y0 + 2.5;
      tris.push_back(tri(x0, y0, x1, y0, x1, y1));
      tris.push_back(tri(x0, y0, x1, y1, x0, y1));
    }
  auto count = owners(tris, 10, 10);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(count[k], 1) << k;
}

TEST(Raster, FanAroundACentreOwnsItOnce) {
  // Eight triangles meeting at the centre of texel (5,5).
  const double cx = 5.5, cy = 5.5;
  std::vector<FixedTriangle> tris;
  for (int k = 0; k < 8; ++k) {
    double a0 = k * M_PI / 4, a1 = (k + 1) * M_PI / 4;
    tris.push_back(tri(cx, cy, cx + 4 * std::cos(a0), cy + 4 * std::sin(a0), cx + 4 * std::cos(a1), cy + 4 * std::sin(a1)));
  }
  auto count = owners(tris, 11, 11);
  EXPECT_EQ(count[5 * 11 + 5], 1);
  for (int k = 0; k < 121; ++k) EXPECT_LE(count[k], 1) << k;
}

TEST(Raster, OrientationDoesNotMatter) {
  FixedTriangle a = tri(0.2, 0.3, 9.7, 1.1, 4.4, 8.9), b = tri(0.2, 0.3, 4.4, 8.9, 9.7, 1.1);
  EXPECT_EQ(owners({a}, 10, 10), owners({b}, 10, 10));
}

TEST(Raster, StrictlyInsideCentresAreOwnedAndConservativeSpansAreComplete) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 18.0);
  for (int n = 0; n < 300; ++n) {
    FixedTriangle f = tri(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    if (doubled_area(f) == 0) continue;
    const int W = 16, H = 16;
    std::set<std::pair<int, int>> own, touch;
    rasterize(f, W, H, [&](const RowSpans& r) {
      for (int i = r.own_begin; i < r.own_end; ++i) own.insert({i, r.y});
      for (int i = r.touch_begin; i < r.touch_end; ++i) touch.insert({i, r.y});
    });
    for (auto& p : own) ASSERT_TRUE(touch.count(p)) << "owned but not touched";
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        // Exact edge functions at the centre: all positive means strictly inside.
        int64_t px = int64_t(i) * kSubpixel + kSubpixel / 2, py = int64_t(j) * kSubpixel + kSubpixel / 2;
        int64_t e[3];
        for (int k = 0; k < 3; ++k) {
          int a = k, b = (k + 1) % 3;
          e[k] = (f.x[b] - f.x[a]) * (py - f.y[a]) - (f.y[b] - f.y[a]) * (px - f.x[a]);
        }
        bool inside = doubled_area(f) > 0 ? (e[0] > 0 && e[1] > 0 && e[2] > 0) : (e[0] < 0 && e[1] < 0 && e[2] < 0);
        if (inside) ASSERT_TRUE(own.count({i, j})) << "strictly inside but not owned: " << i << "," << j;
        bool outside = doubled_area(f) > 0 ? (e[0] < 0 || e[1] < 0 || e[2] < 0) : (e[0] > 0 || e[1] > 0 || e[2] > 0);
        if (outside) ASSERT_FALSE(own.count({i, j})) << "outside but owned";
        if (square_meets_triangle(f, i, j)) ASSERT_TRUE(touch.count({i, j})) << "square meets triangle but not touched: " << i << "," << j;
      }
  }
}

TEST(Raster, SliverTouchesEveryTexelAlongItsLength) {
  // Aspect ratio 1e4 in texels (0.01 texel high, 100 long), between centre rows.
  FixedTriangle f = tri(0.1, 0.2, 100.1, 0.21, 100.1, 0.2);
  std::set<int> touched;
  int owned = 0;
  rasterize(f, 128, 4, [&](const RowSpans& r) {
    for (int i = r.touch_begin; i < r.touch_end; ++i) touched.insert(r.y * 128 + i);
    owned += r.own_end - r.own_begin;
  });
  EXPECT_EQ(owned, 0);
  for (int i = 0; i <= 100; ++i) EXPECT_TRUE(touched.count(i)) << i;
  EXPECT_EQ(touched.size(), 101u);
}

TEST(Raster, SubTexelTriangleTouchesItsTexel) {
  FixedTriangle f = tri(3.1, 2.1, 3.3, 2.15, 3.2, 2.3);
  int calls = 0, owned = 0;
  rasterize(f, 8, 8, [&](const RowSpans& r) {
    ++calls;
    EXPECT_EQ(r.y, 2);
    EXPECT_EQ(r.touch_begin, 3);
    EXPECT_EQ(r.touch_end, 4);
    owned += r.own_end - r.own_begin;
  });
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(owned, 0);
}

TEST(Raster, DegenerateTriangleRastersNothing) {
  int calls = 0;
  rasterize(tri(1, 1, 5, 5, 3, 3), 8, 8, [&](const RowSpans&) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(Raster, ClipsToTheGrid) {
  FixedTriangle f = tri(-10, -10, 30, -10, -10, 30);
  int owned = 0;
  rasterize(f, 8, 8, [&](const RowSpans& r) {
    EXPECT_GE(r.touch_begin, 0);
    EXPECT_LE(r.touch_end, 8);
    owned += r.own_end - r.own_begin;
  });
  EXPECT_EQ(owned, 64);
}
