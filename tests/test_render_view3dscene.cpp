// Renders of the outputs by a real viewer (Debian's view3dscene, headless under
// xvfb-run), from the scene's camera: the VRML and glTF renders agree, and the
// vertex-colour baseline is measurably darker in the bright spot (the check fails
// if the luminance textures did not fix what the paper's Figure 1 shows).
#include <gtest/gtest.h>

#include <filesystem>

#include "formats/image_io.h"
#include "tests/test_util.h"

using namespace lumitex;

namespace {

RgbImage render(const std::string& file, const std::string& png) {
  std::string cmd = "cd " + std::filesystem::path(file).parent_path().string() +
                    " && timeout 120 xvfb-run -a -s '-screen 0 1024x768x24' view3dscene " + std::filesystem::path(file).filename().string() +
                    " --screenshot 0 " + png + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  StatusOr<RgbImage> img = read_image_rgb8(png);
  EXPECT_TRUE(img.ok()) << png;
  return img.ok() ? img.take() : RgbImage();
}

double luma(const RgbImage& im, size_t i) {
  return 0.2126 * im.pixels[3 * i] + 0.7152 * im.pixels[3 * i + 1] + 0.0722 * im.pixels[3 * i + 2];
}

}  // namespace

TEST(RenderView3dscene, SpotSurvivesInVrmlAndGltfNotInTheBaseline) {
  std::string out = test::temp_dir("render_v3d");
  // Plain glTF: view3dscene 4.2 does not decode Draco.
  test::RunResult r = test::run_cli("export " + test::source_path("examples/spot_room/scene.gltf") + " -o " + out +
                                    " --quiet --no-draco --baseline vertex-color");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  RgbImage vrml = render(out + "/scene.wrl", out + "/vrml.png");
  RgbImage gltf = render(out + "/scene.glb", out + "/gltf.png");
  RgbImage base = render(out + "/scene.vertexcolor.glb", out + "/baseline.png");
  ASSERT_GT(vrml.width, 0);
  ASSERT_EQ(vrml.pixels.size(), gltf.pixels.size());
  ASSERT_EQ(vrml.pixels.size(), base.pixels.size());
  const size_t n = size_t(vrml.width) * vrml.height;
  // The two outputs show the same texels: mean difference under 2 levels.
  double diff = 0;
  for (size_t i = 0; i < vrml.pixels.size(); ++i) diff += std::abs(int(vrml.pixels[i]) - int(gltf.pixels[i]));
  diff /= vrml.pixels.size();
  EXPECT_LT(diff, 2.0) << "VRML and glTF renders differ";
  // The spot: pixels the VRML render shows near white.
  size_t spot = 0;
  double v_sum = 0, g_sum = 0, b_sum = 0;
  for (size_t i = 0; i < n; ++i)
    if (luma(vrml, i) > 220) {
      ++spot;
      v_sum += luma(vrml, i);
      g_sum += luma(gltf, i);
      b_sum += luma(base, i);
    }
  ASSERT_GT(spot, n / 50) << "no bright spot in the VRML render";
  double v = v_sum / spot, g = g_sum / spot, b = b_sum / spot;
  std::printf("spot: %zu pixels; mean luma VRML %.1f, glTF %.1f, vertex-colour baseline %.1f; whole-image VRML-glTF %.2f levels\n",
              spot, v, g, b, diff);
  EXPECT_GT(g, 215.0);
  EXPECT_LT(b, v - 40.0) << "the baseline should flatten the spot (texture x clipped colour can only darken)";
}
