#include "exporter/falsecolor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

const char* unit_symbol(FalseColorQuantity q) { return q == FalseColorQuantity::Illuminance ? "lx" : "cd/m\xC2\xB2"; }

std::string readable_value(double v, FalseColorQuantity q) {
  // Three significant digits with an SI prefix: 5010 lx -> "5.01 klx", 0.025 -> "25 mlx".
  const char* unit = unit_symbol(q);
  if (!(v > 0) || !std::isfinite(v)) return std::string("0 ") + unit;
  static const char* prefix[] = {"n", "\xC2\xB5", "m", "", "k", "M", "G", "T"};
  int k = int(std::floor(std::log10(v) / 3.0));
  k = std::clamp(k, -3, 4);
  double m = v / std::pow(1000.0, k);
  // Rounding to three digits may carry into the next prefix (999.6 -> 1000).
  int digits = m >= 100 ? 0 : m >= 10 ? 1 : 2;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, m);
  if (std::atof(buf) >= 1000.0 && k < 4) {
    m /= 1000.0;
    ++k;
    std::snprintf(buf, sizeof buf, "%.2f", m);
  }
  std::string num = buf;
  if (num.find('.') != std::string::npos) {
    while (num.back() == '0') num.pop_back();
    if (num.back() == '.') num.pop_back();
  }
  return num + " " + prefix[k + 3] + unit;
}

std::string quantity_title(FalseColorQuantity q) {
  return q == FalseColorQuantity::Illuminance ? "Illuminance (lx)" : "Luminance (cd/m\xC2\xB2)";
}

namespace {

// 5 x 7 glyphs (rows top to bottom, 5 bits each, MSB left) for the characters
// the legend writes; "\xC2\xB2" (superscript two) and "\xC2\xB5" (micro) are
// one glyph each.
struct Glyph { const char* ch; uint8_t rows[7]; };
const Glyph kGlyphs[] = {
    {"0", {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {"1", {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {"2", {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {"3", {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {"4", {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {"5", {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {"6", {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {"7", {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {"8", {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {"9", {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {".", {0, 0, 0, 0, 0, 0x0C, 0x0C}},                {"-", {0, 0, 0, 0x0E, 0, 0, 0}},
    {"(", {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}}, {")", {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {"/", {0x01, 0x02, 0x02, 0x04, 0x08, 0x08, 0x10}}, {"I", {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {"L", {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}}, {"M", {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {"G", {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {"T", {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {"a", {0, 0, 0x0E, 0x01, 0x0F, 0x11, 0x0F}},       {"c", {0, 0, 0x0E, 0x10, 0x10, 0x11, 0x0E}},
    {"d", {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F}}, {"e", {0, 0, 0x0E, 0x11, 0x1F, 0x10, 0x0E}},
    {"i", {0x04, 0, 0x0C, 0x04, 0x04, 0x04, 0x0E}},    {"k", {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}},
    {"l", {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {"m", {0, 0, 0x1A, 0x15, 0x15, 0x11, 0x11}},
    {"n", {0, 0, 0x16, 0x19, 0x11, 0x11, 0x11}},       {"u", {0, 0, 0x11, 0x11, 0x11, 0x13, 0x0D}},
    {"x", {0, 0, 0x11, 0x0A, 0x04, 0x0A, 0x11}},
    {"\xC2\xB2", {0x0C, 0x12, 0x04, 0x08, 0x1E, 0, 0}}, {"\xC2\xB5", {0, 0, 0x11, 0x11, 0x13, 0x1D, 0x10}},
};

// The glyphs of a UTF-8 string (unknown characters: a space).
std::vector<const Glyph*> glyphs_of(const std::string& text) {
  std::vector<const Glyph*> out;
  for (size_t i = 0; i < text.size();) {
    const Glyph* g = nullptr;
    size_t len = 1;
    for (const Glyph& k : kGlyphs) {
      size_t n = std::strlen(k.ch);
      if (text.compare(i, n, k.ch) == 0) { g = &k; len = n; break; }
    }
    if (!g && (uint8_t(text[i]) & 0xC0) == 0xC0)
      while (i + len < text.size() && (uint8_t(text[i + len]) & 0xC0) == 0x80) ++len;  // one unknown character
    out.push_back(g);
    i += len;
  }
  return out;
}

constexpr int kScale = 2, kAdvance = 6 * kScale;

int text_width(const std::string& text) { return int(glyphs_of(text).size()) * kAdvance; }

void draw_text(RgbImage& img, int x0, int y0, const std::string& text) {
  int x = x0;
  for (const Glyph* g : glyphs_of(text)) {
    if (g)
      for (int r = 0; r < 7; ++r)
        for (int col = 0; col < 5; ++col)
          if (g->rows[r] & (16 >> col))
            for (int dy = 0; dy < kScale; ++dy)
              for (int dx = 0; dx < kScale; ++dx) {
                int px = x + col * kScale + dx, py = y0 + r * kScale + dy;
                if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                uint8_t* d = &img.pixels[(size_t(py) * img.width + px) * 3];
                d[0] = d[1] = d[2] = 0;
              }
    x += kAdvance;
  }
}

}  // namespace

RgbImage render_legend(const FalseColorTable& table, FalseColorQuantity q) {
  const int row = 24, swatch = 40, title_h = 7 * kScale + 10;
  const std::string title = quantity_title(q);
  std::vector<std::string> labels;
  int label_w = 0;
  for (double lower : table.lower) {
    labels.push_back(readable_value(lower, q));
    label_w = std::max(label_w, text_width(labels.back()));
  }
  RgbImage img;
  img.width = std::max(4 + swatch + 12 + label_w, 4 + text_width(title)) + 8;
  img.height = title_h + int(table.colors.size()) * row + 8;
  img.pixels.assign(size_t(img.width) * img.height * 3, 255);
  draw_text(img, 4, 4, title);
  // Highest band at the top, as on a scale; each labelled with its lower bound.
  for (size_t i = 0; i < table.colors.size(); ++i) {
    int y = title_h + int(table.colors.size() - 1 - i) * row;
    for (int yy = y; yy < y + row; ++yy)
      for (int xx = 4; xx < 4 + swatch; ++xx) {
        uint8_t* d = &img.pixels[(size_t(yy) * img.width + xx) * 3];
        d[0] = table.colors[i].r; d[1] = table.colors[i].g; d[2] = table.colors[i].b;
      }
    draw_text(img, swatch + 12, y + row - 7 * kScale - 2, labels[i]);
  }
  return img;
}

}  // namespace lumitex
