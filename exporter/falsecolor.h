// False colour (colour contours, paper 2.3): CIE Y of the luminance (nits) or of
// the illuminance on the visible side (lux), mapped through a table of ranges.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/tonemap.h"

namespace lumitex {

enum class FalseColorQuantity { None, Luminance, Illuminance };
const char* to_string(FalseColorQuantity q);

// Band i covers [lower[i], lower[i+1]) and shows colors[i]; values below lower[0]
// take the first band and values from lower.back() up the last.
struct FalseColorTable {
  std::vector<double> lower;           // ascending, same size as colors
  std::vector<glm::u8vec3> colors;     // sRGB 8-bit
  size_t band_of(double y) const;      // index of the band that shows y
  bool empty() const { return lower.empty(); }
};

// Ten logarithmic bands from the decade below the scene's 1st percentile to the
// decade above its maximum (of the chosen quantity).
FalseColorTable default_false_color_table(const SceneStats& stats, FalseColorQuantity q);

// The unit's symbol ("lx", "cd/m²", UTF-8), a value in it as a person reads it
// (three significant digits and an SI prefix: 5010 lx is "5.01 klx"), and the
// legend's title ("Illuminance (lx)").
const char* unit_symbol(FalseColorQuantity q);
std::string readable_value(double v, FalseColorQuantity q);
std::string quantity_title(FalseColorQuantity q);

// An RGB 8-bit picture of the table: its title, one swatch per band, labelled
// with its lower bound as readable_value() writes it, drawn with a small
// built-in 5 x 7 font (no font files needed).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // RGB, row-major, top row first
};
RgbImage render_legend(const FalseColorTable& table, FalseColorQuantity q);

}  // namespace lumitex
