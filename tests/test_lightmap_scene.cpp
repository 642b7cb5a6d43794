// --lightmap-scene: the file another baker (Blender, scripts/blender/bake_peer.py)
// bakes lumitex's atlases from must describe them completely. Re-evaluating the
// paper's formula from nothing but the lightmap scene (its corner attributes,
// its embedded textures, its material extras) at texel centres inside its
// triangles, and mapping with the report's tone mapping, reproduces the atlas
// lumitex wrote, texel for texel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "exporter/bake.h"
#include "exporter/texture.h"
#include "formats/image_io.h"
#include "formats/report_json.h"
#include "tests/test_util.h"

using namespace lumitex;
using nlohmann::json;

namespace {

using test::Glb;

std::vector<float> floats(const Glb& g, int accessor) {
  const json& a = g.j["accessors"][accessor];
  const json& v = g.j["bufferViews"][a["bufferView"].get<int>()];
  const int n = a["type"] == "VEC2" ? 2 : a["type"] == "VEC3" ? 3 : 1;
  std::vector<float> out(a["count"].get<size_t>() * n);
  std::memcpy(out.data(), g.bin.data() + v.value("byteOffset", 0), out.size() * sizeof(float));
  return out;
}

Wrap wrap_of(int gl) { return gl == 33071 ? Wrap::ClampToEdge : gl == 33648 ? Wrap::MirroredRepeat : Wrap::Repeat; }

// The embedded textures, decoded as lumitex's reader decodes textures.
std::vector<Texture> textures_of(const Glb& g) {
  std::vector<Texture> out;
  for (const json& t : g.j.value("textures", json::array())) {
    const json& img = g.j["images"][t["source"].get<int>()];
    const json& v = g.j["bufferViews"][img["bufferView"].get<int>()];
    std::vector<uint8_t> bytes(g.bin.begin() + v.value("byteOffset", 0), g.bin.begin() + v.value("byteOffset", 0) + v["byteLength"].get<int>());
    StatusOr<TextureLevel> lv = decode_image("embedded", bytes, true);
    EXPECT_TRUE(lv.ok()) << lv.status().message();
    Texture tex;
    tex.levels.push_back(lv.take());
    const json& s = g.j["samplers"][t["sampler"].get<int>()];
    tex.wrap_s = wrap_of(s["wrapS"]);
    tex.wrap_t = wrap_of(s["wrapT"]);
    out.push_back(std::move(tex));
  }
  return out;
}

struct Compared {
  size_t texels = 0, off_by_more_than_one = 0;
  int worst = 0;
  size_t front = 0, back = 0;
};

Compared rebake_and_compare(const std::string& example) {
  const std::string out = test::temp_dir("lightmap_" + example);
  test::RunResult r = test::run_cli("export " + test::source_path("examples/" + example + "/scene.gltf") + " -o " + out +
                                    " --quiet --formats gltf --lightmap-scene");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Compared c;
  const Glb g = test::parse_glb(test::slurp(out + "/scene.lightmap.glb"));
  const json& info = g.j["asset"]["extras"]["lumitex_lightmap_scene"];
  const std::vector<int> sizes = info["atlas_sizes"].get<std::vector<int>>();
  StatusOr<DisplayMapping> mapping = display_mapping_from_report(out + "/scene.report.json");
  EXPECT_TRUE(mapping.ok());
  if (!mapping.ok()) return c;
  std::vector<RgbImage> atlases;
  for (size_t a = 0; a < sizes.size(); ++a) {
    char name[64];
    std::snprintf(name, sizeof name, "/scene_atlas_%02zu.png", a);
    StatusOr<RgbImage> img = read_image_rgb8(out + name);
    EXPECT_TRUE(img.ok());
    atlases.push_back(img.take());
  }
  const std::vector<Texture> textures = textures_of(g);
  for (const json& mesh : g.j["meshes"])
    for (const json& p : mesh["primitives"]) {
      const json& ex = p["extras"]["lumitex"];
      const int atlas = ex["atlas"];
      (ex["side"] == "back" ? c.back : c.front) += 1;
      const json& m = g.j["materials"][p["material"].get<int>()];
      const json& q = m["extras"]["lumitex"];
      const auto f = m["pbrMetallicRoughness"]["baseColorFactor"];
      const glm::vec3 factor(f[0].get<float>(), f[1].get<float>(), f[2].get<float>());
      const auto sl = q["self_luminance_nits"];
      const glm::vec3 self(sl[0].get<float>(), sl[1].get<float>(), sl[2].get<float>());
      const std::vector<float> uv1 = floats(g, p["attributes"]["TEXCOORD_1"]), uv0 = floats(g, p["attributes"]["TEXCOORD_0"]);
      const std::vector<float> seen = floats(g, p["attributes"]["_ILLUMINANCE_SEEN"]), through = floats(g, p["attributes"]["_ILLUMINANCE_THROUGH"]);
      const int S = sizes[atlas];
      for (size_t t = 0; t * 3 < uv1.size() / 2; ++t) {
        glm::dvec2 P[3];
        for (int k = 0; k < 3; ++k) P[k] = glm::dvec2(uv1[2 * (3 * t + k)], uv1[2 * (3 * t + k) + 1]) * double(S);
        const double D = (P[1].x - P[0].x) * (P[2].y - P[0].y) - (P[1].y - P[0].y) * (P[2].x - P[0].x);
        if (std::fabs(D) < 1e-9) continue;
        // Texel centres well inside the triangle (a margin keeps the texel's
        // owner unambiguous).
        const int x0 = int(std::floor(std::min({P[0].x, P[1].x, P[2].x}))), x1 = int(std::ceil(std::max({P[0].x, P[1].x, P[2].x})));
        const int y0 = int(std::floor(std::min({P[0].y, P[1].y, P[2].y}))), y1 = int(std::ceil(std::max({P[0].y, P[1].y, P[2].y})));
        for (int y = std::max(y0, 0); y < std::min(y1, S); ++y)
          for (int x = std::max(x0, 0); x < std::min(x1, S); ++x) {
            const glm::dvec2 c2(x + 0.5, y + 0.5);
            const double b1 = ((c2.x - P[0].x) * (P[2].y - P[0].y) - (c2.y - P[0].y) * (P[2].x - P[0].x)) / D;
            const double b2 = ((P[1].x - P[0].x) * (c2.y - P[0].y) - (P[1].y - P[0].y) * (c2.x - P[0].x)) / D;
            const double b0 = 1 - b1 - b2, margin = 0.01;
            if (b0 < margin || b1 < margin || b2 < margin) continue;
            const double w[3] = {b0, b1, b2};
            glm::vec3 es(0.0f), et(0.0f);
            glm::vec2 uv(0.0f);
            for (int k = 0; k < 3; ++k) {
              const size_t v = 3 * t + k;
              es += float(w[k]) * glm::vec3(seen[3 * v], seen[3 * v + 1], seen[3 * v + 2]);
              et += float(w[k]) * glm::vec3(through[3 * v], through[3 * v + 1], through[3 * v + 2]);
              uv += float(w[k]) * glm::vec2(uv0[2 * v], uv0[2 * v + 1]);
            }
            glm::vec3 color = factor, s = self;
            float ktd = q["ktd"];
            if (!q["color_texture"].is_null()) color *= glm::vec3(sample_level(textures[q["color_texture"]].levels[0],
                                                                   textures[q["color_texture"]].wrap_s, textures[q["color_texture"]].wrap_t, uv));
            if (!q["ktd_texture"].is_null()) ktd *= sample_level(textures[q["ktd_texture"]].levels[0], textures[q["ktd_texture"]].wrap_s,
                                                                textures[q["ktd_texture"]].wrap_t, uv).a;
            if (!q["self_luminance_texture"].is_null()) s *= glm::vec3(sample_level(textures[q["self_luminance_texture"]].levels[0],
                                                                        textures[q["self_luminance_texture"]].wrap_s, textures[q["self_luminance_texture"]].wrap_t, uv));
            const float kd = q["kd_from_ktd"].get<bool>() ? 1.0f - ktd : q["kd"].get<float>();
            const glm::vec3 L = color * (kd * es + ktd * et) * float(1.0 / M_PI) + s;
            uint8_t rgb[3];
            map_display_value(mapping.value(), L, x, y, rgb);
            const uint8_t* got = &atlases[atlas].pixels[(size_t(y) * S + x) * 3];
            int diff = 0;
            for (int k = 0; k < 3; ++k) diff = std::max(diff, std::abs(int(rgb[k]) - int(got[k])));
            ++c.texels;
            if (diff > 1) ++c.off_by_more_than_one;
            c.worst = std::max(c.worst, diff);
          }
      }
    }
  return c;
}

}  // namespace

// spot_room: a textured floor, single-sided materials.
TEST(LightmapScene, RebakingFromItReproducesTheAtlasSpotRoom) {
  Compared c = rebake_and_compare("spot_room");
  std::printf("spot_room: %zu texels, %zu off by >1, worst %d\n", c.texels, c.off_by_more_than_one, c.worst);
  EXPECT_GT(c.texels, 300000u);  // most of the 453 k baked texels are checked
  EXPECT_EQ(c.back, 0u);
  // The dither's step and float rounding: at most one level off; texel centres
  // at a texture texel's edge may round differently in a handful of cases.
  EXPECT_LE(c.off_by_more_than_one, c.texels / 10000) << "worst " << c.worst;
  EXPECT_LE(c.worst, 3);
}

// lit_panel: a double-sided translucent panel (ktd 0.45, kd = 1 - ktd): the back
// side's primitives must see their own side's light and the front's through it.
TEST(LightmapScene, RebakingFromItReproducesTheAtlasBothSidesWithTransmission) {
  Compared c = rebake_and_compare("lit_panel");
  EXPECT_GT(c.texels, 10000u) << c.texels;
  std::printf("lit_panel: %zu texels, %zu off by >1, worst %d\n", c.texels, c.off_by_more_than_one, c.worst);
  EXPECT_GT(c.back, 0u);
  EXPECT_LE(c.off_by_more_than_one, c.texels / 10000) << "worst " << c.worst;
  EXPECT_LE(c.worst, 3);
}
