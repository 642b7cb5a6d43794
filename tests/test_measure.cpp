// `lumitex measure`: the exact error of an export, read back from the files.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "exporter/measure.h"
#include "formats/image_io.h"
#include "test_util.h"

using namespace lumitex;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json measure(const std::string& in, const std::string& out, const std::string& extra = "") {
  std::string j = out + ".measure.json";
  test::RunResult r = test::run_cli("measure " + in + " " + out + " --quiet --json " + j + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(j);
  json doc;
  f >> doc;
  return doc;
}

}  // namespace

TEST(Measure, Ciede2000MatchesSharmasTestData) {
  // Sharma, Wu, Dalal 2005, Table 1: pairs 1, 7, 17, 25 and 34.
  EXPECT_NEAR(ciede2000_lab({50, 2.6772, -79.7751}, {50, 0, -82.7485}), 2.0425, 1e-4);
  EXPECT_NEAR(ciede2000_lab({50, 0, 0}, {50, -1, 2}), 2.3669, 1e-4);
  EXPECT_NEAR(ciede2000_lab({50, 2.5, 0}, {73, 25, -18}), 27.1492, 1e-4);
  EXPECT_NEAR(ciede2000_lab({60.2574, -34.0099, 36.2677}, {60.4626, -34.1751, 39.4387}), 1.2644, 1e-4);
  EXPECT_NEAR(ciede2000_lab({2.0776, 0.0795, -1.1350}, {0.9033, -0.0636, -0.5514}), 0.9082, 1e-4);
  EXPECT_NEAR(ciede2000_srgb({10, 20, 30}, {10, 20, 30}), 0.0, 1e-12);
  EXPECT_NEAR(ciede2000_srgb({0, 0, 0}, {255, 255, 255}), 100.0, 1e-3);
}

TEST(Measure, OutputsShowTheExactValuesAndTheBaselineFlattensTheSpot) {
  const std::string in = test::source_path("examples/spot_room/scene.gltf");
  const std::string out = test::temp_dir("measure_spot") + "/out";
  test::RunResult ex = test::run_cli("export " + in + " -o " + out + " --quiet --gzip --baseline vertex-color");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  json m = measure(in, out, "--samples 50000 --lights " + test::source_path("examples/spot_room/lights.json"));
  EXPECT_NEAR(m["points"].get<double>(), 50000, 1);
  EXPECT_GT(m["spot_points"].get<int>(), 200) << "the spot is in the sample";
  for (const char* o : {"gltf", "vrml"}) {
    SCOPED_TRACE(o);
    const json& e = m["outputs"][o];
    EXPECT_EQ(e["unmatched_points"], 0);
    // Dither (half a level), bilinear reconstruction and, for glTF, Draco's
    // texture-coordinate quantisation; measured 0.41 / 0.39 mean.
    EXPECT_LT(e["all"]["mean"].get<double>(), 1.0);
    EXPECT_LT(e["all"]["p99"].get<double>(), 6.0);
    EXPECT_LT(e["spot"]["mean"].get<double>(), 2.0);
    EXPECT_LT(e["all"]["ciede2000_mean"].get<double>(), 0.5);
  }
  const json& b = m["outputs"]["vertex_color_baseline"];
  EXPECT_GT(b["spot"]["mean"].get<double>(), 30.0) << "texture x tone-mapped colour flattens the spot";
  EXPECT_GT(b["spot"]["ciede2000_mean"].get<double>(), 5.0);
  // The illumination map's own error against the analytic light shows too.
  EXPECT_GT(m["illumination_map_vs_analytic"]["all"]["points"].get<int>(), 40000);
  EXPECT_GT(m["illumination_map_vs_analytic"]["all"]["mean"].get<double>(), 0.0);

  // Deterministic: the same figures again.
  json again = measure(in, out, "--samples 50000 --lights " + test::source_path("examples/spot_room/lights.json"));
  EXPECT_EQ(m["outputs"].dump(), again["outputs"].dump());

  // A wrong atlas is caught: replace it by flat grey (in an export whose glTF
  // references the atlas files, as the VRML does, rather than embedding them).
  const std::string sep = test::temp_dir("measure_spot_sep") + "/out";
  ex = test::run_cli("export " + in + " -o " + sep + " --quiet --gltf-separate");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  for (auto& e : fs::directory_iterator(sep))
    if (e.path().extension() == ".png") {
      StatusOr<RgbImage> img = read_image_rgb8(e.path().string());
      ASSERT_TRUE(img.ok());
      std::vector<uint8_t> flat(img.value().pixels.size(), 128);
      ASSERT_TRUE(write_png_rgb(e.path().string(), img.value().width, img.value().height, flat.data(), PngOptions{}).ok());
    }
  json bad = measure(in, sep, "--samples 20000");
  EXPECT_GT(bad["outputs"]["gltf"]["all"]["mean"].get<double>(), 20.0);
  EXPECT_GT(bad["outputs"]["vrml"]["all"]["mean"].get<double>(), 20.0);
}

TEST(Measure, SaysWhatIsWrong) {
  const std::string dir = test::temp_dir("measure_bad");
  const std::string in = test::source_path("examples/lit_panel/scene.gltf");
  test::RunResult r = test::run_cli("measure " + in);
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_cli("measure " + in + " " + dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("report.json"), std::string::npos) << r.err;
  r = test::run_cli("measure " + in + " " + dir + " --samples 0");
  EXPECT_EQ(r.exit_code, 2);
  test::RunResult ex = test::run_cli("export " + in + " -o " + dir + "/o --quiet");
  ASSERT_EQ(ex.exit_code, 0);
  r = test::run_cli("measure " + in + " " + dir + "/o --lights " + dir + "/missing.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
  // A truncated VRML file.
  { std::ofstream(dir + "/o/scene.wrl") << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 1 2"; }
  r = test::run_cli("measure " + in + " " + dir + "/o");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("scene.wrl"), std::string::npos) << r.err;
}
