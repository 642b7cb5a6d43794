// Numerical stability on hard cases: each builds a small scene, exports it
// through the CLI and measures every output against the exact value with
// `lumitex measure` (read back from the files: glTF after Draco decoding, VRML
// as parsed). Outputs must be finite, within range and within the stated error.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/image_io.h"
#include "test_util.h"

using namespace lumitex;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Tri {
  std::vector<float> pos, front, uv;  // 3 per vertex (uv: 2)
  std::vector<uint32_t> idx;
  void vertex(double x, double y, double z, float e, float u = 0, float v = 0) {
    pos.insert(pos.end(), {float(x), float(y), float(z)});
    front.insert(front.end(), {e, e, e});
    uv.insert(uv.end(), {u, v});
  }
};

int add_mesh(test::GltfDoc& d, const std::string& name, const Tri& t, int material, bool with_uv = true,
             json node_extra = json::object()) {
  json attrs = {{"POSITION", d.floats(t.pos, "VEC3")}, {"_ILLUMINANCE_FRONT", d.floats(t.front, "VEC3")}};
  if (with_uv) attrs["TEXCOORD_0"] = d.floats(t.uv, "VEC2");
  json prim = {{"attributes", attrs}, {"mode", 4}, {"indices", d.indices(t.idx)}};
  if (material >= 0) prim["material"] = material;
  d.j["meshes"].push_back({{"name", name}, {"primitives", {prim}}});
  int m = int(d.j["meshes"].size()) - 1;
  d.node(name, m, node_extra);
  return m;
}

// A texture (PNG embedded through a buffer view) with a sampler; returns the texture index.
int add_texture(test::GltfDoc& d, int w, int h, const std::vector<uint8_t>& rgb, int wrap_s = 10497, int wrap_t = 10497) {
  StatusOr<std::vector<uint8_t>> png = encode_png_rgb(w, h, rgb.data());
  EXPECT_TRUE(png.ok());
  int bv = d.view(png.value().data(), png.value().size());
  if (!d.j.contains("images")) { d.j["images"] = json::array(); d.j["textures"] = json::array(); d.j["samplers"] = json::array(); }
  d.j["images"].push_back({{"bufferView", bv}, {"mimeType", "image/png"}});
  d.j["samplers"].push_back({{"wrapS", wrap_s}, {"wrapT", wrap_t}, {"magFilter", 9729}, {"minFilter", 9987}});
  d.j["textures"].push_back({{"source", int(d.j["images"].size()) - 1}, {"sampler", int(d.j["samplers"].size()) - 1}});
  return int(d.j["textures"].size()) - 1;
}

// A 1 x 1 m quad at z = 0 in (x0, y0), illuminance linear in x from e0 to e1.
void quad(Tri& t, double x0, double y0, double size, float e0, float e1, double z = 0.0) {
  uint32_t b = uint32_t(t.pos.size() / 3);
  t.vertex(x0, y0, z, e0, 0, 1);
  t.vertex(x0 + size, y0, z, e1, 1, 1);
  t.vertex(x0 + size, y0 + size, z, e1, 1, 0);
  t.vertex(x0, y0 + size, z, e0, 0, 0);
  t.idx.insert(t.idx.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
}

struct Result {
  json report, measure;
  std::string out;
};

// Exports the document and measures its outputs.
Result run(test::GltfDoc& d, const std::string& name, const std::string& extra = "", size_t samples = 40000) {
  Result r;
  std::string dir = test::temp_dir("hard_" + name);
  std::string in = d.save(dir + "/in.gltf");
  r.out = dir + "/out";
  test::RunResult ex = test::run_cli("export " + in + " -o " + r.out + " --quiet " + extra);
  EXPECT_EQ(ex.exit_code, 0) << name << ": " << ex.err;
  if (ex.exit_code != 0) return r;
  std::ifstream(r.out + "/in.report.json") >> r.report;
  test::RunResult m = test::run_cli("measure " + in + " " + r.out + " --quiet --samples " + std::to_string(samples) +
                                    " --json " + dir + "/measure.json");
  EXPECT_EQ(m.exit_code, 0) << name << ": " << m.err;
  std::ifstream(dir + "/measure.json") >> r.measure;
  return r;
}

// Both outputs: every sample found its triangle, finite errors within bounds
// (8-bit display levels: mean, 99th percentile, maximum).
void expect_within(const Result& r, double mean, double p99, double max, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(r.measure.contains("outputs"));
  for (const char* o : {"gltf", "vrml"}) {
    SCOPED_TRACE(o);
    const json& e = r.measure["outputs"][o];
    EXPECT_EQ(e["unmatched_points"].get<int>(), 0);
    EXPECT_GT(e["all"]["points"].get<int>(), 0);
    double m = e["all"]["mean"].get<double>(), q = e["all"]["p99"].get<double>(), x = e["all"]["max"].get<double>();
    EXPECT_TRUE(std::isfinite(m) && std::isfinite(q) && std::isfinite(x));
    EXPECT_LE(m, mean);
    EXPECT_LE(q, p99);
    EXPECT_LE(x, max);
  }
}

// Every atlas pixel (they are 8-bit by construction: check what is there).
std::vector<RgbImage> atlases(const Result& r) {
  std::vector<RgbImage> v;
  for (const json& a : r.report["atlases"]["images"]) {
    StatusOr<RgbImage> img = read_image_rgb8(r.out + "/" + a["file"].get<std::string>());
    EXPECT_TRUE(img.ok());
    if (img.ok()) v.push_back(img.take());
  }
  return v;
}

json white() { return {{"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}}, {"metallicFactor", 0.0}}}}; }

}  // namespace

TEST(HardCases, SliverTrianglesOfAspectRatioAMillion) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  quad(t, 0, 0, 1, 100, 1000);
  // 1000 m long, 1 mm wide, in a scene 1000 m across: the writers' default
  // quantisation (extent / 2^17 = 7.6 mm) would collapse it, so they quantise to
  // an eighth of its altitude instead.
  uint32_t b = uint32_t(t.pos.size() / 3);
  t.vertex(2, 0, 0, 200);
  t.vertex(1002, 0, 0, 2000);
  t.vertex(2, 0.001, 0, 200);
  t.idx.insert(t.idx.end(), {b, b + 1, b + 2});
  add_mesh(d, "slivers", t, m, false);
  Result r = run(d, "sliver");
  EXPECT_LE(r.report["outputs"]["gltf"]["quantization"]["position_tolerance_m"].get<double>(), 0.001 / 8 * 1.0001);
  expect_within(r, 1.0, 6.0, 12.0, "sliver");
}

TEST(HardCases, TrianglesSmallerThanATexel) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  // A 1 cm square of 50 x 50 quads, 0.2 mm each, under 1 mm texels; the
  // illuminance rises linearly from 100 to 200 lux, which 10 texels hold
  // within the detail tolerance.
  const int n = 50;
  const double s = 0.01 / n;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) quad(t, x * s, y * s, s, float(100 + 10000 * x * s), float(100 + 10000 * (x + 1) * s));
  add_mesh(d, "tiny", t, m, false);
  Result r = run(d, "subtexel");
  EXPECT_EQ(r.report["simplification"]["triangles_in"].get<int>(), 2 * n * n) << "every triangle baked";
  EXPECT_EQ(r.report["output_triangles"].get<int>(), 2) << "one flat square, written as two triangles";
  expect_within(r, 1.0, 6.0, 12.0, "sub-texel triangles");
}

TEST(HardCases, TrianglesDegenerateInSpaceOrInUv) {
  test::GltfDoc d;
  std::vector<uint8_t> ramp(16 * 16 * 3);
  for (int i = 0; i < 256; ++i) ramp[3 * i] = ramp[3 * i + 1] = ramp[3 * i + 2] = uint8_t(64 + 8 * (i % 16));
  int tex = add_texture(d, 16, 16, ramp, 33071, 33071);
  int m = d.material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", tex}}}, {"metallicFactor", 0.0}}}});
  Tri t;
  quad(t, 0, 0, 1, 300, 600);
  uint32_t b = uint32_t(t.pos.size() / 3);
  // Zero area: three collinear points.
  t.vertex(0, 2, 0, 300); t.vertex(0.5, 2, 0, 300); t.vertex(1, 2, 0, 300);
  // Zero uv area: a real triangle whose three uvs coincide.
  t.vertex(2, 0, 0, 400, 0.5f, 0.5f); t.vertex(3, 0, 0, 400, 0.5f, 0.5f); t.vertex(2, 1, 0, 400, 0.5f, 0.5f);
  t.idx.insert(t.idx.end(), {b, b + 1, b + 2, b + 3, b + 4, b + 5});
  add_mesh(d, "degenerate", t, m);
  Result r = run(d, "degenerate");
  EXPECT_EQ(r.report["degenerate_triangles"]["in_space"].get<int>(), 1);
  // (The report's in_uv counts triangles degenerate in the atlas; this one is
  // degenerate in TEXCOORD_0 only: it shows the one texel colour it points at.)
  // The texture's 16 steps are sharp, which bilinear reconstruction at the
  // texture's own density softens.
  expect_within(r, 2.0, 20.0, 30.0, "degenerate");
}

TEST(HardCases, FarFromTheOriginAndAMillimetreAcross) {
  {
    test::GltfDoc d;
    int m = d.material(white());
    Tri t;
    quad(t, 1e6, 1e6, 1, 100, 1000, 1e6);
    quad(t, 1e6 + 2, 1e6, 1, 1000, 100, 1e6);
    add_mesh(d, "far", t, m, false);
    Result r = run(d, "far");
    expect_within(r, 1.0, 6.0, 12.0, "1e6 m from the origin");
  }
  {
    test::GltfDoc d;
    int m = d.material(white());
    Tri t;
    quad(t, 0, 0, 0.001, 100, 1000);
    add_mesh(d, "tiny_scene", t, m, false);
    // 1 mm across needs more than the default 1000 texels/m to show a gradient.
    Result r = run(d, "millimetre", "--max-texels-per-metre 100000");
    expect_within(r, 1.0, 6.0, 12.0, "a millimetre across");
  }
}

TEST(HardCases, IlluminanceFromAMicroluxToTenMegalux) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  for (int k = -6; k <= 7; ++k) quad(t, 1.1 * (k + 6), 0, 1, float(std::pow(10.0, k)), float(std::pow(10.0, k)));
  add_mesh(d, "decades", t, m, false);
  Result r = run(d, "decades");
  expect_within(r, 1.0, 3.0, 3.0, "1e-6 .. 1e7 lux");
  EXPECT_GT(r.report["scene_statistics"]["max_lux"].get<double>(), 9e6);
  // Fourteen decades under one tone curve: the glTF output stays within 3
  // levels of the exact value everywhere.
  EXPECT_LE(r.measure["outputs"]["gltf"]["all"]["max"].get<double>(), 3.0);
}

TEST(HardCases, AllZeroAndExactlyWhite) {
  {
    test::GltfDoc d;
    int m = d.material(white());
    Tri t;
    quad(t, 0, 0, 1, 0, 0);
    add_mesh(d, "dark", t, m, false);
    Result r = run(d, "zero");
    for (const RgbImage& a : atlases(r))
      for (uint8_t p : a.pixels) ASSERT_EQ(p, 0) << "no light: black";
    expect_within(r, 0.0, 0.0, 0.0, "all zero");
  }
  {
    test::GltfDoc d;
    int m = d.material({{"pbrMetallicRoughness", {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}}, {"metallicFactor", 0.0}}}});
    Tri t;
    quad(t, 0, 0, 1, 500, 500);
    add_mesh(d, "white", t, m, false);
    Result r = run(d, "white");
    size_t white_px = 0;
    for (const RgbImage& a : atlases(r))
      for (uint8_t p : a.pixels) {
        ASSERT_TRUE(p == 0 || p == 255) << "display white where baked, unused atlas space black";
        white_px += p == 255;
      }
    EXPECT_GT(white_px, 0u);
    expect_within(r, 1e-3, 1e-3, 1e-3, "exactly white");
  }
}

TEST(HardCases, NanOrInfiniteIlluminanceIsRefusedClearly) {
  for (float bad : {std::nanf(""), INFINITY, -INFINITY}) {
    test::GltfDoc d;
    Tri t;
    quad(t, 0, 0, 1, 100, 100);
    t.front[7] = bad;  // vertex 2, green
    add_mesh(d, "bad", t, -1, false);
    std::string dir = test::temp_dir("hard_nan");
    std::string in = d.save(dir + "/in.gltf");
    test::RunResult r = test::run_cli("export " + in + " -o " + dir + "/out --quiet");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("vertex 2"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir + "/out"));
  }
}

TEST(HardCases, TextureCoordinatesOutsideTheUnitSquareWithEachWrapMode) {
  // A smooth texture (a diagonal ramp), uvs from -1.5 to 2.5: the exact value
  // follows the sampler's wrap, so a bake that wrapped differently would fail.
  std::vector<uint8_t> ramp(32 * 32 * 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      uint8_t* p = &ramp[3 * (y * 32 + x)];
      p[0] = uint8_t(40 + 6 * x); p[1] = uint8_t(40 + 6 * y); p[2] = 120;
    }
  for (int wrap : {10497, 33071, 33648}) {
    test::GltfDoc d;
    int tex = add_texture(d, 32, 32, ramp, wrap, wrap);
    int m = d.material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", tex}}}, {"metallicFactor", 0.0}}}});
    Tri t;
    quad(t, 0, 0, 1, 400, 400);
    for (size_t i = 0; i < t.uv.size(); ++i) t.uv[i] = t.uv[i] * 4.0f - 1.5f;
    add_mesh(d, "wrapped", t, m);
    Result r = run(d, "wrap_" + std::to_string(wrap));
    // Repeat jumps from the ramp's end to its start: that seam is sharp.
    // Repeat and mirror turn at the texture's edge inside the quad; repeat's turn
    // is a jump from the ramp's end to its start, sharp at any density.
    expect_within(r, wrap == 10497 ? 3.0 : 1.0, wrap == 10497 ? 80.0 : 5.0, wrap == 10497 ? 200.0 : 12.0,
                  "wrap " + std::to_string(wrap));
  }
}

TEST(HardCases, ChartsTouchingTheAtlasEdge) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  quad(t, 0, 0, 1, 100, 1000);
  quad(t, 0, 2, 1, 1000, 100);
  add_mesh(d, "edge", t, m, false);
  // 60 texels/m + 2 x 2 gutter = 64: each chart spans the whole 64-texel atlas
  // from edge to edge, where sampling clamps (no mip margins, which need more).
  Result r = run(d, "edge", "--texels-per-metre 60 --max-texels-per-metre 60 --atlas-size 64 --mip-levels 0");
  EXPECT_EQ(r.report["atlases"]["count"].get<int>(), 2);
  expect_within(r, 1.0, 6.0, 12.0, "charts at the atlas border");
}

TEST(HardCases, OneByOneAndHugeSourceTextures) {
  {
    test::GltfDoc d;
    int tex = add_texture(d, 1, 1, {200, 100, 50});
    int m = d.material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", tex}}}, {"metallicFactor", 0.0}}}});
    Tri t;
    quad(t, 0, 0, 1, 100, 1000);
    add_mesh(d, "one_texel", t, m);
    Result r = run(d, "tex1x1");
    expect_within(r, 1.0, 6.0, 12.0, "1x1 texture");
  }
  // The 8192 x 8192 case in the plain build only: 1.3 GB of float texels
  // decoded twice (export, measure) take minutes under AddressSanitizer, for
  // nothing the 1x1 case and the plain build do not cover.
#ifndef LUMITEX_SANITIZED
  {
    // 8192 x 8192 (a smooth pattern, so its PNG stays small) on a 4 m quad.
    const int n = 8192;
    std::vector<uint8_t> big(size_t(n) * n * 3);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        uint8_t* p = &big[3 * (size_t(y) * n + x)];
        p[0] = uint8_t(80 + x / 64); p[1] = uint8_t(80 + y / 64); p[2] = 100;
      }
    test::GltfDoc d;
    int tex = add_texture(d, n, n, big);
    big.clear();
    big.shrink_to_fit();
    int m = d.material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", tex}}}, {"metallicFactor", 0.0}}}});
    Tri t;
    quad(t, 0, 0, 4, 300, 300);
    add_mesh(d, "huge_texture", t, m);
    // The texture wants 2048 texels/m; the default maximum (1000) clamps it and
    // the bake's footprint filter averages the source down.
    Result r = run(d, "tex8192", "", 20000);
    // The sampler repeats: exactly at the quad's border the exact (full
    // resolution) value blends the texture's first and last columns, a band
    // 0.5 mm wide that the 2 mm texels average away: the maximum is there.
    expect_within(r, 1.0, 2.0, 100.0, "8192x8192 texture");
  }
#endif
}

TEST(HardCases, DuplicateVerticesAndNonManifoldEdges) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  // Three triangles on one edge (0,0,0)-(1,0,0): a fin, non-manifold.
  t.vertex(0, 0, 0, 500); t.vertex(1, 0, 0, 800);
  t.vertex(0.5, 1, 0, 300); t.vertex(0.5, 0, 1, 300); t.vertex(0.5, -0.7, -0.7, 300);
  // The same corner positions again as separate vertices (duplicates).
  t.vertex(0, 0, 0, 500); t.vertex(1, 0, 0, 800);
  t.idx.insert(t.idx.end(), {0, 1, 2, 1, 0, 3, 5, 6, 4});
  add_mesh(d, "fin", t, m, false);
  Result r = run(d, "nonmanifold");
  EXPECT_EQ(r.report["output_triangles"].get<int>(), 3);
  expect_within(r, 1.0, 6.0, 12.0, "non-manifold");
}

TEST(HardCases, AChartLargerThanAnAtlas) {
  test::GltfDoc d;
  int m = d.material(white());
  Tri t;
  // 10 m square of 10 x 10 quads at 100 texels/m: 1000 texels against 256.
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) quad(t, x, y, 1, float(100 + 50 * x), float(150 + 50 * x));
  add_mesh(d, "big", t, m, false);
  Result r = run(d, "bigchart", "--texels-per-metre 100 --atlas-size 256");
  EXPECT_GT(r.report["charts"]["split_to_fit_atlas"].get<int>(), 0);
  EXPECT_GE(r.report["atlases"]["count"].get<int>(), 2);
  expect_within(r, 1.0, 6.0, 12.0, "split to fit");
}
