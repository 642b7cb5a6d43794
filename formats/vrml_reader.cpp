#include "formats/vrml_reader.h"

#include <cmath>
#include <cstdio>

#include <zlib.h>

#include <cctype>
#include <cstdlib>

namespace lumitex {

namespace {

bool to_number(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return !s.empty() && end && *end == '\0';
}

}  // namespace

StatusOr<VrmlFile> parse_vrml(const std::string& text, const std::string& name) {
  VrmlFile f;
  size_t nl = text.find('\n');
  f.header = text.substr(0, nl);
  if (f.header.rfind("#VRML V2.0", 0) != 0) return Status::error(name + ": not a VRML97 file (header '" + f.header.substr(0, 40) + "')");
  // Tokens: words, numbers, quoted strings, braces and brackets; comments dropped.
  std::vector<std::string> tok;
  for (size_t i = nl == std::string::npos ? text.size() : nl; i < text.size();) {
    char c = text[i];
    if (c == '#') { while (i < text.size() && text[i] != '\n') ++i; continue; }
    if (std::isspace((unsigned char)c) || c == ',') { ++i; continue; }
    if (c == '{' || c == '}' || c == '[' || c == ']') { tok.push_back(std::string(1, c)); ++i; continue; }
    if (c == '"') {
      size_t j = i + 1;
      std::string s;
      while (j < text.size() && text[j] != '"') {
        if (text[j] == '\\' && j + 1 < text.size()) ++j;
        s += text[j++];
      }
      if (j >= text.size()) return Status::error(name + ": unterminated string");
      tok.push_back("\"" + s);
      i = j + 1;
      continue;
    }
    size_t j = i;
    while (j < text.size() && !std::isspace((unsigned char)text[j]) && text[j] != ',' && text[j] != '{' && text[j] != '}' &&
           text[j] != '[' && text[j] != ']')
      ++j;
    tok.push_back(text.substr(i, j - i));
    i = j;
  }
  auto at = [&](size_t i) -> const std::string& {
    static const std::string none;
    return i < tok.size() ? tok[i] : none;
  };
  // A bracketed list of numbers starting at tok[i] == "["; i ends past "]".
  auto numbers = [&](size_t& i, std::vector<double>* v, const std::string& what) -> Status {
    if (at(i) != "[") return Status::error(name + ": " + what + " expects [");
    for (++i; i < tok.size() && tok[i] != "]"; ++i) {
      double x;
      if (!to_number(tok[i], &x)) return Status::error(name + ": " + what + " holds '" + tok[i] + "', not a number");
      v->push_back(x);
    }
    if (i >= tok.size()) return Status::error(name + ": " + what + " is not closed");
    ++i;
    return Status();
  };
  VrmlShape* shape = nullptr;
  for (size_t i = 0; i < tok.size(); ++i) {
    const std::string& t = tok[i];
    if (t == "Shape") { f.shapes.emplace_back(); shape = &f.shapes.back(); }
    else if (t == "Material") f.has_material = true;
    else if (t == "Color") f.has_color = true;
    else if (t == "Normal") f.has_normal = true;
    else if (t == "Viewpoint") ++f.viewpoints;
    else if (t == "headlight") f.headlight = at(i + 1) == "TRUE";
    else if (t == "translation" && !shape) {
      for (int k = 0; k < 3; ++k)
        if (!to_number(at(i + 1 + k), &f.translation[k])) return Status::error(name + ": Transform translation is not 3 numbers");
    }
    else if (shape && t == "url") {
      if (at(i + 1).empty() || at(i + 1)[0] != '"') return Status::error(name + ": ImageTexture url is not a string");
      shape->url = at(i + 1).substr(1);
    }
    else if (shape && t == "repeatS") shape->repeat_s = at(i + 1) == "TRUE";
    else if (shape && t == "repeatT") shape->repeat_t = at(i + 1) == "TRUE";
    else if (shape && t == "solid") shape->solid = at(i + 1) == "TRUE";
    else if (shape && t == "ccw") shape->ccw = at(i + 1) == "TRUE";
    else if (shape && (t == "Coordinate" || t == "TextureCoordinate")) {
      if (at(i + 1) != "{" || at(i + 2) != "point") return Status::error(name + ": " + t + " without point");
      i += 3;
      std::vector<double> v;
      LUMITEX_RETURN_IF_ERROR(numbers(i, &v, t + " point"));
      if (t == "Coordinate") {
        if (v.size() % 3) return Status::error(name + ": Coordinate point count is not a multiple of 3");
        for (size_t k = 0; k + 2 < v.size(); k += 3) shape->coords.push_back({v[k], v[k + 1], v[k + 2]});
      } else {
        if (v.size() % 2) return Status::error(name + ": TextureCoordinate point count is not a multiple of 2");
        for (size_t k = 0; k + 1 < v.size(); k += 2) shape->texcoords.push_back({v[k], v[k + 1]});
      }
      --i;
    } else if (shape && (t == "coordIndex" || t == "texCoordIndex")) {
      ++i;
      std::vector<double> v;
      LUMITEX_RETURN_IF_ERROR(numbers(i, &v, t));
      --i;
      std::vector<int>& out = t == "coordIndex" ? shape->coord_index : shape->tex_index;
      for (double x : v) {
        // Checked before the conversion (fuzz_vrml_reader, UBSan: 1.9e66 does not fit an int).
        if (!(x >= -1.0 && x <= 2147483647.0 && x == std::floor(x))) {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%g", x);
          return Status::error(name + ": " + t + " holds " + buf + ", not an index (a whole number from -1)");
        }
        out.push_back(int(x));
      }
    }
  }
  for (const VrmlShape& s : f.shapes) {
    for (int k : s.coord_index)
      if (k < -1 || k >= int(s.coords.size())) return Status::error(name + ": coordIndex " + std::to_string(k) + " out of range");
    for (int k : s.tex_index)
      if (k < -1 || k >= int(s.texcoords.size())) return Status::error(name + ": texCoordIndex " + std::to_string(k) + " out of range");
  }
  return f;
}

StatusOr<VrmlFile> read_vrml(const std::string& path) {
  // gzread reads plain files as they are, so .wrl and .wrz take one path.
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) return Status::error(path + ": cannot open");
  std::string text;
  char buf[1 << 16];
  int n;
  while ((n = gzread(gz, buf, sizeof buf)) > 0) text.append(buf, size_t(n));
  bool failed = n < 0;
  gzclose(gz);
  if (failed) return Status::error(path + ": cannot read (corrupt gzip?)");
  return parse_vrml(text, path);
}

}  // namespace lumitex
