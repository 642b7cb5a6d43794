// `lumitex tonemap IMAGE --like REPORT -o PNG`: a linear image mapped with the
// export's own display mapping. Checked against the engine's mapping of the same
// values (baked in-process), so a reference and the atlases agree bit for bit.
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "formats/report_json.h"
#include "test_util.h"

using namespace lumitex;
namespace fs = std::filesystem;

namespace {

// A float EXR whose pixels sweep luminance from 0 to 4x the white point (so the
// top clips), with some colour, divided by `scale` (the image's units).
std::vector<glm::vec3> sweep(int w, int h, double max_nits) {
  std::vector<glm::vec3> v(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float t = float(x) / float(w - 1);
      float n = float(max_nits) * 4.0f * t * t;
      v[size_t(y) * w + x] = glm::vec3(n, n * (0.5f + 0.5f * float(y) / float(h - 1)), n * 0.7f);
    }
  return v;
}

void write_exr(const std::string& path, const std::vector<glm::vec3>& nits, int w, int h, double scale) {
  std::vector<float> px;
  for (const glm::vec3& p : nits)
    for (int c = 0; c < 3; ++c) px.push_back(float(double(p[c]) / scale));
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
  ASSERT_TRUE(out->open(path, spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
  ASSERT_TRUE(out->close());
}

}  // namespace

TEST(TonemapCli, MapsAnImageExactlyAsTheExportMappedItsAtlases) {
  for (const std::string extra : {"", "--tonemap aces", "--tonemap ward", "--false-color luminance"}) {
    SCOPED_TRACE(extra);
    std::string dir = test::temp_dir("tonemap_" + std::to_string(extra.size()));
    std::string in = test::source_path("examples/spot_room/scene.gltf");
    test::RunResult ex = test::run_cli("export " + in + " -o " + dir + "/out --quiet --formats gltf " + extra);
    ASSERT_EQ(ex.exit_code, 0) << ex.err;

    // The mapping the export used, rebuilt in-process from the same input.
    StatusOr<Scene> scene = read_gltf(in);
    ASSERT_TRUE(scene.ok());
    ExportSettings st;
    if (extra == "--tonemap aces") st.tone.op = ToneOperator::Aces;
    if (extra == "--tonemap ward") st.tone.op = ToneOperator::Ward;
    if (extra == "--false-color luminance") st.false_color = FalseColorQuantity::Luminance;
    StatusOr<BakedScene> baked = bake_scene(scene.value(), st, nullptr);
    ASSERT_TRUE(baked.ok());

    const int w = 64, h = 8;
    const double scale = 683.0;
    std::vector<glm::vec3> nits = sweep(w, h, baked.value().stats.max_nits);
    write_exr(dir + "/ref.exr", nits, w, h, scale);
    test::RunResult t = test::run_cli("tonemap " + dir + "/ref.exr --like " + dir + "/out/scene.report.json -o " + dir +
                                      "/ref.png --scale 683");
    ASSERT_EQ(t.exit_code, 0) << t.err;
    StatusOr<RgbImage> got = read_image_rgb8(dir + "/ref.png");
    ASSERT_TRUE(got.ok());
    ASSERT_EQ(got.value().width, w);
    // The EXR holds floats divided by 683; scaling back loses a few ulps, which
    // can move a value across an 8-bit step only at the dither's thresholds.
    std::vector<glm::vec3> back(nits.size());
    for (size_t i = 0; i < nits.size(); ++i)
      for (int c = 0; c < 3; ++c) back[i][c] = float(double(float(double(nits[i][c]) / scale)) * scale);
    RgbImage want = map_display_image(back, w, h, baked.value().mapping);
    size_t diff = 0;
    for (size_t i = 0; i < want.pixels.size(); ++i) diff += got.value().pixels[i] != want.pixels[i];
    EXPECT_EQ(diff, 0u);
    // The sweep reaches display white, and starts at black.
    if (extra.find("false") == std::string::npos) EXPECT_EQ(got.value().pixels[0], 0);
    if (extra.empty()) EXPECT_EQ(got.value().pixels[(w - 1) * 3], 255);
  }
}

TEST(TonemapCli, SaysWhatIsWrong) {
  std::string dir = test::temp_dir("tonemap_bad");
  test::RunResult ex = test::run_cli("export " + test::source_path("examples/lit_panel/scene.gltf") + " -o " + dir +
                                     "/out --quiet --formats gltf");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  write_exr(dir + "/a.exr", sweep(8, 2, 100.0), 8, 2, 1.0);
  std::string rep = dir + "/out/scene.report.json";

  test::RunResult r = test::run_cli("tonemap " + dir + "/a.exr -o " + dir + "/a.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--like"), std::string::npos) << r.err;
  r = test::run_cli("tonemap " + dir + "/a.exr --like " + rep + " -o " + dir + "/a.png --scale -3");
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_cli("tonemap " + dir + "/missing.exr --like " + rep + " -o " + dir + "/a.png");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.exr"), std::string::npos) << r.err;
  // A JSON file that is not a report.
  { std::ofstream(dir + "/x.json") << "{\"hello\": 1}"; }
  r = test::run_cli("tonemap " + dir + "/a.exr --like " + dir + "/x.json -o " + dir + "/a.png");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("tone_mapping"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/a.png"));
  // False colour of illuminance cannot be applied to an image.
  ex = test::run_cli("export " + test::source_path("examples/lit_panel/scene.gltf") + " -o " + dir +
                     "/fc --quiet --formats gltf --false-color illuminance");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  r = test::run_cli("tonemap " + dir + "/a.exr --like " + dir + "/fc/scene.report.json -o " + dir + "/a.png");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("illuminance"), std::string::npos) << r.err;
  // An unwritable output: exit 3, nothing left behind.
  r = test::run_cli("tonemap " + dir + "/a.exr --like " + rep + " -o " + dir + "/no/such/dir/a.png");
  EXPECT_EQ(r.exit_code, 3);
}
