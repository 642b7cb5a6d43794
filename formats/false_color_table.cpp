#include "formats/false_color_table.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace lumitex {

StatusOr<FalseColorTable> parse_false_color_table(const std::string& text, const std::string& name) {
  FalseColorTable t;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    double lower;
    if (!(ls >> lower)) {
      std::string rest;
      if (std::istringstream(line) >> rest) return Status::error(name + ":" + std::to_string(lineno) + ": expected 'LOWER_BOUND R G B'");
      continue;
    }
    int r, g, b;
    std::string extra;
    if (!(ls >> r >> g >> b) || (ls >> extra))
      return Status::error(name + ":" + std::to_string(lineno) + ": expected 'LOWER_BOUND R G B'");
    if (r < 0 || r > 255 || g < 0 || g > 255 || b < 0 || b > 255)
      return Status::error(name + ":" + std::to_string(lineno) + ": colour components must be 0..255");
    if (!std::isfinite(lower) || lower < 0) return Status::error(name + ":" + std::to_string(lineno) + ": the bound must be a finite number >= 0");
    if (!t.lower.empty() && !(lower > t.lower.back()))
      return Status::error(name + ":" + std::to_string(lineno) + ": bounds must increase");
    t.lower.push_back(lower);
    t.colors.emplace_back(uint8_t(r), uint8_t(g), uint8_t(b));
  }
  if (t.lower.empty()) return Status::error(name + ": no bands");
  return t;
}

StatusOr<FalseColorTable> read_false_color_table(const std::string& path) {
  std::ifstream f(path);
  if (!f) return Status::error(path + ": cannot be opened");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_false_color_table(ss.str(), path);
}

}  // namespace lumitex
