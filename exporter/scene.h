// The engine's input: a lit scene flattened to world space. Filled by a reader in
// formats/ (glTF today); nothing here knows a file format.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/status.h"

namespace lumitex {

enum class Wrap { Repeat, ClampToEdge, MirroredRepeat };

// One mip level of a texture, linear RGBA float (colour channels decoded from
// sRGB where the texture holds colour).
struct TextureLevel {
  int width = 0, height = 0;
  std::vector<glm::vec4> texels;  // row-major, row 0 at v = 0 (the image's top)
};

struct Texture {
  std::string name;                  // for messages: URI or image name
  std::vector<TextureLevel> levels;  // the mip chain from level first_level on; built by build_mips() (empty once bake_scene_freeing_textures has freed it)
  Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
  // The source image's own size and the mip level levels[0] holds: levels finer
  // than the densest chart can reach are dropped when read (drop_finer_levels),
  // and every level of detail is counted from the source image.
  // (0: levels[0] is the source image.)
  int source_width = 0, source_height = 0;
  int first_level = 0;
  int width() const { return source_width > 0 ? source_width : levels.empty() ? 0 : levels[0].width; }
  int height() const { return source_height > 0 ? source_height : levels.empty() ? 0 : levels[0].height; }
};

// Builds the box-filtered mip chain from levels[0] (the source image) and sets
// the source size.
void build_mips(Texture& texture);
// One step of that chain: each texel the mean of a 2 x 2 block (odd edges folded
// in). Rows of an even-sized level halve independently of the others, so a
// band of 2^k rows halved k times gives that row of level k, the same floats
// (decode_image builds a PNG's first kept level that way).
TextureLevel halve_level(const TextureLevel& level);
// One texel of halve_level: the box filter's sum of a 2x2 block (top left, top
// right, bottom left, bottom right, in that order) over 4. Whatever halves a
// level (decode_image's bands too) goes through this, so the floats agree.
inline glm::vec4 box_average(const glm::vec4& a, const glm::vec4& b, const glm::vec4& c, const glm::vec4& d) {
  glm::vec4 sum(0.0f);
  sum += a;
  sum += b;
  sum += c;
  sum += d;
  return sum / 4.0f;
}

// Frees the levels finer than source level `level` (at most the coarsest).
void drop_finer_levels(Texture& texture, int level);

// The paper's optical parameters (section 2), as DESIGN.md maps glTF onto them.
struct Material {
  std::string name;
  glm::vec3 color{1.0f};             // linear RGB in [0,1]
  int color_texture = -1;            // index into Scene::textures; RGB, multiplies color
  float kd = 1.0f;                   // diffuse reflection coefficient
  float ktd = 0.0f;                  // diffuse transmission coefficient
  int ktd_texture = -1;              // alpha channel multiplies ktd (KHR_materials_diffuse_transmission)
  bool kd_from_ktd = true;           // kd = 1 - ktd(texel) when the input gave no kd
  glm::vec3 self_lum_nits{0.0f};     // SelfLum in cd/m^2
  int self_lum_texture = -1;         // RGB, multiplies self_lum_nits
  bool double_sided = false;         // the back side is visible and gets its own texels
  bool textured() const { return color_texture >= 0 || ktd_texture >= 0 || self_lum_texture >= 0; }
};

// One primitive of one node, in world space, triangles only.
struct Primitive {
  std::string mesh_name;   // for messages and output names
  int mesh = -1;           // index of the source mesh
  int primitive = -1;      // index within the source mesh
  int node = -1;           // index into Scene::nodes
  int material = -1;       // index into Scene::materials (always valid after reading)
  std::vector<glm::dvec3> positions_m;         // world space, metres
  std::vector<glm::vec2> uv0;                  // TEXCOORD_0, empty if absent
  std::vector<glm::vec2> uv1;                  // TEXCOORD_1 (user lightmap UVs), empty if absent
  std::vector<glm::vec3> illuminance_front_lux;  // linear RGB, the CCW normal's side
  std::vector<glm::vec3> illuminance_back_lux;   // linear RGB, the other side (zeros if absent)
  // Optional: the Monte-Carlo standard error of each vertex's illuminance, lux
  // (_ILLUMINANCE_FRONT_SIGMA / _BACK_SIGMA). Empty: unknown, taken as exact. The
  // density rule counts no difference within this noise as detail.
  std::vector<glm::vec3> illuminance_front_sigma_lux, illuminance_back_sigma_lux;
  std::vector<uint32_t> indices;               // 3 per triangle, counter-clockwise = front
  std::vector<glm::vec3> color0;               // COLOR_0 (linear RGB), read only for `measure`
  size_t triangle_count() const { return indices.size() / 3; }
};

struct Node {
  std::string name;
};

struct Camera {
  std::string name;
  int node = -1;
  glm::dmat4 world{1.0};   // camera-to-world
  bool perspective = true;
  double yfov_rad = 0.8, aspect = 0.0, znear = 0.1, zfar = 0.0;  // aspect/zfar 0: unset
  double xmag = 1.0, ymag = 1.0;
};

struct Scene {
  std::string source;  // input path, for messages and provenance
  std::vector<std::string> input_files;  // every file the reader read (never written to)
  std::vector<Texture> textures;
  std::vector<Material> materials;
  std::vector<Node> nodes;
  std::vector<Primitive> primitives;
  std::vector<Camera> cameras;
  std::vector<std::string> warnings;  // the reader's warnings (skipped points, specular materials, ...)
  size_t triangle_count() const;
};

// Checks the invariants the engine relies on (sizes agree, indices in range,
// finite non-negative illuminance, materials and textures exist). Readers call it
// last; tests that build scenes by hand call it too.
Status validate_scene(const Scene& scene);

}  // namespace lumitex
