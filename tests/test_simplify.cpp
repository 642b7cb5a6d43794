// Stage 8, simplification: the written meshes show the texels the illumination
// map's triangles show, stay watertight, and keep TEXCOORD_1 where it is not
// affine; Draco quantises every primitive on one grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "exporter/pipeline.h"
#include "formats/draco_codec.h"
#include "formats/gltf_reader.h"
#include "tests/test_util.h"

namespace lumitex {
namespace {

using nlohmann::json;

// Texel centres inside each illumination-map triangle, found again on the
// simplified mesh of the same primitive and chart: how far (in texels) the uv
// the simplified mesh gives there lies from the texel centre.
struct TexelCheck {
  size_t texels = 0, missing = 0;
  double worst_texels = 0.0;
};

TexelCheck shown_texels(const BakedScene& b) {
  TexelCheck r;
  for (size_t p = 0; p < b.primitives.size(); ++p) {
    const OutputPrimitive& op = b.primitives[p];
    const OutputPrimitive& sp = b.simplified[p];
    std::map<uint32_t, std::vector<uint32_t>> by_chart;
    for (uint32_t t = 0; t < sp.chart.size(); ++t) by_chart[sp.chart[t]].push_back(t);
    const double S = double(b.atlas_sizes[op.atlas]);
    for (size_t t = 0; t < op.indices.size() / 3; ++t) {
      glm::dvec2 q[3];
      glm::dvec3 P[3];
      for (int k = 0; k < 3; ++k) {
        q[k] = glm::dvec2(op.uv[op.indices[3 * t + k]]) * S;
        P[k] = op.positions_m[op.indices[3 * t + k]];
      }
      const std::vector<uint32_t>& cand = by_chart[op.chart[t]];
      test::for_each_texel_centre(q, 0.01, [&](int x, int y, const double* bc) {
          const glm::dvec2 c(x + 0.5, y + 0.5);
          const glm::dvec3 X = bc[0] * P[0] + bc[1] * P[1] + bc[2] * P[2];
          ++r.texels;
          bool found = false;
          for (uint32_t s : cand) {
            const glm::dvec3 A = sp.positions_m[sp.indices[3 * s]], B = sp.positions_m[sp.indices[3 * s + 1]],
                             C = sp.positions_m[sp.indices[3 * s + 2]];
            glm::dvec3 e1 = B - A, e2 = C - A, d = X - A;
            double d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
            double d20 = glm::dot(d, e1), d21 = glm::dot(d, e2), den = d00 * d11 - d01 * d01;
            if (!(den > 0)) continue;
            double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den, u = 1 - v - w;
            if (u < -1e-9 || v < -1e-9 || w < -1e-9) continue;
            glm::dvec2 uv = u * glm::dvec2(sp.uv[sp.indices[3 * s]]) + v * glm::dvec2(sp.uv[sp.indices[3 * s + 1]]) +
                            w * glm::dvec2(sp.uv[sp.indices[3 * s + 2]]);
            glm::dvec2 err = glm::abs(uv * S - c);
            r.worst_texels = std::max({r.worst_texels, err.x, err.y});
            found = true;
            break;
          }
          if (!found) ++r.missing;
        });
    }
  }
  return r;
}

// Total length of the edges an odd number of triangles use (welded by exact
// position, all primitives together): the open border of the surface. A
// T-junction adds its edge and the two halves to it, so it must not grow.
double odd_edge_length(const std::vector<OutputPrimitive>& prims) {
  std::map<std::array<double, 3>, uint32_t> ids;
  std::vector<glm::dvec3> at;
  auto id = [&](const glm::dvec3& p) {
    auto ins = ids.emplace(std::array<double, 3>{p.x, p.y, p.z}, uint32_t(at.size()));
    if (ins.second) at.push_back(p);
    return ins.first->second;
  };
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const OutputPrimitive& op : prims)
    for (size_t t = 0; t < op.indices.size(); t += 3)
      for (int k = 0; k < 3; ++k) {
        uint32_t a = id(op.positions_m[op.indices[t + k]]), b = id(op.positions_m[op.indices[t + (k + 1) % 3]]);
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
  double len = 0;
  for (const auto& kv : uses)
    if (kv.second % 2) len += glm::length(at[kv.first.first] - at[kv.first.second]);
  return len;
}

// Area per chart, and whether every triangle faces the way its chart's do.
std::map<uint32_t, double> area_by_chart(const std::vector<OutputPrimitive>& prims, size_t* flipped,
                                         const std::vector<OutputPrimitive>* reference) {
  std::map<uint32_t, double> area;
  std::map<uint32_t, glm::dvec3> normal;
  if (reference)
    for (const OutputPrimitive& op : *reference)
      for (size_t t = 0; t < op.chart.size(); ++t) {
        const glm::dvec3 &a = op.positions_m[op.indices[3 * t]], &b = op.positions_m[op.indices[3 * t + 1]],
                         &c = op.positions_m[op.indices[3 * t + 2]];
        normal[op.chart[t]] += glm::cross(b - a, c - a);
      }
  for (const OutputPrimitive& op : prims)
    for (size_t t = 0; t < op.chart.size(); ++t) {
      const glm::dvec3 &a = op.positions_m[op.indices[3 * t]], &b = op.positions_m[op.indices[3 * t + 1]],
                       &c = op.positions_m[op.indices[3 * t + 2]];
      glm::dvec3 n = glm::cross(b - a, c - a);
      area[op.chart[t]] += 0.5 * glm::length(n);
      if (flipped && reference && glm::dot(n, normal[op.chart[t]]) <= 0) ++*flipped;
    }
  return area;
}

double point_segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  glm::dvec3 ab = b - a;
  double t = std::clamp(glm::dot(p - a, ab) / std::max(glm::dot(ab, ab), 1e-300), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

double point_triangle_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
  double h = glm::dot(p - a, n);
  glm::dvec3 q = p - h * n;
  auto inside = [&](const glm::dvec3& u, const glm::dvec3& v) { return glm::dot(glm::cross(v - u, q - u), n) >= 0; };
  if (inside(a, b) && inside(b, c) && inside(c, a)) return std::fabs(h);
  return std::min({point_segment_distance(p, a, b), point_segment_distance(p, b, c), point_segment_distance(p, c, a)});
}

size_t triangles(const std::vector<OutputPrimitive>& p) {
  size_t n = 0;
  for (const OutputPrimitive& o : p) n += o.indices.size() / 3;
  return n;
}

void expect_exact(const BakedScene& b, const std::string& what, double max_ratio) {
  ASSERT_TRUE(b.is_simplified);
  EXPECT_LE(double(triangles(b.simplified)), max_ratio * double(triangles(b.primitives))) << what;
  TexelCheck tc = shown_texels(b);
  EXPECT_GT(tc.texels, 1000u) << what;
  EXPECT_EQ(tc.missing, 0u) << what << ": texel centres on no simplified triangle";
  EXPECT_LE(tc.worst_texels, 1.0 / 128.0) << what << ": a texel moved";
  // The map's own T-junctions (surfaces tessellated differently where they meet)
  // may close as collinear vertices go; none may open.
  EXPECT_LE(odd_edge_length(b.simplified), odd_edge_length(b.primitives) + 1e-9) << what << ": a T-junction opened";
  size_t flipped = 0;
  std::map<uint32_t, double> before = area_by_chart(b.primitives, nullptr, nullptr),
                             after = area_by_chart(b.simplified, &flipped, &b.primitives);
  EXPECT_EQ(flipped, 0u) << what;
  ASSERT_EQ(before.size(), after.size()) << what;
  for (const auto& kv : before) EXPECT_NEAR(after[kv.first], kv.second, 1e-9 * (1 + kv.second)) << what << " chart " << kv.first;
  EXPECT_LE(b.report.simplify.planar_deviation_m, 1e-6) << what;
}

BakedScene bake(const Scene& s, ExportSettings st = ExportSettings()) {
  StatusOr<BakedScene> b = bake_scene(s, st, nullptr);
  EXPECT_TRUE(b.ok()) << b.status().message();
  return b.take();
}

TEST(Simplify, PlanarExamplesShowTheSameTexelsWithFarFewerTriangles) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    StatusOr<Scene> s = read_gltf(test::source_path(std::string("examples/") + ex + "/scene.gltf"));
    ASSERT_TRUE(s.ok());
    BakedScene b = bake(s.value());
    // spot_room: 5920 -> 629 (its spot rim is many small charts); lit_panel: 3400 -> 12.
    expect_exact(b, ex, std::string(ex) == "lit_panel" ? 0.01 : 0.15);
  }
}

// A 4 x 4 m floor of 16 x 16 quads with the user's TEXCOORD_1: affine on the
// left half, bilinear on the right (v gains 0.3 (x - 2) y / 16), which is affine
// on no two neighbouring triangles. Only the left half may merge.
TEST(Simplify, Texcoord1MergesOnlyWhereAffine) {
  const int n = 16;
  std::vector<glm::dvec3> pos;
  std::vector<glm::vec2> uv1;
  std::vector<glm::vec3> lux;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) {
      double X = 4.0 * x / n, Y = 4.0 * y / n;
      pos.emplace_back(X, 0.0, -Y);
      double u = X / 4.0, v = Y / 4.0;
      if (X > 2.0) v += 0.3 * (X - 2.0) * Y / 16.0;
      uv1.emplace_back(float(u), float(v));
      lux.emplace_back(float(100 + 50 * X + 30 * Y));
    }
  std::vector<uint32_t> idx;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
      idx.insert(idx.end(), {a, b, d, a, d, c});
    }
  Scene s = test::one_primitive_scene(pos, idx, lux);
  s.primitives[0].uv1 = uv1;
  ASSERT_TRUE(validate_scene(s).ok());
  ExportSettings st;
  st.density.min_texels_per_metre = 64;  // enough texels to see a moved one
  BakedScene b = bake(s, st);
  ASSERT_EQ(b.charts.size(), 1u);
  ASSERT_TRUE(b.charts[0].from_uv1);
  expect_exact(b, "texcoord_1", 0.6);
  // The bent half keeps every triangle: 16 x 8 quads.
  size_t right = 0;
  for (size_t t = 0; t < b.simplified[0].indices.size(); t += 3) {
    glm::dvec3 c = (b.simplified[0].positions_m[b.simplified[0].indices[t]] + b.simplified[0].positions_m[b.simplified[0].indices[t + 1]] +
                    b.simplified[0].positions_m[b.simplified[0].indices[t + 2]]) / 3.0;
    right += c.x > 2.0;
  }
  EXPECT_EQ(right, size_t(2 * n * n / 2));
  EXPECT_LT(triangles(b.simplified), size_t(2 * n * n / 2 + 40)) << "the affine half merges";
}

// A sphere (radius 1 m, 64 segments, 32 rings): doubly curved, so its charts go
// through meshoptimizer within the tolerance, borders locked so charts stay
// watertight. (A cylinder would not do: its strips are planar.)
TEST(Simplify, CurvedChartsWithinTheTolerance) {
  const int seg = 64, rings = 32;
  std::vector<glm::dvec3> pos;
  std::vector<glm::vec3> lux;
  for (int r = 0; r <= rings; ++r)
    for (int k = 0; k < seg; ++k) {
      double th = M_PI * r / rings, a = 2 * M_PI * k / seg;
      pos.emplace_back(std::sin(th) * std::cos(a), std::cos(th), std::sin(th) * std::sin(a));
      lux.emplace_back(float(200 + 100 * std::cos(th)));
    }
  std::vector<uint32_t> idx;
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < seg; ++k) {
      uint32_t a = r * seg + k, b = r * seg + (k + 1) % seg, c = a + seg, d = b + seg;
      if (r > 0) idx.insert(idx.end(), {a, b, d});          // outward
      if (r < rings - 1) idx.insert(idx.end(), {a, d, c});
    }
  Scene s = test::one_primitive_scene(pos, idx, lux);
  ASSERT_TRUE(validate_scene(s).ok());
  for (double tol : {0.002, 0.02}) {
    ExportSettings st;
    st.simplify.tolerance_m = tol;
    BakedScene b = bake(s, st);
    const size_t in = triangles(b.primitives), out = triangles(b.simplified);
    EXPECT_LT(out, in) << tol;
    EXPECT_GT(b.report.simplify.curved_groups, 0u);
    EXPECT_LE(b.report.simplify.curved_deviation_m, tol * 1.0001);
    // Every input vertex lies within the tolerance of the simplified surface
    // (the cylinder's vertices are on it; the chords between them are inside).
    double worst = 0;
    for (const glm::dvec3& p : s.primitives[0].positions_m) {
      double best = 1e300;
      for (const OutputPrimitive& op : b.simplified)
        for (size_t t = 0; t < op.indices.size(); t += 3) {
          glm::dvec3 A = op.positions_m[op.indices[t]], B = op.positions_m[op.indices[t + 1]], C = op.positions_m[op.indices[t + 2]];
          best = std::min(best, point_triangle_distance(p, A, B, C));
        }
      worst = std::max(worst, best);
    }
    EXPECT_LE(worst, 2.0 * tol) << tol;
    EXPECT_LE(odd_edge_length(b.simplified), odd_edge_length(b.primitives) + 1e-9) << tol << ": chart borders locked";
    if (tol == 0.02) EXPECT_LT(out, in / 2) << "a 2 cm tolerance halves a 1 m sphere at least";
  }
}

// Smallest 2 * area / longest edge^2 over the written triangles, in float32 as
// the writers store them (a triangle with no area is dropped by Draco).
double thinnest(const std::vector<OutputPrimitive>& prims) {
  double q = 1e300;
  for (const OutputPrimitive& op : prims)
    for (size_t t = 0; t < op.indices.size(); t += 3) {
      glm::dvec3 P[3];
      for (int k = 0; k < 3; ++k) P[k] = glm::dvec3(glm::vec3(op.positions_m[op.indices[t + k]]));
      double longest = std::max({glm::dot(P[1] - P[0], P[1] - P[0]), glm::dot(P[2] - P[1], P[2] - P[1]),
                                 glm::dot(P[0] - P[2], P[0] - P[2])});
      q = std::min(q, glm::length(glm::cross(P[1] - P[0], P[2] - P[0])) / longest);
    }
  return q;
}

// The box of the Blender spot_room as the adaptive illumination map refines it
// (edges halved towards the spot's rim and the shadow, both sides baked): its
// back sides' charts fold over the box's edges and go through meshoptimizer,
// which left triangles with three corners on one line; Draco dropped them and
// the export failed. tests/data/refined_box.gltf is that box, cut from the export.
TEST(Simplify, RefinedBoxKeepsNoThinTriangles) {
  StatusOr<Scene> s = read_gltf(test::source_path("tests/data/refined_box.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  BakedScene b = bake(s.value());
  EXPECT_GT(b.report.simplify.curved_groups, 0u) << "the case must reach meshoptimizer";
  EXPECT_LT(triangles(b.simplified), triangles(b.primitives));
  EXPECT_GE(thinnest(b.primitives), 1e-3) << "the input has no thin triangle";
  EXPECT_GE(thinnest(b.simplified), 1e-3);
  const std::string dir = test::temp_dir("refined_box");
  test::RunResult r = test::run_cli("export " + test::source_path("tests/data/refined_box.gltf") + " -o " + dir + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// A planar region grows through shared edges only: two coplanar triangles of
// one chart that touch at a corner are two regions, two sharing an edge one.
TEST(Simplify, RegionsGrowThroughEdgesNotCorners) {
  OutputPrimitive op;
  op.node = 0;
  op.atlas = 0;
  // A bow tie at the origin (one shared corner), then a square of two
  // triangles (one shared edge); all counter-clockwise seen from +z.
  op.positions_m = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0},
                    {5, 0, 0}, {6, 0, 0}, {6, 1, 0}, {5, 1, 0}};
  op.indices = {0, 1, 2, 3, 4, 0, 5, 6, 7, 5, 7, 8};
  for (const glm::dvec3& q : op.positions_m) op.uv.push_back(glm::vec2(float(q.x / 16 + 0.5), float(q.y / 16 + 0.5)));
  op.chart.assign(4, 0);
  std::vector<Chart> charts(1);
  SimplifyStats st;
  std::vector<OutputPrimitive> out = simplify_meshes({op}, charts, {64}, SimplifySettings{}, &st);
  EXPECT_EQ(st.regions, 3u);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].indices.size(), op.indices.size()) << "no vertex is inside a region or on a straight border";
}

// Connected pieces are simplified in parallel, each with triangle lists that
// its thread reuses from piece to piece: 200 separate squares of 2 x 2 to 5 x 5
// quads (so that one piece's vertices are not laid out like the last one's)
// lose as many triangles together as each does alone.
TEST(Simplify, EachConnectedPieceAsIfAlone) {
  auto squares = [](const std::vector<int>& quads) {
    OutputPrimitive op;
    op.node = 0;
    op.atlas = 0;
    for (size_t s = 0; s < quads.size(); ++s) {
      const int n = quads[s];
      const uint32_t base = uint32_t(op.positions_m.size());
      for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x) op.positions_m.push_back({10.0 * double(s) + x, y, 0.0});
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const uint32_t a = base + uint32_t((n + 1) * y + x), b = a + 1, c = a + uint32_t(n) + 2, d = a + uint32_t(n) + 1;
          op.indices.insert(op.indices.end(), {a, b, c, a, c, d});
        }
    }
    for (const glm::dvec3& q : op.positions_m) op.uv.push_back(glm::vec2(float(q.x / 2048), float(q.y / 2048)));
    op.chart.assign(op.indices.size() / 3, 0);
    return op;
  };
  std::vector<Chart> charts(1);
  std::vector<int> quads;
  SimplifyStats alone_sum;
  for (int s = 0; s < 200; ++s) {
    quads.push_back(2 + (s * 7) % 4);
    SimplifyStats one;
    simplify_meshes({squares({quads.back()})}, charts, {4096}, SimplifySettings{}, &one);
    ASSERT_LT(one.triangles_out, one.triangles_in) << "a square loses triangles";
    alone_sum.regions += one.regions;
    alone_sum.triangles_out += one.triangles_out;
    alone_sum.vertices_out += one.vertices_out;
  }
  SimplifyStats all;
  simplify_meshes({squares(quads)}, charts, {4096}, SimplifySettings{}, &all);
  EXPECT_EQ(all.regions, alone_sum.regions);
  EXPECT_EQ(all.triangles_out, alone_sum.triangles_out);
  EXPECT_EQ(all.vertices_out, alone_sum.vertices_out);
}

TEST(Simplify, OffKeepsEveryTriangle) {
  StatusOr<Scene> s = read_gltf(test::source_path("examples/spot_room/scene.gltf"));
  ASSERT_TRUE(s.ok());
  ExportSettings st;
  st.simplify.enabled = false;
  BakedScene b = bake(s.value(), st);
  EXPECT_FALSE(b.is_simplified);
  EXPECT_EQ(&b.output_meshes(), &b.primitives);
  EXPECT_EQ(b.report.output_triangles, s.value().triangle_count());
}

// Every Draco primitive of a .glb decoded: a position two primitives share
// decodes to the same floats in both (one quantisation grid), so no pinholes.
TEST(Simplify, DracoSharedVerticesDecodeToOnePlace) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    for (const char* extra : {"", "--no-simplify"}) {
      std::string out = test::temp_dir(std::string("draco_grid_") + ex + (*extra ? "_full" : ""));
      test::RunResult r = test::run_cli("export " + test::source_path(std::string("examples/") + ex + "/scene.gltf") + " -o " + out +
                                        " --quiet --formats gltf " + extra);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      test::Glb g = test::parse_glb(test::slurp(out + "/scene.glb"));
      struct V { glm::vec3 p; int prim; };
      std::vector<V> all;
      int prim = 0;
      for (const json& m : g.j["meshes"])
        for (const json& p : m["primitives"]) {
          const json& ext = p["extensions"]["KHR_draco_mesh_compression"];
          const json& view = g.j["bufferViews"][ext["bufferView"].get<int>()];
          StatusOr<TexturedMesh> dec = draco_decode(reinterpret_cast<const uint8_t*>(g.bin.data()) + view["byteOffset"].get<size_t>(),
                                                    view["byteLength"], ext["attributes"]["POSITION"], ext["attributes"]["TEXCOORD_0"]);
          ASSERT_TRUE(dec.ok());
          for (const glm::vec3& q : dec.value().positions) all.push_back({q, prim});
          ++prim;
        }
      ASSERT_GT(prim, 1) << ex;
      // Pairs from different primitives closer than 1 mm: equal, or apart (a pinhole).
      const float cell = 1e-3f;
      std::unordered_multimap<int64_t, size_t> grid;
      auto key = [&](int64_t x, int64_t y, int64_t z) { return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791); };
      for (size_t i = 0; i < all.size(); ++i)
        grid.emplace(key(int64_t(std::floor(all[i].p.x / cell)), int64_t(std::floor(all[i].p.y / cell)), int64_t(std::floor(all[i].p.z / cell))), i);
      size_t equal = 0, apart = 0;
      for (size_t i = 0; i < all.size(); ++i) {
        int64_t cx = int64_t(std::floor(all[i].p.x / cell)), cy = int64_t(std::floor(all[i].p.y / cell)), cz = int64_t(std::floor(all[i].p.z / cell));
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              auto range = grid.equal_range(key(cx + dx, cy + dy, cz + dz));
              for (auto it = range.first; it != range.second; ++it) {
                const V& o = all[it->second];
                if (it->second <= i || o.prim == all[i].prim) continue;
                float d = glm::length(o.p - all[i].p);
                if (d == 0.0f) ++equal;
                else if (d < cell) ++apart;
              }
            }
      }
      EXPECT_GT(equal, 0u) << ex << extra << ": primitives share vertices";
      EXPECT_EQ(apart, 0u) << ex << extra << ": shared vertices decoded apart";
    }
  }
}

}  // namespace
}  // namespace lumitex

namespace lumitex {
namespace {

// examples/curved_spot (a sphere under a spot whose rim crosses it): simplified
// and full outputs measure alike, within what the tolerance can move.
TEST(Simplify, CurvedExampleMeasuresLikeTheFullMesh) {
  const std::string in = test::source_path("examples/curved_spot/scene.gltf");
  json m[2];
  for (int full = 0; full < 2; ++full) {
    std::string out = test::temp_dir(std::string("curved_") + (full ? "full" : "simplified"));
    test::RunResult r = test::run_cli("export " + in + " -o " + out + " --quiet" + (full ? " --no-simplify" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json rep = json::parse(test::slurp(out + "/scene.report.json"));
    if (!full) {
      EXPECT_LT(rep["output_triangles"].get<int>(), rep["simplification"]["triangles_in"].get<int>() * 3 / 4);
      EXPECT_GT(rep["simplification"]["curved_groups_simplified"].get<int>(), 0);
      EXPECT_LT(rep["simplification"]["largest_curved_deviation_m"].get<double>(), 0.6 / 100.0) << "under 1 % of the radius";
    }
    r = test::run_cli("measure " + in + " " + out + " --quiet --samples 50000 --json " + out + "/measure.json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    m[full] = json::parse(test::slurp(out + "/measure.json"));
  }
  for (const char* o : {"gltf", "vrml"}) {
    const json &a = m[0]["outputs"][o], &b = m[1]["outputs"][o];
    EXPECT_EQ(a["unmatched_points"], 0) << o;
    EXPECT_NEAR(a["all"]["mean"].get<double>(), b["all"]["mean"].get<double>(), 0.05) << o;
    EXPECT_NEAR(a["all"]["p99"].get<double>(), b["all"]["p99"].get<double>(), 0.25) << o;
    EXPECT_NEAR(a["spot"]["mean"].get<double>(), b["spot"]["mean"].get<double>(), 0.05) << o;
  }
}

}  // namespace
}  // namespace lumitex
