// A reader of the VRML97 subset lumitex writes (`lumitex measure` reads the
// file back as a viewer would; the tests check the writer with it): Shapes with
// an ImageTexture url and an IndexedFaceSet (coord, texCoord, coordIndex,
// texCoordIndex, solid, ccw), inside the one Transform's translation, plus the
// header facts the tests check (headlight, Material/Color/Normal nodes,
// Viewpoints). Not a general VRML parser: no DEF/USE, PROTO or nested
// Transforms.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/status.h"

namespace lumitex {

struct VrmlShape {
  std::string url;
  bool solid = false, ccw = false, repeat_s = true, repeat_t = true;
  std::vector<glm::dvec3> coords;
  std::vector<glm::dvec2> texcoords;  // VRML's (s, t): t up
  std::vector<int> coord_index, tex_index;
};

struct VrmlFile {
  std::string header;
  glm::dvec3 translation{0.0};
  bool headlight = true, has_material = false, has_color = false, has_normal = false;
  int viewpoints = 0;
  std::vector<VrmlShape> shapes;
};

// Parses VRML text; the error names what was malformed.
StatusOr<VrmlFile> parse_vrml(const std::string& text, const std::string& name = "VRML");
// Reads a .wrl, or a gzip-compressed .wrz / .wrl.gz (told by content).
StatusOr<VrmlFile> read_vrml(const std::string& path);

}  // namespace lumitex
