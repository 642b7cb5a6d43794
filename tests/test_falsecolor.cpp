// False-colour bands: edges, the table file, the default scale and the legend.
#include <gtest/gtest.h>

#include "exporter/falsecolor.h"
#include "formats/false_color_table.h"

using namespace lumitex;

TEST(FalseColor, BandEdges) {
  StatusOr<FalseColorTable> t = parse_false_color_table("# lux\n0 0 0 255\n100 0 255 0\n500 255 0 0  # hot\n", "t");
  ASSERT_TRUE(t.ok()) << t.status().message();
  const FalseColorTable& tb = t.value();
  EXPECT_EQ(tb.band_of(-1.0), 0u);
  EXPECT_EQ(tb.band_of(0.0), 0u);
  EXPECT_EQ(tb.band_of(99.999), 0u);
  EXPECT_EQ(tb.band_of(100.0), 1u);  // a lower bound belongs to its own band
  EXPECT_EQ(tb.band_of(499.9), 1u);
  EXPECT_EQ(tb.band_of(500.0), 2u);
  EXPECT_EQ(tb.band_of(1e30), 2u);
  EXPECT_EQ(tb.colors[1], glm::u8vec3(0, 255, 0));
}

TEST(FalseColor, TableErrorsNameTheLine) {
  auto e1 = parse_false_color_table("0 0 0 0\n10 1 2\n", "bands.txt");
  ASSERT_FALSE(e1.ok());
  EXPECT_NE(e1.status().message().find("bands.txt:2"), std::string::npos) << e1.status().message();
  auto e2 = parse_false_color_table("10 0 0 0\n5 1 2 3\n", "b");
  ASSERT_FALSE(e2.ok());
  EXPECT_NE(e2.status().message().find("increase"), std::string::npos);
  EXPECT_FALSE(parse_false_color_table("0 0 0 300\n", "b").ok());
  EXPECT_FALSE(parse_false_color_table("# nothing\n", "b").ok());
  EXPECT_FALSE(parse_false_color_table("x 1 2 3\n", "b").ok());
}

TEST(FalseColor, DefaultScaleSpansTheSceneInDecades) {
  SceneStats s;
  s.illuminance_percentiles_lux = {3.0, 5, 50, 900, 1500};
  s.max_lux = 4000;
  FalseColorTable t = default_false_color_table(s, FalseColorQuantity::Illuminance);
  ASSERT_EQ(t.lower.size(), 10u);
  EXPECT_EQ(t.lower[0], 0.0);
  EXPECT_NEAR(t.lower[1], std::pow(10.0, 0.0 + 4.0 / 10), 1e-9);  // decades 1 .. 1e4
  for (size_t i = 1; i < t.lower.size(); ++i) EXPECT_GT(t.lower[i], t.lower[i - 1]);
  EXPECT_EQ(t.band_of(3.0), 1u);  // [10^0.4, 10^0.8)
  EXPECT_EQ(t.band_of(4000.0), 9u);
}

TEST(FalseColor, LegendShowsEverySwatch) {
  FalseColorTable t;
  t.lower = {0, 10, 100};
  t.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  RgbImage img = render_legend(t, FalseColorQuantity::Luminance);
  ASSERT_GT(img.width, 40);
  ASSERT_EQ(img.pixels.size(), size_t(img.width) * img.height * 3);
  // The highest band is drawn at the top, under the title.
  auto px = [&](int x, int y) { const uint8_t* p = &img.pixels[(size_t(y) * img.width + x) * 3]; return glm::u8vec3(p[0], p[1], p[2]); };
  EXPECT_EQ(px(10, 30), glm::u8vec3(0, 0, 255));
  EXPECT_EQ(px(10, img.height - 10), glm::u8vec3(255, 0, 0));
  // Labels: some black text pixels right of the swatches.
  int black = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 50; x < img.width; ++x) black += px(x, y) == glm::u8vec3(0, 0, 0);
  EXPECT_GT(black, 100);
}

TEST(FalseColor, ReadableValuesWithUnits) {
  EXPECT_EQ(readable_value(5010.0, FalseColorQuantity::Illuminance), "5.01 klx");
  EXPECT_EQ(readable_value(5000.0, FalseColorQuantity::Illuminance), "5 klx");
  EXPECT_EQ(readable_value(100.0, FalseColorQuantity::Illuminance), "100 lx");
  EXPECT_EQ(readable_value(12.34, FalseColorQuantity::Illuminance), "12.3 lx");
  EXPECT_EQ(readable_value(0.025, FalseColorQuantity::Illuminance), "25 mlx");
  EXPECT_EQ(readable_value(999.7, FalseColorQuantity::Illuminance), "1 klx");  // rounding carries the prefix
  EXPECT_EQ(readable_value(2.5e6, FalseColorQuantity::Luminance), "2.5 Mcd/m\xC2\xB2");
  EXPECT_EQ(readable_value(0.0, FalseColorQuantity::Luminance), "0 cd/m\xC2\xB2");
  EXPECT_EQ(quantity_title(FalseColorQuantity::Illuminance), "Illuminance (lx)");
}

TEST(FalseColor, LegendHasATitleAndWideEnoughLabels) {
  FalseColorTable t;
  t.lower = {0, 1000, 123456};
  t.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  RgbImage img = render_legend(t, FalseColorQuantity::Luminance);
  auto px = [&](int x, int y) { const uint8_t* p = &img.pixels[(size_t(y) * img.width + x) * 3]; return glm::u8vec3(p[0], p[1], p[2]); };
  // The title's black pixels above the first swatch, across "Luminance (cd/m²)" (17 glyphs of 12 pixels).
  int title = 0, right = 0;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < img.width; ++x) {
      title += px(x, y) == glm::u8vec3(0, 0, 0);
      if (px(x, y) == glm::u8vec3(0, 0, 0) && x > 150) ++right;
    }
  EXPECT_GT(title, 150);
  EXPECT_GT(right, 10);
  EXPECT_GE(img.width, 4 + 17 * 12);
  // The longest label, "123 kcd/m²" (10 glyphs), fits beside its swatch.
  EXPECT_GE(img.width, 4 + 40 + 12 + 10 * 12);
}
