// Chart building's pieces: the adjacency of triangles, the weld of equal keys
// and the growth of components in parallel, each against a plain serial
// reference.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numeric>
#include <tuple>

#include "exporter/charts.h"
#include "exporter/groups.h"
#include "exporter/pipeline.h"
#include "tests/test_util.h"

using namespace lumitex;

TEST(Charts, AdjacencyIsEveryOtherTriangleOnAnEdge) {
  // Random triangles over 30 vertices: edges shared by two, three or more
  // triangles, corners repeated (an edge from a vertex to itself joins
  // nothing), duplicates, and triangles that share only a vertex. Against
  // every pair compared by its edges.
  uint64_t rng = 99;
  auto next = [&rng] { rng = rng * 6364136223846793005ull + 1442695040888963407ull; return uint32_t(rng >> 33); };
  std::vector<std::array<uint32_t, 3>> tris(400);
  for (auto& t : tris) t = {next() % 30, next() % 30, next() % 30};
  tris[7] = tris[3];  // a duplicate
  tris[8] = {tris[3][0], tris[3][0], tris[3][1]};  // a repeated corner, on an edge of 3
  auto edges = [](const std::array<uint32_t, 3>& t) {
    std::vector<std::pair<uint32_t, uint32_t>> e;
    for (int k = 0; k < 3; ++k)
      if (t[k] != t[(k + 1) % 3]) e.push_back(std::minmax(t[k], t[(k + 1) % 3]));
    return e;
  };
  const Adjacency adj = build_adjacency(tris);
  ASSERT_EQ(adj.offsets.size(), tris.size() + 1);
  size_t pairs = 0;
  for (uint32_t t = 0; t < tris.size(); ++t) {
    std::vector<uint32_t> want;
    for (uint32_t o = 0; o < tris.size(); ++o) {
      if (o == t) continue;
      bool shared = false;
      for (const auto& a : edges(tris[t]))
        for (const auto& b : edges(tris[o])) shared = shared || a == b;
      if (shared) want.push_back(o);
    }
    const std::vector<uint32_t> got(adj.neighbours.begin() + adj.offsets[t], adj.neighbours.begin() + adj.offsets[t + 1]);
    EXPECT_EQ(got, want) << "triangle " << t;
    pairs += want.size();
  }
  EXPECT_GT(pairs, tris.size());  // the case has neighbours to find
  const std::vector<uint32_t>& n8 = adj.neighbours;
  EXPECT_TRUE(std::find(n8.begin() + adj.offsets[8], n8.begin() + adj.offsets[9], 3u) != n8.begin() + adj.offsets[9]);

  // A grid of 180,000 triangles (blocks of triangles are done in parallel),
  // against each edge's triangles from a map, 1 and 2 threads.
  const uint32_t g = 300;
  std::vector<std::array<uint32_t, 3>> grid;
  for (uint32_t j = 0; j < g; ++j)
    for (uint32_t i = 0; i < g; ++i) {
      const uint32_t a = j * (g + 1) + i;
      grid.push_back({a, a + 1, a + g + 2});
      grid.push_back({a, a + g + 2, a + g + 1});
    }
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> on_edge;
  for (uint32_t t = 0; t < grid.size(); ++t)
    for (const auto& e : edges(grid[t])) on_edge[e].push_back(t);
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const Adjacency big = build_adjacency(grid);
    ASSERT_EQ(big.offsets.size(), grid.size() + 1);
    size_t mismatched = 0;
    for (uint32_t t = 0; t < grid.size(); ++t) {
      std::vector<uint32_t> want;
      for (const auto& e : edges(grid[t]))
        for (uint32_t o : on_edge[e])
          if (o != t) want.push_back(o);
      std::sort(want.begin(), want.end());
      const std::vector<uint32_t> got(big.neighbours.begin() + big.offsets[t], big.neighbours.begin() + big.offsets[t + 1]);
      mismatched += got != want;
    }
    EXPECT_EQ(mismatched, 0u) << threads << " thread(s)";
  }
}

TEST(Charts, WeldGivesEqualKeysOneIdNumberedInTheOrderTheyFirstAppear) {
  // 5000 keys drawn from 300 distinct ones (coordinates of a few values, so
  // many keys differ in one place only), -0.0 beside 0.0, against a map.
  uint64_t rng = 7;
  auto next = [&rng] { rng = rng * 6364136223846793005ull + 1442695040888963407ull; return uint32_t(rng >> 33); };
  std::vector<std::array<double, 5>> distinct(300);
  for (auto& k : distinct)
    for (double& v : k) v = double(int(next() % 5) - 2) * 0.25;
  distinct[0][2] = 0.0;
  distinct[1] = distinct[0];
  distinct[1][2] = -0.0;  // equal to key 0, in the other sign of zero
  std::vector<std::array<double, 5>> keys(5000);
  for (auto& k : keys) k = distinct[next() % distinct.size()];
  keys[10] = distinct[0];
  keys[11] = distinct[1];
  uint32_t count = 0;
  const std::vector<uint32_t> id = weld(keys, &count);
  ASSERT_EQ(id.size(), keys.size());
  std::map<std::array<double, 5>, uint32_t> want;  // -0.0 == 0.0 for the map's order too
  for (size_t i = 0; i < keys.size(); ++i) {
    auto [it, added] = want.insert({keys[i], uint32_t(want.size())});
    ASSERT_EQ(id[i], it->second) << "key " << i << (added ? " (first seen)" : "");
  }
  EXPECT_EQ(count, want.size());
  EXPECT_EQ(id[10], id[11]);
  EXPECT_GT(count, 200u);  // the case has many keys to tell apart
  // Positions (3 doubles) too.
  std::vector<std::array<double, 3>> p = {{1, 2, 3}, {0.0, 1, 1}, {1, 2, 3}, {-0.0, 1, 1}, {1, 2, 3.5}};
  const std::vector<uint32_t> pid = weld(p, &count);
  EXPECT_EQ(pid, (std::vector<uint32_t>{0, 1, 0, 1, 2}));
  EXPECT_EQ(count, 3u);
  // 400,000 keys from 150,000 distinct ones: weld's passes run in blocks of
  // 65,536 keys, so runs of one hash cross the blocks' edges; on 1 and 2 threads.
  std::vector<std::array<double, 3>> many_distinct(150000);
  for (auto& k : many_distinct) k = {double(next() % 1000), double(next() % 1000), double(next() % 4)};
  std::vector<std::array<double, 3>> many(400000);
  for (auto& k : many) k = many_distinct[next() % many_distinct.size()];
  std::map<std::array<double, 3>, uint32_t> many_want;
  std::vector<uint32_t> want_ids(many.size());
  for (size_t i = 0; i < many.size(); ++i) want_ids[i] = many_want.insert({many[i], uint32_t(many_want.size())}).first->second;
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    uint32_t many_count = 0;
    EXPECT_TRUE(weld(many, &many_count) == want_ids) << threads << " thread(s)";
    EXPECT_EQ(many_count, many_want.size());
  }
}

TEST(Charts, ComponentsGrowInParallelInTheSerialOrder) {
  // 30 separate pieces, their triangles interleaved in the primitive: spiral
  // ramps of 1.5 turns (nearly flat, so the cone lets growth go round until the
  // projection overlaps itself and the chart is grown again, checked), cubes
  // (six charts each) and flat grids. Chart growth runs the connected
  // components in parallel; the charts must be those of one serial loop over
  // the seeds in order: each chart's first triangle is the smallest not in an
  // earlier chart, and 1 and 2 threads give the same charts.
  std::vector<glm::dvec3> pos;
  std::vector<std::array<uint32_t, 3>> tris;
  auto quad = [&](uint32_t a, uint32_t b, uint32_t c, uint32_t d) { tris.push_back({a, b, c}); tris.push_back({a, c, d}); };
  for (int piece = 0; piece < 30; ++piece) {
    const glm::dvec3 o(10.0 * piece, 0, 0);
    const uint32_t base = uint32_t(pos.size());
    if (piece % 3 == 0) {
      const int steps = 36;  // 24 a turn
      for (int j = 0; j <= steps; ++j) {
        const double a = j * 2 * M_PI / 24, z = 0.02 * j / 24;
        pos.push_back(o + glm::dvec3(std::cos(a), std::sin(a), z));
        pos.push_back(o + glm::dvec3(2 * std::cos(a), 2 * std::sin(a), z));
      }
      for (int j = 0; j < steps; ++j) quad(base + 2 * j, base + 2 * j + 1, base + 2 * j + 3, base + 2 * j + 2);
    } else if (piece % 3 == 1) {
      for (int k = 0; k < 8; ++k) pos.push_back(o + glm::dvec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
      const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
      for (const auto& q : f) quad(base + q[0], base + q[1], base + q[2], base + q[3]);
    } else {
      for (int y = 0; y <= 4; ++y)
        for (int x = 0; x <= 4; ++x) pos.push_back(o + glm::dvec3(0.5 * x, 0.5 * y, 0));
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) quad(base + 5 * y + x, base + 5 * y + x + 1, base + 5 * y + x + 6, base + 5 * y + x + 5);
    }
  }
  // Interleave the pieces: a fixed permutation of the triangles.
  std::vector<uint32_t> perm(tris.size());
  std::iota(perm.begin(), perm.end(), 0u);
  uint64_t rng = 7;
  for (size_t i = perm.size(); i > 1; --i) {
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(perm[i - 1], perm[size_t(rng >> 33) % i]);
  }
  std::vector<uint32_t> idx;
  for (uint32_t t : perm) idx.insert(idx.end(), tris[t].begin(), tris[t].end());
  Scene s = test::one_primitive_scene(pos, idx, std::vector<glm::vec3>(pos.size(), glm::vec3(100.0f)));
  Surface surf = collect_surface(s);
  auto charts_with = [&](int threads, ChartStats* cs) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return build_charts(s, surf, ChartSettings(), cs);
  };
  ChartStats one_stats, two_stats;
  const std::vector<Chart> one = charts_with(1, &one_stats), two = charts_with(2, &two_stats);
  EXPECT_GT(one_stats.overlap_splits, 0u) << "no ramp was grown again";
  EXPECT_EQ(one_stats.overlap_splits, two_stats.overlap_splits);
  EXPECT_GE(one.size(), 10u * 2 + 10u * 6 + 10u);  // a ramp makes two charts or more
  ASSERT_EQ(one.size(), two.size());
  std::vector<uint8_t> taken(surf.triangles.size(), 0);
  uint32_t smallest_free = 0;
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].triangles, two[i].triangles) << "chart " << i;
    EXPECT_EQ(one[i].corners_m, two[i].corners_m) << "chart " << i;
    ASSERT_FALSE(one[i].triangles.empty());
    while (smallest_free < taken.size() && taken[smallest_free]) ++smallest_free;
    EXPECT_EQ(one[i].triangles.front(), smallest_free) << "chart " << i << " does not start at the next free seed";
    for (uint32_t t : one[i].triangles) {
      EXPECT_FALSE(taken[t]) << "triangle " << t << " in two charts";
      taken[t] = 1;
    }
  }
  EXPECT_EQ(std::count(taken.begin(), taken.end(), uint8_t(1)), std::ptrdiff_t(taken.size()));
}
