// End to end on the bundled examples: the CLI's outputs, the atlas against the
// analytic luminance tone-mapped per texel (the spot is white where the operator
// says so, the texture's pattern shows where it does not), both sides of the
// translucent panel, and byte-identical output across runs and thread counts.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <tuple>

#include "exporter/density.h"
#include "exporter/pipeline.h"
#include "exporter/texture.h"
#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "tests/test_util.h"

using namespace lumitex;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The generator's lights (examples/generate.py), evaluated exactly.
struct Lights {
  json j;
  explicit Lights(const std::string& path) { std::ifstream(path) >> j; }
  double illuminance(const glm::dvec3& p, const glm::dvec3& n) const {
    double e = j["ambient_lux"];
    for (const json& L : j["lights"]) {
      glm::dvec3 lp(L["position"][0], L["position"][1], L["position"][2]);
      glm::dvec3 d = lp - p;
      double r2 = glm::dot(d, d);
      glm::dvec3 l = glm::normalize(d);
      double c = glm::dot(n, l);
      if (c <= 0) continue;
      double f = 1.0;
      if (L["type"] == "spot") {
        glm::dvec3 dir = glm::normalize(glm::dvec3(L["direction"][0], L["direction"][1], L["direction"][2]));
        double ca = glm::dot(dir, -l), ci = std::cos(double(L["inner_deg"]) * M_PI / 180), co = std::cos(double(L["outer_deg"]) * M_PI / 180);
        if (ca >= ci) f = 1;
        else if (ca <= co) f = 0;
        else { double t = (ca - co) / (ci - co); f = t * t * (3 - 2 * t); }
      }
      e += double(L["intensity_cd"]) * f * c / r2;
    }
    return e;
  }
};

struct InMemory {
  BakedScene baked;
  std::vector<std::vector<uint8_t>> atlases;
};

InMemory bake(const Scene& scene, ExportSettings st = ExportSettings()) {
  InMemory m;
  std::mutex mu;
  AtlasSink sink = [&](const AtlasImage& img) {
    std::lock_guard<std::mutex> l(mu);
    if (m.atlases.size() <= size_t(img.index)) m.atlases.resize(img.index + 1);
    m.atlases[img.index].assign(img.rgb, img.rgb + size_t(img.size) * img.size * 3);
    return Status();
  };
  StatusOr<BakedScene> b = bake_scene(scene, st, sink);
  EXPECT_TRUE(b.ok()) << b.status().message();
  m.baked = b.take();
  return m;
}

// A texel centre inside an output triangle, with everything needed to check it.
struct TexelSample {
  int atlas, x, y;
  glm::dvec3 world;
  glm::vec2 uv0;
  glm::vec3 e_front, e_back;  // the illumination map interpolated
  uint32_t prim;
  double area_m2;             // surface area one texel covers (densities differ per chart)
};

// Visits texel centres well inside each output triangle of the given node.
template <class F>
void for_each_inner_texel(const Scene& s, const InMemory& m, const std::string& node, int side, F&& f) {
  for (const OutputPrimitive& op : m.baked.primitives) {
    if (s.nodes[op.node].name != node || op.side != side) continue;
    const int S = m.baked.atlas_sizes[op.atlas];
    for (size_t t = 0; t < op.source.size(); ++t) {
      const SurfaceTriangle& st = op.source[t];
      const Primitive& pr = s.primitives[st.prim];
      // Output corner k shows source corner perm[k] (the back side is re-wound).
      const int perm[3] = {0, side ? 2 : 1, side ? 1 : 2};
      glm::dvec2 q[3];
      uint32_t src[3];
      for (int k = 0; k < 3; ++k) {
        q[k] = glm::dvec2(op.uv[op.indices[3 * t + k]]) * double(S);
        src[k] = pr.indices[3 * st.index + perm[k]];
      }
      double D = (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[1].y - q[0].y) * (q[2].x - q[0].x);
      const glm::dvec3 p0 = pr.positions_m[pr.indices[3 * st.index]], p1 = pr.positions_m[pr.indices[3 * st.index + 1]],
                       p2 = pr.positions_m[pr.indices[3 * st.index + 2]];
      const double texel_area = 0.5 * glm::length(glm::cross(p1 - p0, p2 - p0)) / (0.5 * std::fabs(D));
      test::for_each_texel_centre(q, 0.02, [&](int x, int y, const double* w) {
          TexelSample ts;
          ts.atlas = op.atlas; ts.x = x; ts.y = y; ts.prim = st.prim; ts.area_m2 = texel_area;
          ts.world = glm::dvec3(0.0);
          ts.uv0 = glm::vec2(0.0f);
          ts.e_front = ts.e_back = glm::vec3(0.0f);
          for (int k = 0; k < 3; ++k) {
            ts.world += w[k] * pr.positions_m[src[k]];
            if (!pr.uv0.empty()) ts.uv0 += float(w[k]) * pr.uv0[src[k]];
            ts.e_front += float(w[k]) * pr.illuminance_front_lux[src[k]];
            ts.e_back += float(w[k]) * pr.illuminance_back_lux[src[k]];
          }
          f(ts);
        });
    }
  }
}

glm::ivec3 atlas_px(const InMemory& m, const TexelSample& t) {
  const int S = m.baked.atlas_sizes[t.atlas];
  const uint8_t* p = &m.atlases[t.atlas][(size_t(t.y) * S + t.x) * 3];
  return {p[0], p[1], p[2]};
}

glm::vec3 expected_8bit(const ToneMapper& tm, const glm::vec3& nits) {
  glm::vec3 d = tm.map(nits), o;
  for (int c = 0; c < 3; ++c) o[c] = 255.0f * SrgbEncoder::srgb_from_linear(std::min(1.0f, d[c]));
  return o;
}

}  // namespace

TEST(Examples, CliExportsEachExampleWithATrueReport) {
  for (const char* ex : {"spot_room", "lit_panel"}) {
    std::string out = test::temp_dir(std::string("cli_") + ex);
    test::RunResult r = test::run_cli("export " + test::source_path(std::string("examples/") + ex + "/scene.gltf") + " -o " + out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json rep;
    std::ifstream(out + "/scene.report.json") >> rep;
    StatusOr<Scene> s = read_gltf(test::source_path(std::string("examples/") + ex + "/scene.gltf"));
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(rep["input_triangles"], s.value().triangle_count());
    // Nothing degenerate here; double-sided triangles are written once per side.
    size_t two_sided = 0;
    for (const Primitive& p : s.value().primitives)
      if (s.value().materials[p.material].double_sided) two_sided += p.triangle_count();
    // Every triangle goes into the map; stage 8 writes fewer showing the same texels.
    EXPECT_EQ(rep["simplification"]["triangles_in"], s.value().triangle_count() + two_sided);
    EXPECT_EQ(rep["output_triangles"], rep["simplification"]["triangles_out"]);
    EXPECT_LT(rep["output_triangles"].get<size_t>(), (s.value().triangle_count() + two_sided) / 4) << ex << ": planar rooms shrink";
    EXPECT_EQ(rep["texels"]["baked"].get<uint64_t>(),
              rep["texels"]["centre_inside_triangle"].get<uint64_t>() + rep["texels"]["shifted_to_nearest_side"].get<uint64_t>());
    ASSERT_GE(rep["atlases"]["count"].get<int>(), 1);
    double util = 0, area = 0;
    for (const json& a : rep["atlases"]["images"]) {
      std::string file = out + "/" + a["file"].get<std::string>();
      ASSERT_TRUE(fs::exists(file)) << file;
      StatusOr<RgbImage> img = read_image_rgb8(file);
      ASSERT_TRUE(img.ok());
      EXPECT_EQ(img.value().width, a["size"].get<int>());
      double A = double(img.value().width) * img.value().height;
      util += a["utilisation"].get<double>() * A;
      area += A;
    }
    EXPECT_NEAR(rep["atlases"]["utilisation"].get<double>(), util / area, 1e-9);
    EXPECT_GT(rep["texels"]["baked"].get<uint64_t>(), 10000u);
    EXPECT_EQ(rep["tone_mapping"]["operator"], "reinhard");
    // Nothing but the outputs (no temporary folder left behind).
    for (auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  }
}

TEST(Examples, SpotRoomAtlasMatchesAnalyticLuminance) {
  StatusOr<Scene> sc = read_gltf(test::source_path("examples/spot_room/scene.gltf"));
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  const Scene& s = sc.value();
  Lights lights(test::source_path("examples/spot_room/lights.json"));
  InMemory m = bake(s);
  const ToneMapper& tm = m.baked.mapping.tone;
  // The tile texture: 128 x 128, 16-texel squares, colours from the generator.
  const glm::vec3 light = glm::vec3(205, 180, 140) / 255.0f, dark = glm::vec3(110, 90, 70) / 255.0f;
  auto lin = [](glm::vec3 c) { for (int k = 0; k < 3; ++k) c[k] = SrgbEncoder::linear_from_srgb(c[k]); return c; };
  const glm::vec3 light_lin = lin(light), dark_lin = lin(dark);

  size_t n = 0, white_expected = 0, white_ok = 0, pattern_in_spot = 0;
  double max_imap_err = 0, sum_analytic_err = 0, sum_area = 0;
  double sum_light = 0, sum_dark = 0;
  size_t n_light = 0, n_dark = 0;
  for_each_inner_texel(s, m, "floor", 0, [&](const TexelSample& t) {
    double tx = (t.uv0.x - std::floor(t.uv0.x)) * 128, ty = (t.uv0.y - std::floor(t.uv0.y)) * 128;
    double fx = std::fmod(tx, 16.0), fy = std::fmod(ty, 16.0);
    if (fx < 2 || fx > 14 || fy < 2 || fy > 14) return;  // away from the squares' edges
    bool is_light = ((int(tx) / 16) + (int(ty) / 16)) % 2 == 0;
    glm::vec3 color = is_light ? light_lin : dark_lin;
    glm::ivec3 got = atlas_px(m, t);
    // Against the illumination map (what lumitex was given): dither and float error only.
    glm::vec3 want = expected_8bit(tm, color * t.e_front / float(M_PI));
    for (int c = 0; c < 3; ++c) max_imap_err = std::max(max_imap_err, std::fabs(double(got[c]) - want[c]));
    // Against the analytic light (adds the map's own interpolation error).
    double e = lights.illuminance(t.world, {0, 1, 0});
    glm::vec3 nits = color * float(e / M_PI);
    glm::vec3 wa = expected_8bit(tm, nits);
    // Area-weighted: charts differ in density, so texels differ in the area they show.
    for (int c = 0; c < 3; ++c) sum_analytic_err += t.area_m2 * std::fabs(double(got[c]) - wa[c]) / 3;
    sum_area += t.area_m2;
    ++n;
    glm::vec3 d = tm.map(nits), di = tm.map(color * t.e_front / float(M_PI));
    // Reinhard keeps the chromaticity, so a channel reaches display white on its
    // own: wherever the operator puts a channel above 1, it must be 255.
    for (int c = 0; c < 3; ++c)
      if (d[c] > 1.0f && di[c] > 1.0f) {
        ++white_expected;
        white_ok += got[c] == 255;
      }
    if (e > 1000 && !is_light && std::max({d.r, d.g, d.b}) < 0.95f && got.r < 250) ++pattern_in_spot;
    if (std::max({d.r, d.g, d.b}) < 0.5f && e < 100) {
      (is_light ? sum_light : sum_dark) += got.g;
      (is_light ? n_light : n_dark) += 1;
    }
  });
  ASSERT_GT(n, 100000u);
  EXPECT_LE(max_imap_err, 1.5) << "against the illumination map";
  // The illumination map is linear between vertices 0.1 m apart; that is the
  // error the input itself carries (measured 1.51 levels on average).
  EXPECT_LT(sum_analytic_err / sum_area, 2.0) << "area-weighted mean 8-bit error against the analytic light";
  EXPECT_GT(white_expected, 1000u) << "the spot saturates";
  EXPECT_EQ(white_ok, white_expected) << "white where the operator says display white";
  EXPECT_GT(pattern_in_spot, 1000u) << "dark squares inside the spot stay below white";
  ASSERT_GT(n_light, 1000u);
  ASSERT_GT(n_dark, 1000u);
  EXPECT_GT(sum_light / n_light - sum_dark / n_dark, 30.0) << "the tiles show where nothing saturates";
  std::printf("spot_room: %zu texels checked; max error vs i-map %.2f levels; mean vs analytic %.3f levels\n", n,
              max_imap_err, sum_analytic_err / sum_area);
}

TEST(Examples, LitPanelBothSidesFollowTheFormula) {
  StatusOr<Scene> sc = read_gltf(test::source_path("examples/lit_panel/scene.gltf"));
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  const Scene& s = sc.value();
  InMemory m = bake(s);
  const ToneMapper& tm = m.baked.mapping.tone;
  const Material& mat = s.materials[s.primitives[1].material];
  ASSERT_TRUE(mat.double_sided);
  ASSERT_NEAR(mat.ktd, 0.45f, 1e-6);
  const glm::vec3 stripe_a = glm::vec3(235, 225, 200) / 255.0f, stripe_b = glm::vec3(190, 120, 80) / 255.0f;
  for (int side = 0; side < 2; ++side) {
    size_t n = 0;
    double max_err = 0, mean = 0;
    for_each_inner_texel(s, m, "panel", side, [&](const TexelSample& t) {
      double tx = std::clamp(t.uv0.x, 0.0f, 1.0f) * 64;
      double fx = std::fmod(tx, 8.0);
      if (fx < 1.5 || fx > 6.5) return;
      glm::vec3 c = (int(tx) / 8) % 2 == 0 ? stripe_a : stripe_b;
      for (int k = 0; k < 3; ++k) c[k] = SrgbEncoder::linear_from_srgb(c[k]);
      glm::vec3 seen = side ? t.e_back : t.e_front, through = side ? t.e_front : t.e_back;
      glm::vec3 nits = c * (0.55f * seen + 0.45f * through) / float(M_PI);
      glm::vec3 want = expected_8bit(tm, nits);
      glm::ivec3 got = atlas_px(m, t);
      for (int k = 0; k < 3; ++k) max_err = std::max(max_err, std::fabs(double(got[k]) - want[k]));
      mean += got.g;
      ++n;
    });
    ASSERT_GT(n, 1000u) << "side " << side;
    EXPECT_LE(max_err, 1.5) << "side " << side;
    std::printf("lit_panel side %d: %zu texels, max error %.2f levels, mean green %.1f\n", side, n, max_err, mean / n);
  }
}

TEST(Examples, SameBytesForAnyThreadCount) {
  StatusOr<Scene> sc = read_gltf(test::source_path("examples/spot_room/scene.gltf"));
  ASSERT_TRUE(sc.ok());
  ExportSettings one, two;
  one.threads = 1;
  two.threads = 2;
  InMemory a = bake(sc.value(), one), b = bake(sc.value(), two), c = bake(sc.value(), two);
  ASSERT_EQ(a.atlases.size(), b.atlases.size());
  for (size_t i = 0; i < a.atlases.size(); ++i) {
    EXPECT_TRUE(a.atlases[i] == b.atlases[i]) << "atlas " << i << " differs between 1 and 2 threads";
    EXPECT_TRUE(b.atlases[i] == c.atlases[i]) << "atlas " << i << " differs between runs";
  }
  ASSERT_EQ(a.baked.primitives.size(), b.baked.primitives.size());
  for (size_t i = 0; i < a.baked.primitives.size(); ++i) {
    EXPECT_EQ(a.baked.primitives[i].uv, b.baked.primitives[i].uv);
    EXPECT_EQ(a.baked.primitives[i].indices, b.baked.primitives[i].indices);
  }
  // The simplified meshes (regions and adjacency are built in parallel).
  ASSERT_TRUE(a.baked.is_simplified);
  ASSERT_EQ(a.baked.simplified.size(), b.baked.simplified.size());
  for (size_t i = 0; i < a.baked.simplified.size(); ++i) {
    EXPECT_EQ(a.baked.simplified[i].positions_m, b.baked.simplified[i].positions_m);
    EXPECT_EQ(a.baked.simplified[i].indices, b.baked.simplified[i].indices);
  }
  // And the files the CLI writes.
  std::string o1 = test::temp_dir("det1"), o2 = test::temp_dir("det2");
  std::string in = test::source_path("examples/lit_panel/scene.gltf");
  ASSERT_EQ(test::run_cli("export " + in + " -o " + o1 + " --threads 1 --quiet").exit_code, 0);
  ASSERT_EQ(test::run_cli("export " + in + " -o " + o2 + " --threads 2 --quiet").exit_code, 0);
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(bytes(o1 + "/scene_atlas_00.png"), bytes(o2 + "/scene_atlas_00.png"));
  // The report lists the outputs' sizes by name (its workers finish atlases in no
  // fixed order), so all but its timings are the same too.
  nlohmann::ordered_json r1, r2;  // in the file's order (json would sort the keys)
  std::ifstream(o1 + "/scene.report.json") >> r1;
  std::ifstream(o2 + "/scene.report.json") >> r2;
  EXPECT_EQ(r1["outputs"].dump(), r2["outputs"].dump());
  std::vector<std::string> names;
  for (const auto& kv : r1["outputs"]["bytes"].items()) names.push_back(kv.key());
  EXPECT_GE(names.size(), 3u);
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end())) << r1["outputs"]["bytes"].dump();
}

TEST(Examples, ChartColorsPaintEachChartFlatInTheSameLayout) {
  // --chart-colors (tests/browser counts a viewer's mixed charts with it) must
  // keep the default's layout exactly and paint each chart's whole rectangle,
  // gutter and alignment included, with its own colour, unused space black.
  StatusOr<Scene> sc = read_gltf(test::source_path("examples/curved_spot/scene.gltf"));
  ASSERT_TRUE(sc.ok());
  ExportSettings colours;
  colours.chart_colors = true;
  InMemory d = bake(sc.value()), c = bake(sc.value(), colours);
  ASSERT_EQ(d.baked.atlas_sizes, c.baked.atlas_sizes);
  ASSERT_EQ(d.baked.charts.size(), c.baked.charts.size());
  ASSERT_EQ(d.baked.primitives.size(), c.baked.primitives.size());
  for (size_t i = 0; i < d.baked.primitives.size(); ++i) EXPECT_EQ(d.baked.primitives[i].uv, c.baked.primitives[i].uv);
  std::vector<std::vector<int32_t>> owner(c.atlases.size());
  for (size_t a = 0; a < owner.size(); ++a) owner[a].assign(size_t(c.baked.atlas_sizes[a]) * c.baked.atlas_sizes[a], -1);
  std::set<std::tuple<int, int, int>> distinct;
  for (size_t ci = 0; ci < c.baked.charts.size(); ++ci) {
    const Chart& ch = c.baked.charts[ci];
    const Chart& dh = d.baked.charts[ci];
    ASSERT_EQ(std::make_tuple(ch.atlas, ch.x, ch.y, ch.rotated, ch.width_px, ch.height_px),
              std::make_tuple(dh.atlas, dh.x, dh.y, dh.rotated, dh.width_px, dh.height_px));
    const glm::u8vec3 col = chart_color(ch);
    distinct.insert({col.r, col.g, col.b});
    const int S = c.baked.atlas_sizes[ch.atlas];
    size_t wrong = 0;
    for (int y = ch.y; y < ch.y + chart_rect_height(ch); ++y)
      for (int x = ch.x; x < ch.x + chart_rect_width(ch); ++x) {
        owner[ch.atlas][size_t(y) * S + x] = int32_t(ci);
        const uint8_t* p = &c.atlases[ch.atlas][(size_t(y) * S + x) * 3];
        wrong += p[0] != col.r || p[1] != col.g || p[2] != col.b;
      }
    EXPECT_EQ(wrong, 0u) << "chart " << ci;
  }
  // Colours differ between most charts (512 of them), and unused space is black.
  EXPECT_GT(distinct.size(), c.baked.charts.size() * 3 / 4);
  size_t lit_unused = 0;
  for (size_t a = 0; a < owner.size(); ++a)
    for (size_t i = 0; i < owner[a].size(); ++i)
      if (owner[a][i] < 0) lit_unused += c.atlases[a][i * 3] | c.atlases[a][i * 3 + 1] | c.atlases[a][i * 3 + 2];
  EXPECT_EQ(lit_unused, 0u);
  // The CLI refuses it with false colour, which also chooses the colours.
  EXPECT_EQ(test::run_cli("export " + test::source_path("examples/lit_panel/scene.gltf") + " -o " +
                          test::temp_dir("cc") + " --chart-colors --false-color luminance --quiet").exit_code, 2);
}

TEST(Examples, FalseColorOfIlluminanceShowsTheBands) {
  StatusOr<Scene> sc = read_gltf(test::source_path("examples/spot_room/scene.gltf"));
  ASSERT_TRUE(sc.ok());
  ExportSettings st;
  st.false_color = FalseColorQuantity::Illuminance;
  st.false_color_table.lower = {0, 100, 1000};
  st.false_color_table.colors = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};
  InMemory m = bake(sc.value(), st);
  size_t n = 0, ok = 0;
  for_each_inner_texel(sc.value(), m, "floor", 0, [&](const TexelSample& ts) {
    double e = luminance_y(ts.e_front);
    if (std::fabs(e - 100) < 5 || std::fabs(e - 1000) < 20) return;  // right at a band edge
    glm::ivec3 want = e < 100 ? glm::ivec3(0, 0, 255) : e < 1000 ? glm::ivec3(0, 255, 0) : glm::ivec3(255, 0, 0);
    ++n;
    ok += atlas_px(m, ts) == want;
  });
  ASSERT_GT(n, 100000u);
  EXPECT_EQ(ok, n);
}

TEST(Examples, TextureLevelsNoChartCanReachAreNotKeptAndChangeNoTexel) {
  // The reader keeps a texture's mip chain only from the coarsest level that
  // still has --max-texels-per-metre (docs/ENGINE.md, "Images"): the atlases
  // must be the same bytes as with every level kept, and the memory smaller.
  EXPECT_EQ(first_reachable_level(512, 512, 1.0, 50.0), 3);  // 512 texels/m: levels of 256, 128, 64 per metre reach 50
  EXPECT_EQ(first_reachable_level(64, 64, 1.0, 50.0), 0);
  EXPECT_EQ(first_reachable_level(100, 100, 1.0, 50.0), 0);  // exactly 2x: the 1 % margin keeps level 0
  EXPECT_EQ(first_reachable_level(512, 512, 0.0, 50.0), 0);  // no uv area somewhere: every level
  size_t dropped_somewhere = 0;
  for (const char* ex : {"spot_room", "lit_panel"})
    for (double cap : {3.0, 8.0, 20.0}) {
      SCOPED_TRACE(std::string(ex) + " at " + std::to_string(cap) + " texels/m");
      ReadOptions all, reachable;
      reachable.max_texels_per_metre = cap;
      StatusOr<Scene> a = read_gltf(test::source_path(std::string("examples/") + ex + "/scene.gltf"), all);
      StatusOr<Scene> b = read_gltf(test::source_path(std::string("examples/") + ex + "/scene.gltf"), reachable);
      ASSERT_TRUE(a.ok() && b.ok());
      size_t texels_all = 0, texels_kept = 0;
      for (size_t t = 0; t < a.value().textures.size(); ++t) {
        const Texture& ta = a.value().textures[t];
        const Texture& tb = b.value().textures[t];
        EXPECT_EQ(tb.width(), ta.width());  // the source size stays what the density rule sees
        EXPECT_EQ(tb.levels.back().texels, ta.levels.back().texels);
        for (const TextureLevel& l : ta.levels) texels_all += l.texels.size();
        for (const TextureLevel& l : tb.levels) texels_kept += l.texels.size();
        dropped_somewhere += tb.first_level > 0;
      }
      ExportSettings st;
      st.density.max_texels_per_metre = cap;
      InMemory x = bake(a.value(), st), y = bake(b.value(), st);
      ASSERT_EQ(x.atlases.size(), y.atlases.size());
      for (size_t i = 0; i < x.atlases.size(); ++i) EXPECT_TRUE(x.atlases[i] == y.atlases[i]) << "atlas " << i;
      EXPECT_EQ(x.baked.stats.max_nits, y.baked.stats.max_nits);
      if (cap == 3.0) EXPECT_LT(texels_kept * 4, texels_all);
    }
  EXPECT_GT(dropped_somewhere, 0u) << "no texture lost a level: the test tests nothing";
}
