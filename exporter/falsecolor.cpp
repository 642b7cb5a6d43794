#include "exporter/falsecolor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace lumitex {

const char* to_string(FalseColorQuantity q) {
  switch (q) {
    case FalseColorQuantity::None: return "none";
    case FalseColorQuantity::Luminance: return "luminance";
    case FalseColorQuantity::Illuminance: return "illuminance";
  }
  return "?";
}

size_t FalseColorTable::band_of(double y) const {
  // upper_bound gives the first band whose lower bound exceeds y.
  size_t i = size_t(std::upper_bound(lower.begin(), lower.end(), y) - lower.begin());
  return i == 0 ? 0 : i - 1;
}

FalseColorTable default_false_color_table(const SceneStats& stats, FalseColorQuantity q) {
  bool lux = q == FalseColorQuantity::Illuminance;
  double lo = lux ? stats.illuminance_percentiles_lux[0] : stats.luminance_percentiles_nits[0];
  double minpos = lux ? stats.min_positive_lux : stats.min_positive_nits;
  double hi = lux ? stats.max_lux : stats.max_nits;
  if (!(lo > 0)) lo = minpos > 0 ? minpos : 1e-3;
  if (!(hi > lo)) hi = lo * 10.0;
  double a = std::floor(std::log10(lo)), b = std::ceil(std::log10(hi));
  if (b <= a) b = a + 1;
  static const glm::u8vec3 palette[10] = {{20, 20, 120}, {30, 70, 200}, {20, 150, 230}, {20, 200, 170},
                                          {40, 180, 60}, {150, 210, 40}, {250, 230, 30}, {250, 150, 20},
                                          {230, 40, 30}, {250, 250, 250}};
  FalseColorTable t;
  for (int i = 0; i < 10; ++i) {
    t.lower.push_back(i == 0 ? 0.0 : std::pow(10.0, a + (b - a) * i / 10.0));
    t.colors.push_back(palette[i]);
  }
  return t;
}

// 3x5 glyphs for the characters labels need; each row is 3 bits, MSB left.
static const char* kGlyphChars = "0123456789.e+-";
static const uint8_t kGlyphs[14][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
    {0, 0, 0, 0, 2}, {0, 7, 5, 6, 7}, {0, 2, 7, 2, 0}, {0, 0, 7, 0, 0}};

static void draw_text(RgbImage& img, int x0, int y0, const std::string& text, int scale) {
  int x = x0;
  for (char c : text) {
    const char* p = std::strchr(kGlyphChars, c);
    if (p && c) {
      const uint8_t* g = kGlyphs[p - kGlyphChars];
      for (int r = 0; r < 5; ++r)
        for (int col = 0; col < 3; ++col)
          if (g[r] & (4 >> col))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) {
                int px = x + col * scale + dx, py = y0 + r * scale + dy;
                if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                uint8_t* d = &img.pixels[(size_t(py) * img.width + px) * 3];
                d[0] = d[1] = d[2] = 0;
              }
    }
    x += 4 * scale;
  }
}

RgbImage render_legend(const FalseColorTable& table, FalseColorQuantity q) {
  const int scale = 2, row = 24, swatch = 40;
  RgbImage img;
  img.width = swatch + 12 + 4 * scale * 9 + 8;
  img.height = int(table.colors.size()) * row + 8;
  img.pixels.assign(size_t(img.width) * img.height * 3, 255);
  // Highest band at the top, as on a scale.
  for (size_t i = 0; i < table.colors.size(); ++i) {
    int y = 4 + int(table.colors.size() - 1 - i) * row;
    for (int yy = y; yy < y + row; ++yy)
      for (int xx = 4; xx < 4 + swatch; ++xx) {
        uint8_t* d = &img.pixels[(size_t(yy) * img.width + xx) * 3];
        d[0] = table.colors[i].r; d[1] = table.colors[i].g; d[2] = table.colors[i].b;
      }
    char label[32];
    std::snprintf(label, sizeof label, "%.2e", table.lower[i]);
    draw_text(img, swatch + 12, y + row - 5 * scale - 2, label, scale);
  }
  (void)q;
  return img;
}

}  // namespace lumitex
