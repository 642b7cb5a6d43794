// The exact error of an export (`lumitex measure`): at points spread over every
// visible surface, area-weighted and deterministic, the display value the
// paper's Figure 2 would show (illuminance interpolated from the illumination
// map, or given by analytic lights; ordinary textures sampled at the point; the
// luminance formula; the export's own tone mapping, without dither) against the
// value an output shows there (its texture sampled bilinearly at the texture
// coordinates as written, decoded to linear, times its vertex colour if any, as
// a glTF or VRML viewer computes an unlit surface).
#pragma once
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "exporter/bake.h"
#include "exporter/charts.h"
#include "exporter/scene.h"

namespace lumitex {

// What one output shows, as triangles in world space (read back from its file).
struct ShownTriangle {
  glm::dvec3 p[3];
  glm::vec2 uv[3]{};           // glTF convention ((0,0) top-left)
  glm::vec3 color[3]{glm::vec3(1.0f), glm::vec3(1.0f), glm::vec3(1.0f)};  // linear factor (COLOR_0 x baseColorFactor)
  int texture = -1;            // into ShownScene::textures, or none
};
struct ShownScene {
  std::string name;             // "gltf", "vrml", "vertex_color_baseline"
  std::vector<ShownTriangle> triangles;
  std::vector<Texture> textures;  // linear RGBA (decoded from sRGB), wrap modes as the file says
};

// Point lights and spots with a smooth cone, plus a uniform ambient term, as
// examples/generate.py writes them to lights.json (no shadows: the examples
// have no occluders).
struct AnalyticLight {
  bool spot = false;
  glm::dvec3 position{0.0}, direction{0.0, -1.0, 0.0};
  double intensity_cd = 0.0;
  double cos_inner = 1.0, cos_outer = 1.0;
};
struct AnalyticLights {
  double ambient_lux = 0.0;
  std::vector<AnalyticLight> lights;
  double illuminance(const glm::dvec3& p, const glm::dvec3& n) const;  // lux on the side n faces
};

struct MeasureSettings {
  size_t samples = 200000;                 // points over the visible surface (both sides where shown)
  double spot_threshold = 0.9;             // bright spot: exact tone-mapped luminance above this
  const AnalyticLights* analytic = nullptr; // also measure against these
  double surface_tolerance_m = 0.0;        // a point is shown by the nearest output surface within this; 0: diagonal / 1000
};

struct ErrorStats {
  size_t points = 0;
  double mean = 0, p99 = 0, max = 0;   // absolute error, 8-bit display levels, largest channel per point
  double de_mean = 0, de_p95 = 0;      // CIEDE2000
};
struct OutputErrors {
  std::string name;
  size_t unmatched = 0;           // sample points with no shown surface facing their way within the tolerance
  ErrorStats all, spot;
  ErrorStats all_analytic, spot_analytic;  // against the analytic light, when given
};
struct MeasureResult {
  size_t points = 0, spot_points = 0;
  double area_m2 = 0.0;
  double surface_tolerance_m = 0.0;  // the tolerance used
  std::vector<OutputErrors> outputs;
  ErrorStats imap_vs_analytic, imap_vs_analytic_spot;  // the illumination map's own error
  bool analytic = false;
};

MeasureResult measure_errors(const Scene& scene, const DisplayMapping& mapping, const std::vector<ShownScene>& shown,
                             const MeasureSettings& settings);

// CIEDE2000 between two sRGB-encoded colours given in 8-bit units (floats).
double ciede2000_srgb(const glm::dvec3& a, const glm::dvec3& b);
double ciede2000_lab(const glm::dvec3& lab1, const glm::dvec3& lab2);  // CIELAB (L*, a*, b*)

}  // namespace lumitex
