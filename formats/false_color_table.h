// The user's false-colour table (--false-color-table FILE): one band a line,
//   LOWER_BOUND  R G B        (R, G, B in 0..255; LOWER_BOUND in nits or lux)
// ascending bounds; '#' starts a comment. Values below the first bound take the
// first band's colour.
#pragma once
#include <string>

#include "exporter/falsecolor.h"
#include "exporter/status.h"

namespace lumitex {

StatusOr<FalseColorTable> read_false_color_table(const std::string& path);
StatusOr<FalseColorTable> parse_false_color_table(const std::string& text, const std::string& name);

}  // namespace lumitex
