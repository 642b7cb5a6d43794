// The luminance formula against hand-computed values, for both sides and with
// textured color, ktd and SelfLum; and whole-chart bakes of known scenes.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <tuple>

#include "exporter/bake.h"
#include "exporter/density.h"
#include "exporter/gutter.h"
#include "exporter/pipeline.h"
#include "exporter/shading.h"
#include "exporter/texture.h"
#include "tests/test_util.h"

using namespace lumitex;

namespace {

Texture solid_texture(glm::vec4 v, int w = 2, int h = 2) {
  Texture t;
  t.name = "solid";
  TextureLevel lv;
  lv.width = w;
  lv.height = h;
  lv.texels.assign(size_t(w) * h, v);
  t.levels.push_back(lv);
  build_mips(t);
  return t;
}

Scene triangle_scene(Material m) {
  return test::one_primitive_scene({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2},
                                   {{100, 200, 300}, {400, 500, 600}, {700, 800, 900}}, m);
}

const float kPi = float(M_PI);

}  // namespace

TEST(Shading, FrontSideFormula) {
  Material m;
  m.color = {0.5f, 0.25f, 1.0f};
  m.kd = 0.8f; m.kd_from_ktd = false;
  m.ktd = 0.1f;
  m.self_lum_nits = {1, 2, 3};
  Scene s = triangle_scene(m);
  s.primitives[0].illuminance_back_lux = {{10, 20, 30}, {40, 50, 60}, {70, 80, 90}};
  TriangleShader sh(s, {0, 0}, 0, BakeQuantity::Luminance);
  // At the centroid: E+ = (400, 500, 600), E- = (40, 50, 60).
  glm::vec3 L = sh.eval(1.0 / 3, 1.0 / 3);
  for (int c = 0; c < 3; ++c) {
    float ep = 400 + 100 * c, em = 40 + 10 * c;
    float want = m.color[c] * (0.8f * ep + 0.1f * em) / kPi + m.self_lum_nits[c];
    EXPECT_NEAR(L[c], want, 1e-3f * want) << c;
  }
  // At vertex 2.
  glm::vec3 L2 = sh.eval(0, 1);
  EXPECT_NEAR(L2.r, 0.5f * (0.8f * 700 + 0.1f * 70) / kPi + 1, 1e-3);
}

TEST(Shading, BackSideSwapsTheSides) {
  Material m;
  m.color = glm::vec3(0.6f);
  m.ktd = 0.3f;
  m.kd = 0.7f;  // kd = 1 - ktd
  m.double_sided = true;
  Scene s = triangle_scene(m);
  s.primitives[0].illuminance_back_lux.assign(3, glm::vec3(50.0f));
  TriangleShader back(s, {0, 0}, 1, BakeQuantity::Luminance);
  glm::vec3 L = back.eval(0, 0);  // vertex 0: E+ = (100,200,300), E- = 50
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(L[c], 0.6f * (0.7f * 50 + 0.3f * (100 + 100 * c)) / kPi, 1e-3) << c;
  TriangleShader ill(s, {0, 0}, 1, BakeQuantity::Illuminance);
  EXPECT_FLOAT_EQ(ill.eval(0, 0).g, 50.0f);  // the illuminance on the side shown
}

TEST(Shading, TexturedColorKtdAndSelfLum) {
  Scene s = triangle_scene(Material());
  s.textures.push_back(solid_texture({0.5f, 0.25f, 0.125f, 1.0f}));  // colour
  s.textures.push_back(solid_texture({1, 1, 1, 0.5f}));               // ktd in alpha
  s.textures.push_back(solid_texture({2, 3, 4, 1}));                  // SelfLum
  Material& m = s.materials[0];
  m.color = glm::vec3(0.8f);
  m.color_texture = 0;
  m.ktd = 0.4f;
  m.ktd_texture = 1;        // ktd = 0.4 * 0.5 = 0.2, kd = 1 - 0.2
  m.self_lum_nits = glm::vec3(10.0f);
  m.self_lum_texture = 2;
  s.primitives[0].uv0 = {{0, 0}, {1, 0}, {0, 1}};
  s.primitives[0].illuminance_back_lux.assign(3, glm::vec3(1000.0f));
  TriangleShader sh(s, {0, 0}, 0, BakeQuantity::Luminance);
  EXPECT_FALSE(sh.linear());
  glm::vec3 L = sh.eval(0, 0);
  const float tex[3] = {0.5f, 0.25f, 0.125f}, self[3] = {20, 30, 40};
  for (int c = 0; c < 3; ++c) {
    float ep = 100 + 100 * c;
    float want = 0.8f * tex[c] * (0.8f * ep + 0.2f * 1000) / kPi + self[c];
    EXPECT_NEAR(L[c], want, 1e-3f * want) << c;
  }
}

TEST(Texture, BilinearAndWrapModes) {
  Texture t;
  TextureLevel lv;
  lv.width = 2; lv.height = 1;
  lv.texels = {glm::vec4(0.0f), glm::vec4(1.0f)};
  t.levels.push_back(lv);
  build_mips(t);
  // Texel centres at u = 0.25 and 0.75.
  EXPECT_NEAR(sample_texture(t, {0.25f, 0.5f}, 0).r, 0.0f, 1e-6);
  EXPECT_NEAR(sample_texture(t, {0.5f, 0.5f}, 0).r, 0.5f, 1e-6);
  t.wrap_s = Wrap::Repeat;
  EXPECT_NEAR(sample_texture(t, {1.0f, 0.5f}, 0).r, 0.5f, 1e-6);   // halfway from texel 1 back to texel 0
  EXPECT_NEAR(sample_texture(t, {1.25f, 0.5f}, 0).r, 0.0f, 1e-6);
  t.wrap_s = Wrap::ClampToEdge;
  EXPECT_NEAR(sample_texture(t, {1.0f, 0.5f}, 0).r, 1.0f, 1e-6);
  EXPECT_NEAR(sample_texture(t, {-3.0f, 0.5f}, 0).r, 0.0f, 1e-6);
  t.wrap_s = Wrap::MirroredRepeat;
  EXPECT_NEAR(sample_texture(t, {1.25f, 0.5f}, 0).r, 1.0f, 1e-6);  // mirrored: texel 1 again
  EXPECT_NEAR(sample_texture(t, {1.75f, 0.5f}, 0).r, 0.0f, 1e-6);
  // The top mip level is the mean.
  EXPECT_NEAR(sample_texture(t, {0.3f, 0.5f}, 10).r, 0.5f, 1e-6);
}

// A texture of w x h texels whose every sample differs, with its mip chain.
static Texture test_texture(int w, int h) {
  Texture t;
  TextureLevel lv;
  lv.width = w;
  lv.height = h;
  for (int i = 0; i < lv.width * lv.height; ++i)
    lv.texels.push_back(glm::vec4(std::sin(i * 0.37f), std::cos(i * 0.11f), float(i % 7) * 0.3f, 1.0f / float(i + 1)));
  t.levels.push_back(lv);
  build_mips(t);
  return t;
}

// Texel i of n under a wrap mode, as glTF (OpenGL's sampler) defines it: the
// reference for the sampler's own wrapping, which skips divisions.
static int wrapped(int i, int n, Wrap w) {
  const int r = ((i % n) + n) % n, p = ((i % (2 * n)) + 2 * n) % (2 * n);
  return w == Wrap::Repeat ? r : w == Wrap::ClampToEdge ? std::clamp(i, 0, n - 1) : (p < n ? p : 2 * n - 1 - p);
}

// The pair of taps along an axis is each tap's own wrap, for every index a
// lookup can give (the copies next to the texture take no division).
TEST(Texture, WrapPairIsEachTapsWrap) {
  for (Wrap w : {Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat})
    for (int n : {1, 2, 5, 37})
      for (int i = -4 * n - 3; i <= 4 * n + 3; ++i) {
        int a = -1, b = -1;
        texture_detail::wrap_pair(i, n, w, &a, &b);
        ASSERT_EQ(texture_detail::wrap_index(i, n, w), wrapped(i, n, w)) << int(w) << " n " << n << " i " << i;
        ASSERT_EQ(a, wrapped(i, n, w)) << int(w) << " n " << n << " i " << i;
        ASSERT_EQ(b, wrapped(i + 1, n, w)) << int(w) << " n " << n << " i " << i;
      }
}

// A lookup is glm's arithmetic on each component: the blend of the two taps
// of each row by tx, of the rows by ty, of the two levels by the lod's
// fraction, in that order, bit for bit.
// Each wrap mode, uvs from -1.3 to 2.7, at one level and between two.
TEST(Texture, LookupIsGlmsArithmeticPerComponent) {
  Texture t = test_texture(13, 7);
  auto level = [](const TextureLevel& l, glm::vec2 uv, Wrap w) {
    const float x = uv.x * float(l.width) - 0.5f, y = uv.y * float(l.height) - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float tx = x - float(x0), ty = y - float(y0);
    auto at = [&](int i, int j) { return l.texels[size_t(wrapped(j, l.height, w)) * l.width + size_t(wrapped(i, l.width, w))]; };
    const glm::vec4 top = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * tx;
    const glm::vec4 bottom = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * tx;
    return top + (bottom - top) * ty;
  };
  uint64_t rng = 7;
  auto next = [&rng] { rng = rng * 6364136223846793005ull + 1442695040888963407ull; return float(rng >> 40) / float(1 << 24); };
  for (Wrap w : {Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat}) {
    t.wrap_s = t.wrap_t = w;
    for (int k = 0; k < 4000; ++k) {
      const glm::vec2 uv(4.0f * next() - 1.3f, 4.0f * next() - 1.3f);
      const glm::vec4 one = sample_level(t.levels[0], w, w, uv), want_one = level(t.levels[0], uv, w);
      ASSERT_EQ(std::memcmp(&one, &want_one, sizeof one), 0) << int(w) << ": " << uv.x << ", " << uv.y;
      const glm::vec4 at0 = sample_texture(t, uv, 0.0f);  // one level
      ASSERT_EQ(std::memcmp(&at0, &want_one, sizeof at0), 0) << int(w) << ": " << uv.x << ", " << uv.y;
      const float lod = 0.25f + 0.5f * next();  // between levels 0 and 1
      const glm::vec4 a = level(t.levels[0], uv, w), b = level(t.levels[1], uv, w);
      const glm::vec4 want = a + (b - a) * lod, got = sample_texture(t, uv, lod);
      ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << int(w) << ": " << uv.x << ", " << uv.y << " lod " << lod;
    }
  }
}

// The bake's span path: a span's uvs stepped as the bake steps them, in runs
// that inside_run gives (then read without a wrap, in the copy it names) and
// texels between them read with the wrap, sample the same floats as with the
// wrap everywhere (and so do a run's groups of four through lanes_in4), for
// each wrap mode, one level or two, uvs from -0.6 to 3.
// A run never leaves one copy of the texture; every texel whose taps lie a
// hundredth of a texel inside one copy in each level it reads is in a run, in the copies at
// u or v >= 1 too where the texture repeats, and never there where it does not.
TEST(Texture, RunsInsideOneCopyReadTheWrappedTaps) {
  Texture t = test_texture(45, 40);
  for (Wrap w : {Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat})
    for (float lod : {0.0f, 0.4f, 1.7f}) {
      SCOPED_TRACE(std::to_string(int(w)) + " lod " + std::to_string(lod));
      t.wrap_s = t.wrap_t = w;
      const TextureSampler s(t, lod);
      // The levels it reads: lod's and, between two, the next.
      std::vector<const TextureLevel*> read = {&t.levels[size_t(lod)]};
      if (lod != float(int(lod))) read.push_back(&t.levels[size_t(lod) + 1]);
      auto deep = [&](glm::vec2 uv) {
        if (!(uv.x >= 0 && uv.y >= 0)) return false;
        const int kx = int(uv.x), ky = int(uv.y);
        if ((kx && w != Wrap::Repeat) || (ky && w != Wrap::Repeat)) return false;
        for (const TextureLevel* l : read) {
          const float x = uv.x * float(l->width) - 0.5f, y = uv.y * float(l->height) - 0.5f;
          if (!(x >= float(kx * l->width) + 0.01f && x <= float((kx + 1) * l->width - 1) - 0.01f &&
                y >= float(ky * l->height) + 0.01f && y <= float((ky + 1) * l->height - 1) - 0.01f))
            return false;
        }
        return true;
      };
      TextureSampler::Tile tile;
      const int first = s.inside_run({0.5f, 0.5f}, {0.07f, 0.0f}, 11, &tile);  // to u = 1.2
      EXPECT_TRUE(first >= 5 && first <= 7) << first;                           // the run stops before u = 1
      EXPECT_EQ(s.inside_run({0.5f, 0.5f}, {0.0f, 0.0f}, 1 << 26, &tile), 0);  // no margin is left for so many steps
      EXPECT_EQ(s.inside_run({-0.2f, 0.5f}, {0.01f, 0.0f}, 5, &tile), 0);      // below 0
      EXPECT_EQ(s.inside_run({1.3f, 0.5f}, {0.01f, 0.0f}, 5, &tile), w == Wrap::Repeat ? 5 : 0);
      uint64_t deep_texels = 0, in_copies = 0;
      for (int k = 0; k < 300; ++k) {
        glm::vec2 uv(-0.6f + 3.6f * float(k % 17) / 17.0f, -0.5f + 3.5f * float(k % 13) / 13.0f);
        const glm::vec2 step(0.0131f * float(k % 5) - 0.02f, 0.0071f * float(k % 3) - 0.004f);
        const int n = 20 + k % 60;
        for (int i = 0; i < n;) {
          const int run = s.inside_run(uv, step, n - i, &tile);
          ASSERT_LE(run, n - i);
          if (run == 0) {
            ASSERT_FALSE(deep(uv)) << "uv " << uv.x << ", " << uv.y;
            ++i, uv += step;
            continue;
          }
          const int kx = int(uv.x), ky = int(uv.y);
          if (kx || ky) in_copies += run;
          // The bake's four at a time: lanes_in4 over each group of four uvs
          // of the run gives lanes()'s floats too.
          glm::vec2 at = uv;
          for (int g = 0; g + 4 <= run; g += 4) {
            float us[4], vs[4];
            for (int k = 0; k < 4; ++k, at += step) us[k] = at.x, vs[k] = at.y;
            TextureSampler::Lanes four[4];
            s.lanes_in4(us, vs, tile, four);
            for (int k = 0; k < 4; ++k) {
              const TextureSampler::Lanes a = s.lanes({us[k], vs[k]});
              ASSERT_EQ(std::memcmp(&a, &four[k], sizeof a), 0) << "uv " << us[k] << ", " << vs[k];
            }
          }
          for (const int stop = i + run; i < stop; ++i, uv += step) {
            ASSERT_EQ(int(uv.x), kx);  // one copy throughout
            ASSERT_EQ(int(uv.y), ky);
            deep_texels += deep(uv);
            const TextureSampler::Lanes a = s.lanes(uv), b = s.lanes_in(uv, tile);
            ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "uv " << uv.x << ", " << uv.y;
          }
        }
      }
      EXPECT_GT(deep_texels, 300u);
      if (w == Wrap::Repeat) EXPECT_GT(in_copies, 300u);
      else EXPECT_EQ(in_copies, 0u);
    }
}

TEST(Bake, ChartTexelsMatchTheInterpolatedFormula) {
  // A 2 m x 1 m rectangle whose illuminance ramps along x; 10 texels per metre.
  Scene s = test::one_primitive_scene({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3},
                                      {{0, 0, 0}, {2000, 1000, 500}, {2000, 1000, 500}, {0, 0, 0}});
  s.materials[0].color = glm::vec3(0.5f);
  Surface surf = collect_surface(s);
  ChartStats cs;
  std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), &cs);
  ASSERT_EQ(charts.size(), 1u);
  Chart& c = charts[0];
  c.texels_per_metre = 10;
  chart_size_px(c, 10, &c.width_px, &c.height_px);
  c.gutter = 2;
  ChartTexels tx;
  bake_chart_values(s, surf, c, BakeQuantity::Luminance, &tx);
  EXPECT_EQ(tx.owned, 200u);  // 20 x 10 centres inside
  // The ring one texel around (22 x 12 - 200): a viewer's bilinear footprint of
  // the rectangle's border reaches it, so it holds the border's values.
  EXPECT_EQ(tx.edge, 64u);
  // Along the ramp, the value at a texel centre is linear in x (the projection
  // may flip the axis, so test the set of row values instead of their order).
  std::vector<float> row;
  int y = 2 + 5;
  for (int x = 0; x < tx.width; ++x)
    if (tx.state[y * tx.width + x] == kOwned) row.push_back(tx.value[y * tx.width + x].r);
  ASSERT_EQ(row.size(), 20u);
  std::sort(row.begin(), row.end());
  for (int i = 0; i < 20; ++i) {
    float xm = (i + 0.5f) / 10.0f;  // metres along the ramp
    EXPECT_NEAR(row[i], 0.5f * 1000.0f * xm / kPi, 0.05f) << i;
  }
}

TEST(Bake, ReusedChartTexelsGiveTheSameAtlasAsFreshOnes) {
  // The pipeline reuses one ChartTexels per thread without clearing the values:
  // what an earlier, larger and brighter chart left in the empty texels must
  // not reach the atlas, the gutter included.
  auto chart_of = [](Scene& s) {
    Surface surf = collect_surface(s);
    std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), nullptr);
    Chart c = charts.at(0);
    c.texels_per_metre = 10;
    chart_size_px(c, 10, &c.width_px, &c.height_px);
    c.gutter = 2;
    return std::make_pair(surf, c);
  };
  Scene ramp = test::one_primitive_scene({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3},
                                         {{0, 0, 0}, {2000, 1000, 500}, {2000, 1000, 500}, {0, 0, 0}});
  // A larger square: its bright texels lie where the ramp's rectangle has empty ones.
  Scene bright = test::one_primitive_scene({{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}}, {0, 1, 2, 0, 2, 3},
                                           {{1e6, 1e6, 1e6}, {1e6, 1e6, 1e6}, {1e6, 1e6, 1e6}, {1e6, 1e6, 1e6}});
  auto [ramp_surf, ramp_c] = chart_of(ramp);
  auto [bright_surf, bright_c] = chart_of(bright);
  auto atlas_of = [&](const ChartTexels& tx) {
    DisplayMapping m;
    SceneStats st;
    st.log_average_nits = 100.0;
    st.max_nits = 1000.0;
    m.tone = make_tone_mapper(ToneMapSettings(), st);
    const int size = 64;
    std::vector<uint8_t> atlas(size_t(size) * size * 3, 0);
    Chart at = ramp_c;
    at.x = at.y = 0;
    map_chart_to_atlas(tx, at, m, atlas.data(), size);
    return atlas;
  };
  ChartTexels fresh, reused;
  bake_chart_values(ramp, ramp_surf, ramp_c, BakeQuantity::Luminance, &fresh);
  bake_chart_values(bright, bright_surf, bright_c, BakeQuantity::Luminance, &reused);
  ASSERT_GT(reused.value.size(), fresh.value.size());
  bake_chart_values(ramp, ramp_surf, ramp_c, BakeQuantity::Luminance, &reused);
  ASSERT_EQ(reused.state, fresh.state);
  size_t empty_with_stale = 0;
  for (size_t i = 0; i < fresh.state.size(); ++i) {
    if (fresh.state[i] != kEmpty) EXPECT_EQ(reused.value[i], fresh.value[i]) << i;
    else if (reused.value[i].r > 1e4f) ++empty_with_stale;
  }
  EXPECT_GT(empty_with_stale, 0u) << "the test must leave bright values in empty texels";
  EXPECT_EQ(atlas_of(reused), atlas_of(fresh));
}

TEST(Bake, ALargeChartIsCountedBeforeItsBuffersGoBack) {
  // A 1 m square at 700 texels per metre: 490,000 texels, more than a thread
  // keeps between charts, so the pipeline hands its buffers back; the report
  // must still count them.
  Scene s = test::one_primitive_scene({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3},
                                      {{100, 100, 100}, {900, 900, 900}, {900, 900, 900}, {100, 100, 100}});
  ExportSettings st;
  st.density.min_texels_per_metre = st.density.max_texels_per_metre = 700.0;
  StatusOr<BakedScene> b = bake_scene(s, st, nullptr);
  ASSERT_TRUE(b.ok()) << b.status().message();
  uint64_t owned = 0, edge = 0;
  for (const Chart& c : b.value().charts) {
    ChartTexels tx;
    bake_chart_values(s, b.value().surface, c, BakeQuantity::Luminance, &tx);
    owned += tx.owned;
    edge += tx.edge;
  }
  ASSERT_GT(owned, uint64_t(1) << 18) << "the chart must be larger than the buffers a thread keeps";
  EXPECT_EQ(b.value().report.texels_owned, owned);
  EXPECT_EQ(b.value().report.texels_edge, edge);
}

// The scene's charts at one density, each with a gutter of 2 texels.
static std::vector<Chart> charts_at(const Scene& s, const Surface& surf, double density) {
  std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), nullptr);
  for (Chart& c : charts) {
    c.texels_per_metre = density;
    chart_size_px(c, density, &c.width_px, &c.height_px);
    c.gutter = 2;
  }
  return charts;
}

// The counts a bake reports are the texels left in each state: owned and
// edge are counted as the ring is marked, before the edge texels' values are
// set. fan_scene at three densities, so rows start and end mid-texel.
// A disk of 48 thin triangles (a fan, rim at radius 1-1.6 m) and a sliver off
// its rim, lit unevenly (one vertex below zero, so some values round below
// zero and are clamped); uv0 runs from -0.7 to 2.3 across it, so taps wrap.
static Scene fan_scene(Material m) {
  std::vector<glm::dvec3> pos = {{0, 0, 0}};
  std::vector<uint32_t> idx;
  std::vector<glm::vec3> lux = {{500, 500, 500}};
  const int n = 48;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n, r = 1.0 + 0.3 * (k % 3);
    pos.push_back({r * std::cos(a), r * std::sin(a), 0});
    lux.push_back(glm::vec3(100.0f + 20.0f * float(k), k == 5 ? -300.0f : 40.0f * float(k % 4), 700.0f));
    idx.insert(idx.end(), {0, uint32_t(1 + k), uint32_t(1 + (k + 1) % n)});
  }
  pos.push_back({2.5, 0.001, 0});
  lux.push_back(glm::vec3(900.0f));
  idx.insert(idx.end(), {1, uint32_t(pos.size() - 1), 2});
  Scene s = test::one_primitive_scene(pos, idx, lux, m);
  for (const glm::dvec3& p : pos) s.primitives[0].uv0.push_back(glm::vec2(0.8f + 0.9f * float(p.x), 0.8f - 0.9f * float(p.y)));
  return s;
}

TEST(Bake, CountsAreTheTexelsInEachState) {
  Scene s = fan_scene(Material());
  Surface surf = collect_surface(s);
  for (double density : {3.3, 17.0, 61.7}) {
    SCOPED_TRACE(density);
    const std::vector<Chart> charts = charts_at(s, surf, density);
    ASSERT_FALSE(charts.empty());
    uint64_t edge_total = 0;
    for (const Chart& c : charts) {
      ChartTexels tx;
      bake_chart_values(s, surf, c, BakeQuantity::Luminance, &tx);
      uint64_t owned = 0, edge = 0;
      for (uint8_t st : tx.state) {
        owned += st == kOwned;
        edge += st == kEdge;
      }
      EXPECT_EQ(tx.owned, owned);
      EXPECT_EQ(tx.edge, edge);
      EXPECT_GT(owned, 0u);
      edge_total += edge;
    }
    EXPECT_GT(edge_total, 0u);
  }
}

// Each edge texel holds the value at the nearest point of the chart's nearest
// triangle to its centre (ties to the smaller index): the bake's grid, its
// trying the last edge texel's triangle first and its passing over triangles
// by their boxes find what a search of every triangle finds. fan_scene (thin
// triangles, unevenly lit, so a wrong triangle shows) at three densities.
TEST(Bake, EdgeTexelsTakeTheNearestTrianglesValue) {
  Scene s = fan_scene(Material());
  Surface surf = collect_surface(s);
  size_t checked = 0;
  for (double density : {3.3, 17.0, 61.7}) {
    SCOPED_TRACE(density);
    for (const Chart& c : charts_at(s, surf, density)) {
      ChartTexels tx;
      bake_chart_values(s, surf, c, BakeQuantity::Luminance, &tx);
      const std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
      for (int y = 0; y < tx.height; ++y)
        for (int x = 0; x < tx.width; ++x) {
          if (tx.state[size_t(y) * tx.width + x] != kEdge) continue;
          const glm::dvec2 p(x + 0.5, y + 0.5);
          double best = 1e300, best_b1 = 0, best_b2 = 0;
          size_t best_t = fixed.size();
          for (size_t t = 0; t < fixed.size(); ++t) {
            glm::dvec2 q[3];
            for (int k = 0; k < 3; ++k) q[k] = glm::dvec2(double(fixed[t].x[k]), double(fixed[t].y[k])) / double(kSubpixel);
            const glm::dvec2 e1 = q[1] - q[0], e2 = q[2] - q[0], d = p - q[0];
            const double det = e1.x * e2.y - e1.y * e2.x;
            if (det == 0.0) continue;  // no area in the texel grid: not an edge texel's source
            double d2, b1, b2;
            const double u = (d.x * e2.y - d.y * e2.x) / det, v = (e1.x * d.y - e1.y * d.x) / det;
            if (u >= 0 && v >= 0 && u + v <= 1) {
              d2 = 0.0, b1 = u, b2 = v;
            } else {  // the nearest point of the three sides
              d2 = 1e300, b1 = b2 = 0;
              for (int k = 0; k < 3; ++k) {
                const glm::dvec2 a = q[k], e = q[(k + 1) % 3] - a;
                const double len2 = glm::dot(e, e);
                const double f = len2 > 0 ? std::clamp(glm::dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
                const glm::dvec2 r = p - (a + f * e);
                if (glm::dot(r, r) < d2) {
                  d2 = glm::dot(r, r);
                  double w[3] = {0, 0, 0};
                  w[k] = 1 - f;
                  w[(k + 1) % 3] = f;
                  b1 = w[1], b2 = w[2];
                }
              }
            }
            if (d2 < best - 1e-9) best = d2, best_t = t, best_b1 = b1, best_b2 = b2;
          }
          ASSERT_LT(best_t, fixed.size());
          TriangleShader shader(s, surf.triangles[c.triangles[best_t]], c.side, BakeQuantity::Luminance);
          const glm::vec3 want = glm::max(shader.eval(best_b1, best_b2), glm::vec3(0.0f));
          const glm::vec3 got = tx.value[size_t(y) * tx.width + x];
          for (int ch = 0; ch < 3; ++ch)
            ASSERT_NEAR(got[ch], want[ch], 1e-3f + 1e-4f * std::fabs(want[ch])) << "texel " << x << ", " << y << ", channel " << ch;
          ++checked;
        }
    }
  }
  EXPECT_GT(checked, 100u);
}

// The bake's span loops (the untextured one and the colour-texture one, in
// four float lanes) give the floats of glm's vec3 arithmetic stepped texel by
// texel as they were first written: every owned texel bit for bit, on
// fan_scene untextured and textured (taps wrapping and not, one mip level or
// two), with self-luminance and the clamp at zero.
TEST(Bake, SpanLoopsGiveGlmsFloats) {
  Material textured;
  textured.color_texture = 0;
  textured.self_lum_nits = glm::vec3(0.5f, 1.5f, 0.0f);
  for (Material m : {Material(), textured})
    for (double density : {17.0, 61.7}) {
      SCOPED_TRACE(density);
      Scene s = fan_scene(m);
      if (m.color_texture >= 0) s.textures.push_back(test_texture(37, 20));
      Surface surf = collect_surface(s);
      const std::vector<Chart> charts = charts_at(s, surf, density);
      ASSERT_FALSE(charts.empty());
      uint64_t compared = 0, clamped = 0;
      for (const Chart& c : charts) {
        ChartTexels tx;
        bake_chart_values(s, surf, c, BakeQuantity::Luminance, &tx);
        const int W = tx.width, H = tx.height;
        std::vector<glm::vec3> want(size_t(W) * H);
        std::vector<uint8_t> owned(size_t(W) * H, 0);
        const std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
        for (size_t t = 0; t < fixed.size(); ++t) {
          const FixedTriangle& f = fixed[t];
          if (doubled_area(f) == 0) continue;
          const SurfaceTriangle& st = surf.triangles[c.triangles[t]];
          TriangleShader sh(s, st, c.side, BakeQuantity::Luminance);
          ASSERT_EQ(sh.linear(), m.color_texture < 0);
          // The barycentric plane and the footprint, as the bake works them out.
          const double q = 1.0 / double(kSubpixel);
          const double x0 = f.x[0] * q, y0 = f.y[0] * q, x1 = f.x[1] * q, y1 = f.y[1] * q, x2 = f.x[2] * q, y2 = f.y[2] * q;
          const double D = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
          const double b1x = (y2 - y0) / D, b1y = -(x2 - x0) / D, b2x = -(y1 - y0) / D, b2y = (x1 - x0) / D;
          if (!sh.linear()) {
            const Primitive& pr = s.primitives[st.prim];
            glm::dvec2 ua(pr.uv0[pr.indices[3 * st.index + 1]] - pr.uv0[pr.indices[3 * st.index]]);
            glm::dvec2 ub(pr.uv0[pr.indices[3 * st.index + 2]] - pr.uv0[pr.indices[3 * st.index]]);
            const double uv_area2 = std::fabs(ua.x * ub.y - ua.y * ub.x);
            sh.set_footprint(std::fabs(double(doubled_area(f))) / double(kSubpixel * kSubpixel) / uv_area2);
          }
          auto plane = [&](auto v0, auto v1, auto v2) {
            const auto d1 = v1 - v0, d2 = v2 - v0;
            return std::array{v0, float(b1x) * d1 + float(b2x) * d2, float(b1y) * d1 + float(b2y) * d2};
          };
          const auto v = plane(sh.vertex_value(0), sh.vertex_value(1), sh.vertex_value(2));
          const auto uv = plane(sh.uv0(0), sh.uv0(1), sh.uv0(2));
          const auto a = plane(sh.color_factor(0), sh.color_factor(1), sh.color_factor(2));
          rasterize(f, W, H, [&](const RowSpans& r) {
            const float dx = float((r.own_begin + 0.5) - x0), dy = float(r.y + 0.5 - y0);
            glm::vec3 value = v[0] + dx * v[1] + dy * v[2], factor = a[0] + dx * a[1] + dy * a[2];
            glm::vec2 at = uv[0] + dx * uv[1] + dy * uv[2];
            for (int i = r.own_begin; i < r.own_end; ++i, value += v[1], at += uv[1], factor += a[1]) {
              const size_t k = size_t(r.y) * W + i;
              if (owned[k]) continue;
              owned[k] = 1;
              const glm::vec3 l = sh.linear() ? value : glm::vec3(sh.color_sampler()(at)) * factor + sh.self_luminance();
              want[k] = glm::max(l, glm::vec3(0.0f));
              clamped += l.x < 0 || l.y < 0 || l.z < 0;
            }
          });
        }
        for (size_t k = 0; k < owned.size(); ++k) {
          if (!owned[k]) continue;
          ASSERT_EQ(tx.state[k], kOwned) << k;
          ASSERT_EQ(std::memcmp(&tx.value[k], &want[k], sizeof(glm::vec3)), 0)
              << k << ": " << tx.value[k].x << " " << tx.value[k].y << " " << tx.value[k].z << " against " << want[k].x
              << " " << want[k].y << " " << want[k].z;
          ++compared;
        }
      }
      EXPECT_GT(compared, 1000u);
      EXPECT_GT(clamped, 0u);
    }
}

TEST(Bake, IsolatedSubTexelTriangleStillGetsItsTexel) {
  // One tiny triangle: its only texel's centre is outside it, so the texel takes
  // the nearest point of the triangle.
  Scene s = test::one_primitive_scene({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}}, {0, 1, 2},
                                      {{300, 300, 300}, {300, 300, 300}, {300, 300, 300}});
  Surface surf = collect_surface(s);
  std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), nullptr);
  Chart& c = charts[0];
  c.texels_per_metre = 10;  // 0.1 texel across
  chart_size_px(c, 10, &c.width_px, &c.height_px);
  c.gutter = 1;
  ChartTexels tx;
  bake_chart_values(s, surf, c, BakeQuantity::Luminance, &tx);
  EXPECT_EQ(tx.owned + tx.edge, 1u);
  for (size_t i = 0; i < tx.state.size(); ++i)
    if (tx.state[i] != kEmpty) EXPECT_NEAR(tx.value[i].g, 300.0f / kPi, 1e-3);
}

TEST(Gutter, FilledFromTheNearestBakedTexelOfTheChart) {
  // A 6 x 4 rectangle at (2, 1) in a 10 x 6 atlas; two baked texels.
  const int W = 10, w = 6, h = 4, x0 = 2, y0 = 1;
  std::vector<uint8_t> atlas(W * 6 * 3, 7);  // 7: background, must stay outside the rectangle
  std::vector<uint8_t> filled(w * h, 0);
  auto px = [&](int x, int y) { return &atlas[(size_t(y) * W + x) * 3]; };
  filled[0 * w + 0] = 1; px(x0 + 0, y0 + 0)[0] = 100;
  filled[3 * w + 5] = 1; px(x0 + 5, y0 + 3)[0] = 200;
  fill_gutter(atlas.data(), W, x0, y0, w, h, filled);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int d_a = x * x + y * y, d_b = (x - 5) * (x - 5) + (y - 3) * (y - 3);
      uint8_t want = d_a <= d_b ? 100 : 200;  // ties go to the seed in the smaller column
      EXPECT_EQ(px(x0 + x, y0 + y)[0], want) << x << "," << y;
    }
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < W; ++x)
      if (x < x0 || x >= x0 + w || y < y0 || y >= y0 + h) EXPECT_EQ(px(x, y)[0], 7) << "outside the rectangle";
}

TEST(Gutter, ARectangleAllBakedOrNoneBakedIsLeftAsItIs) {
  // Nothing to fill, or nothing to fill from (then no seed exists and the
  // rectangle keeps whatever it holds); an empty rectangle touches nothing.
  const int W = 9, H = 7, x0 = 1, y0 = 2, w = 6, h = 4;
  std::vector<uint8_t> atlas(size_t(W) * H * 3);
  for (size_t i = 0; i < atlas.size(); ++i) atlas[i] = uint8_t(i * 37 + 11);
  const std::vector<uint8_t> before = atlas;
  fill_gutter(atlas.data(), W, x0, y0, w, h, std::vector<uint8_t>(size_t(w) * h, 0));
  EXPECT_EQ(atlas, before) << "no baked texel";
  fill_gutter(atlas.data(), W, x0, y0, w, h, std::vector<uint8_t>(size_t(w) * h, 1));
  EXPECT_EQ(atlas, before) << "every texel baked";
  fill_gutter(atlas.data(), W, x0, y0, 0, h, std::vector<uint8_t>());
  fill_gutter(atlas.data(), W, x0, y0, w, 0, std::vector<uint8_t>());
  EXPECT_EQ(atlas, before) << "an empty rectangle";
  // One baked texel in the last row's last column: every other texel takes it.
  std::vector<uint8_t> one(size_t(w) * h, 0);
  one.back() = 1;
  fill_gutter(atlas.data(), W, x0, y0, w, h, one);
  const uint8_t* seed = &before[(size_t(y0 + h - 1) * W + x0 + w - 1) * 3];
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = (size_t(y) * W + x) * 3;
      const bool inside = x >= x0 && x < x0 + w && y >= y0 && y < y0 + h;
      for (int k = 0; k < 3; ++k) EXPECT_EQ(atlas[i + k], inside ? seed[k] : before[i + k]) << x << "," << y;
    }
}

TEST(Gutter, EveryTexelTakesTheExactNearestSeedOnHardMasks) {
  // Against a brute-force search over all seeds, with the documented tie rule
  // (smaller distance, then smaller column, then smaller row). Each seed gets a
  // distinct colour (its index in 3 bytes), so a wrong choice shows even between
  // seeds at the same distance. The masks are the shapes a two-pass chamfer gets
  // wrong or that stress the envelope: one seed, two far seeds with long tied
  // bisectors, a ring, a thin diagonal, a checkerboard, sparse random points,
  // single rows and columns.
  struct Case { const char* name; int w, h; std::function<bool(int, int)> seed; };
  uint64_t rng = 12345;
  auto next = [&rng] { rng = rng * 6364136223846793005ull + 1442695040888963407ull; return uint32_t(rng >> 33); };
  std::vector<uint8_t> sparse(97 * 61);
  for (auto& v : sparse) v = next() % 97 == 0;
  const std::vector<Case> cases = {
      {"one seed", 40, 30, [](int x, int y) { return x == 17 && y == 9; }},
      {"two corners", 33, 33, [](int x, int y) { return (x == 0 && y == 0) || (x == 32 && y == 32); }},
      {"symmetric pair", 31, 20, [](int x, int y) { return y == 10 && (x == 5 || x == 25); }},
      {"ring", 50, 50, [](int x, int y) { int d = (x - 25) * (x - 25) + (y - 25) * (y - 25); return d >= 100 && d <= 130; }},
      {"thin diagonal", 64, 23, [](int x, int y) { return x == 3 * y; }},
      {"checkerboard", 9, 7, [](int x, int y) { return (x + y) % 2 == 0; }},
      {"sparse", 97, 61, [&sparse](int x, int y) { return sparse[size_t(y) * 97 + x] != 0; }},
      {"one row", 70, 1, [](int x, int) { return x == 50; }},
      {"one column", 1, 70, [](int, int y) { return y == 13 || y == 40; }},
      {"frame interior", 24, 18, [](int x, int y) { return x >= 4 && x < 20 && y >= 3 && y < 15 && x + y != 20; }},
  };
  for (const Case& c : cases) {
    const int W = c.w + 3, H = c.h + 2, x0 = 2, y0 = 1;
    std::vector<uint8_t> atlas(size_t(W) * H * 3, 7), filled(size_t(c.w) * c.h, 0);
    std::vector<std::pair<int, int>> seeds;  // (x, y) in raster order
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x)
        if (c.seed(x, y)) {
          filled[size_t(y) * c.w + x] = 1;
          const uint32_t id = uint32_t(seeds.size()) + 1;
          uint8_t* p = &atlas[(size_t(y0 + y) * W + x0 + x) * 3];
          p[0] = uint8_t(id), p[1] = uint8_t(id >> 8), p[2] = uint8_t(id >> 16);
          seeds.push_back({x, y});
        }
    ASSERT_FALSE(seeds.empty()) << c.name;
    fill_gutter(atlas.data(), W, x0, y0, c.w, c.h, filled);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        size_t best = 0;
        auto key = [&](size_t i) {
          const int dx = x - seeds[i].first, dy = y - seeds[i].second;
          return std::make_tuple(dx * dx + dy * dy, seeds[i].first, seeds[i].second);
        };
        for (size_t i = 1; i < seeds.size(); ++i)
          if (key(i) < key(best)) best = i;
        const uint8_t* p = &atlas[(size_t(y0 + y) * W + x0 + x) * 3];
        const uint32_t got = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16;
        ASSERT_EQ(got, best + 1) << c.name << " at " << x << "," << y << ": want seed " << seeds[best].first << ","
                                 << seeds[best].second;
      }
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (x < x0 || x >= x0 + c.w || y < y0 || y >= y0 + c.h) ASSERT_EQ(atlas[(size_t(y) * W + x) * 3], 7) << c.name;
  }
}

// bake_scene_freeing_textures frees each source texture once its last chart is
// baked and gives what bake_scene gives: the same atlases, byte for byte, and
// the same report, on two threads. 24 quads in 3 rows spread over several small
// atlases, each texture shared by quads far apart (so it is still needed after
// its first chart), one double-sided (its back side's charts sample it too),
// ktd and SelfLum textures, and one texture no material uses.
TEST(Bake, FreeingTexturesAsChartsAreBakedGivesTheSameAtlases) {
  Scene s;
  s.source = "test";
  s.nodes.push_back(Node{"n"});
  const int kTextures = 5;
  for (int t = 0; t < kTextures; ++t) s.textures.push_back(test_texture(17 + 6 * t, 11 + 4 * t));
  for (int m = 0; m < 4; ++m) {
    Material mat;
    mat.color_texture = m % 3;
    if (m == 1) mat.ktd_texture = 3, mat.ktd = 0.5f, mat.kd = 0.5f, mat.double_sided = true;
    if (m == 2) mat.self_lum_texture = 0, mat.self_lum_nits = glm::vec3(2.0f);
    s.materials.push_back(mat);
  }  // texture 4: no material
  for (int q = 0; q < 24; ++q) {
    const double x = 1.5 * (q % 8), y = 1.5 * (q / 8);
    Primitive p;
    p.mesh_name = "m" + std::to_string(q);
    p.mesh = q; p.primitive = 0; p.node = 0; p.material = q % 4;
    p.positions_m = {{x, y, 0}, {x + 1, y, 0}, {x + 1, y + 1, 0}, {x, y + 1, 0}};
    p.indices = {0, 1, 2, 0, 2, 3};
    p.uv0 = {{0, 0}, {1.3f, 0}, {1.3f, 1.1f}, {0, 1.1f}};
    p.illuminance_front_lux = {{100, 200, 300}, {900, 400, 100}, {50, 60, 70}, {700, 700, 700}};
    p.illuminance_back_lux = {{10, 20, 30}, {40, 50, 60}, {70, 80, 90}, {15, 25, 35}};
    s.primitives.push_back(p);
  }
  ExportSettings st;
  st.threads = 2;
  st.pack.atlas_size = 128;
  st.density.min_texels_per_metre = st.density.max_texels_per_metre = 40.0;
  auto run = [&](bool freeing, Scene& scene, std::map<int, std::vector<uint8_t>>* atlases) {
    std::mutex m;
    AtlasSink sink = [&](const AtlasImage& img) {
      std::lock_guard<std::mutex> l(m);
      (*atlases)[img.index].assign(img.rgb, img.rgb + size_t(img.size) * img.size * 3);
      return Status();
    };
    return freeing ? bake_scene_freeing_textures(scene, st, sink) : bake_scene(scene, st, sink);
  };
  Scene kept = s, freed = s;
  std::map<int, std::vector<uint8_t>> want, got;
  StatusOr<BakedScene> a = run(false, kept, &want), b = run(true, freed, &got);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_GE(want.size(), 3u) << "the charts must spread over several atlases";
  EXPECT_EQ(got, want);
  EXPECT_EQ(b.value().report.texels_owned, a.value().report.texels_owned);
  EXPECT_EQ(b.value().report.texels_edge, a.value().report.texels_edge);
  EXPECT_EQ(b.value().report.output_triangles, a.value().report.output_triangles);
  for (int t = 0; t < kTextures; ++t) {
    SCOPED_TRACE(t);
    EXPECT_FALSE(kept.textures[t].levels.empty());
    EXPECT_TRUE(freed.textures[t].levels.empty());
    EXPECT_EQ(freed.textures[t].width(), s.textures[t].width());
    EXPECT_EQ(freed.textures[t].height(), s.textures[t].height());
  }
}
