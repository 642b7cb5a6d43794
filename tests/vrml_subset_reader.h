// A reader of the VRML97 subset lumitex writes, for tests: Shapes with an
// ImageTexture url and an IndexedFaceSet (coord, texCoord, coordIndex,
// texCoordIndex), inside the one Transform's translation.
#pragma once
#include <cctype>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace lumitex::test {

struct VrmlShape {
  std::string url;
  bool solid = false, ccw = false, repeat_s = true, repeat_t = true;
  std::vector<glm::dvec3> coords;
  std::vector<glm::dvec2> texcoords;
  std::vector<int> coord_index, tex_index;
};

struct VrmlFile {
  std::string header;
  glm::dvec3 translation{0.0};
  bool headlight = true, has_material = false, has_color = false, has_normal = false;
  int viewpoints = 0;
  std::vector<VrmlShape> shapes;
  std::string error;
};

inline VrmlFile parse_vrml_subset(const std::string& text) {
  VrmlFile f;
  size_t nl = text.find('\n');
  f.header = text.substr(0, nl);
  // Tokens: words, numbers, quoted strings, braces and brackets; comments dropped.
  std::vector<std::string> tok;
  for (size_t i = nl; i < text.size();) {
    char c = text[i];
    if (c == '#') { while (i < text.size() && text[i] != '\n') ++i; continue; }
    if (std::isspace((unsigned char)c) || c == ',') { ++i; continue; }
    if (c == '{' || c == '}' || c == '[' || c == ']') { tok.push_back(std::string(1, c)); ++i; continue; }
    if (c == '"') {
      size_t j = i + 1;
      std::string s;
      while (j < text.size() && text[j] != '"') { if (text[j] == '\\') ++j; s += text[j++]; }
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
  auto numbers_until_bracket = [&](size_t& i) {
    std::vector<double> v;
    if (tok[i] != "[") { f.error = "expected ["; return v; }
    for (++i; i < tok.size() && tok[i] != "]"; ++i) v.push_back(std::stod(tok[i]));
    ++i;
    return v;
  };
  VrmlShape* shape = nullptr;
  for (size_t i = 0; i < tok.size(); ++i) {
    const std::string& t = tok[i];
    if (t == "Shape") { f.shapes.emplace_back(); shape = &f.shapes.back(); }
    else if (t == "Material") f.has_material = true;
    else if (t == "Color") f.has_color = true;
    else if (t == "Normal") f.has_normal = true;
    else if (t == "Viewpoint") ++f.viewpoints;
    else if (t == "headlight") f.headlight = tok[i + 1] == "TRUE";
    else if (t == "translation" && !shape) f.translation = {std::stod(tok[i + 1]), std::stod(tok[i + 2]), std::stod(tok[i + 3])};
    else if (shape && t == "url") shape->url = tok[i + 1].substr(1);
    else if (shape && t == "repeatS") shape->repeat_s = tok[i + 1] == "TRUE";
    else if (shape && t == "repeatT") shape->repeat_t = tok[i + 1] == "TRUE";
    else if (shape && t == "solid") shape->solid = tok[i + 1] == "TRUE";
    else if (shape && t == "ccw") shape->ccw = tok[i + 1] == "TRUE";
    else if (shape && (t == "Coordinate" || t == "TextureCoordinate")) {
      i += 3;  // Name { point [  -> at the bracket
      std::vector<double> v = numbers_until_bracket(i);
      if (t == "Coordinate") for (size_t k = 0; k + 2 < v.size(); k += 3) shape->coords.push_back({v[k], v[k + 1], v[k + 2]});
      else for (size_t k = 0; k + 1 < v.size(); k += 2) shape->texcoords.push_back({v[k], v[k + 1]});
      --i;
    } else if (shape && (t == "coordIndex" || t == "texCoordIndex")) {
      ++i;
      std::vector<double> v = numbers_until_bracket(i);
      --i;
      std::vector<int>& out = t == "coordIndex" ? shape->coord_index : shape->tex_index;
      for (double x : v) out.push_back(int(x));
    }
  }
  return f;
}

}  // namespace lumitex::test
