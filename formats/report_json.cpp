#include "formats/report_json.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

namespace lumitex {

using nlohmann::ordered_json;

std::string report_to_json(const BakedScene& b, const ExportSettings& st, const ReportFiles& files) {
  const Report& r = b.report;
  ordered_json j;
  j["lumitex_version"] = "0.1.0";
  j["input"] = r.input;
  j["input_primitives"] = r.input_primitives;
  j["input_triangles"] = r.input_triangles;
  j["illumination_noise"] = {{"primitives_with_standard_error", r.primitives_with_noise},
                             {"detail_beyond_standard_errors", kNoiseSigmas}};
  j["output_triangles"] = r.output_triangles;
  j["output_vertices"] = r.output_vertices;
  if (r.simplified) {
    const SimplifyStats& s = r.simplify;
    j["simplification"] = {{"triangles_in", s.triangles_in}, {"triangles_after_planar", s.triangles_planar},
                           {"triangles_out", s.triangles_out}, {"vertices_in", s.vertices_in}, {"vertices_out", s.vertices_out},
                           {"planar_regions", s.regions}, {"curved_groups_simplified", s.curved_groups},
                           {"largest_planar_deviation_m", s.planar_deviation_m},
                           {"largest_curved_deviation_m", s.curved_deviation_m},
                           {"curved_tolerance_m", s.tolerance_m > 0 ? ordered_json(s.tolerance_m) : ordered_json("automatic")},
                           {"seconds", {{"planar", s.seconds_planar}, {"curved", s.seconds_curved}}}};
  } else {
    j["simplification"] = nullptr;
  }
  j["degenerate_triangles"] = {{"in_space", r.degenerate_in_space}, {"in_uv", r.degenerate_in_uv}};
  j["charts"] = {{"total", r.charts}, {"from_texcoord_1", r.charts_from_uv1}, {"generated", r.charts_generated},
                 {"back_sides", r.charts_back}, {"split_to_fit_atlas", r.charts_split_to_fit}, {"split_for_detail", r.charts_split_for_detail},
                 {"growth_stopped_by_overlap", r.chart_overlap_splits}, {"collapsed_to_one_texel", r.charts_collapsed}};
  j["texel_density_texels_per_metre"] = {
      {"chosen", {{"min", r.density.min}, {"median", r.density.median}, {"max", r.density.max}}},
      {"wanted", {{"min", r.wanted_density.min}, {"median", r.wanted_density.median}, {"max", r.wanted_density.max}}},
      {"bounds", {{"min", st.density.min_texels_per_metre}, {"max", st.density.max_texels_per_metre}}},
      {"detail_tolerance_display_units", st.density.tolerance},
      {"texture_oversampling", st.density.texture_oversampling},
      {"clamped_to_maximum", r.clamped_to_maximum},
      {"clamped_to_atlas", r.clamped_to_atlas}};
  ordered_json atl = ordered_json::array();
  for (size_t a = 0; a < r.atlas_sizes.size(); ++a)
    atl.push_back({{"file", a < files.atlases.size() ? files.atlases[a] : ""}, {"size", r.atlas_sizes[a]},
                   {"utilisation", r.atlas_utilisation[a]}});
  j["atlases"] = {{"count", r.atlas_sizes.size()}, {"max_size", st.pack.atlas_size}, {"gutter_texels", st.pack.gutter}, {"mip_levels_limit", st.pack.mip_levels},
                  {"mip_min_chart_texels", kMipMinTexels}, {"charts_by_mip_level", r.charts_by_mip_level},
                  {"chart_colors", st.chart_colors},
                  {"utilisation", r.utilisation}, {"image_format", files.image_format},
                  {"png_compression_level", files.png_compression_level}, {"images", atl}};
  ordered_json outputs = ordered_json::object();
  if (!files.vrml.empty())
    outputs["vrml"] = {{"file", files.vrml}, {"triangles", files.vrml_stats.triangles}, {"coordinates", files.vrml_stats.coordinates},
                       {"texture_coordinates", files.vrml_stats.texture_coordinates},
                       {"position_decimals", files.vrml_stats.position_decimals}, {"texcoord_decimals", files.vrml_stats.uv_decimals}};
  if (!files.gltf.empty()) {
    const GltfWriteStats& g = files.gltf_stats;
    ordered_json gj = {{"file", files.gltf}, {"triangles", g.triangles}, {"vertices", g.vertices}, {"draco", files.draco}};
    if (files.draco)
      gj["quantization"] = {{"position_bits", g.position_bits}, {"texcoord_bits", g.uv_bits},
                            {"position_tolerance_m", g.position_tolerance_m}, {"texcoord_tolerance_texels", g.uv_tolerance_texels},
                            {"worst_position_error_m", g.worst_position_error_m},
                            {"worst_texcoord_error_texels", g.worst_uv_error_texels},
                            {"measured", "by decoding the written Draco data"}};
    outputs["gltf"] = gj;
  }
  if (!files.lightmap_scene.empty()) outputs["lightmap_scene"] = {{"file", files.lightmap_scene}};
  if (!files.baseline.empty())
    outputs["vertex_color_baseline"] = {{"file", files.baseline}, {"triangles", files.baseline_stats.triangles},
                                        {"vertices", files.baseline_stats.vertices}};
  ordered_json bytes = ordered_json::object();
  // By name: the atlases are recorded as their workers finish them, in no fixed order.
  std::vector<std::pair<std::string, uint64_t>> by_name = files.bytes;
  std::sort(by_name.begin(), by_name.end());
  for (const auto& kv : by_name) bytes[kv.first] = kv.second;
  outputs["bytes"] = bytes;
  j["outputs"] = outputs;
  j["texels"] = {{"baked", r.texels_baked()}, {"centre_inside_triangle", r.texels_owned},
                 {"shifted_to_nearest_side", r.texels_edge}, {"claimed_twice", r.texels_overlapping},
                 {"clipped_share", r.clipped_share}};
  const ToneMapper& t = b.mapping.tone;
  ordered_json tone = {{"operator", to_string(t.op)}, {"log_average_nits", t.log_average_nits}};
  switch (t.op) {
    case ToneOperator::Reinhard: tone["key"] = t.key; tone["white_nits"] = t.white_nits; tone["scale_per_nit"] = t.scale; break;
    case ToneOperator::Ward: tone["display_max_nits"] = t.display_max_nits; tone["scale_factor"] = t.ward_sf;
                             tone["scale_per_nit"] = t.scale; break;
    case ToneOperator::Linear: case ToneOperator::Aces: tone["exposure_per_nit"] = t.scale; tone["scale_per_nit"] = t.scale; break;
  }
  tone["output"] = "display-linear, sRGB transfer curve, 8 bits, 4x4 ordered dither";
  j["tone_mapping"] = tone;
  if (b.mapping.false_color) {
    ordered_json bands = ordered_json::array();
    for (size_t i = 0; i < b.mapping.table.lower.size(); ++i) {
      const auto& c = b.mapping.table.colors[i];
      bands.push_back({{"from", b.mapping.table.lower[i]}, {"label", readable_value(b.mapping.table.lower[i], b.false_color)},
                       {"rgb", {c.r, c.g, c.b}}});
    }
    j["false_color"] = {{"quantity", to_string(b.false_color)},
                        {"unit", b.false_color == FalseColorQuantity::Illuminance ? "lux" : "nits"},
                        {"unit_symbol", unit_symbol(b.false_color)}, {"title", quantity_title(b.false_color)},
                        {"legend", files.legend}, {"bands", bands}};
  }
  const SceneStats& s = b.stats;
  j["scene_statistics"] = {{"area_m2", s.area_m2}, {"samples", s.samples}, {"log_average_nits", s.log_average_nits},
                           {"max_nits", s.max_nits}, {"max_lux", s.max_lux},
                           {"luminance_percentiles_nits", {{"p1", s.luminance_percentiles_nits[0]}, {"p5", s.luminance_percentiles_nits[1]},
                                                           {"p50", s.luminance_percentiles_nits[2]}, {"p95", s.luminance_percentiles_nits[3]},
                                                           {"p99", s.luminance_percentiles_nits[4]}}},
                           {"illuminance_percentiles_lux", {{"p1", s.illuminance_percentiles_lux[0]}, {"p5", s.illuminance_percentiles_lux[1]},
                                                            {"p50", s.illuminance_percentiles_lux[2]}, {"p95", s.illuminance_percentiles_lux[3]},
                                                            {"p99", s.illuminance_percentiles_lux[4]}}}};
  j["units"] = {{"length", "metre"}, {"illuminance", "lux"}, {"luminance", "cd/m2 (nits)"}};
  j["warnings"] = r.warnings;
  // Stages in order; entries marked "within" or "concurrent" overlap others, so
  // the whole run's wall clock ("total_wall", when the caller measured it) is
  // not their sum.
  ordered_json tm = ordered_json::object();
  for (const auto& kv : r.timings_s) tm[kv.first] = kv.second;
  j["timings_s"] = tm;
  return j.dump(2) + "\n";
}

StatusOr<DisplayMapping> display_mapping_from_report(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open the report");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return Status::error(path + ": not a JSON report");
  auto bad = [&](const std::string& what) { return Status::error(path + ": " + what + " (is this a lumitex report?)"); };
  DisplayMapping m;
  if (j.contains("false_color")) {
    const nlohmann::json& fc = j["false_color"];
    if (!fc.contains("bands") || !fc["bands"].is_array() || fc["bands"].empty()) return bad("false_color.bands missing");
    if (fc.value("quantity", "") != "luminance")
      return bad("false colour of " + fc.value("quantity", std::string("?")) +
                 " cannot be applied to an image (an image holds luminance only)");
    for (const auto& band : fc["bands"]) {
      if (!band.contains("from") || !band["from"].is_number() || !band.contains("rgb") || band["rgb"].size() != 3)
        return bad("false_color.bands has a malformed band");
      m.table.lower.push_back(band["from"].get<double>());
      m.table.colors.push_back(glm::u8vec3(band["rgb"][0].get<int>(), band["rgb"][1].get<int>(), band["rgb"][2].get<int>()));
    }
    m.false_color = true;
    return m;
  }
  if (!j.contains("tone_mapping") || !j["tone_mapping"].is_object()) return bad("no tone_mapping section");
  const nlohmann::json& t = j["tone_mapping"];
  if (!t.contains("operator") || !t["operator"].is_string() || !parse_tone_operator(t["operator"].get<std::string>(), &m.tone.op))
    return bad("tone_mapping.operator missing or unknown");
  if (!t.contains("scale_per_nit") || !t["scale_per_nit"].is_number() || !(t["scale_per_nit"].get<double>() > 0))
    return bad("tone_mapping.scale_per_nit missing or not positive");
  m.tone.scale = t["scale_per_nit"].get<double>();
  if (t.contains("log_average_nits") && t["log_average_nits"].is_number()) m.tone.log_average_nits = t["log_average_nits"].get<double>();
  if (t.contains("key") && t["key"].is_number()) m.tone.key = t["key"].get<double>();
  if (t.contains("display_max_nits") && t["display_max_nits"].is_number()) m.tone.display_max_nits = t["display_max_nits"].get<double>();
  if (t.contains("scale_factor") && t["scale_factor"].is_number()) m.tone.ward_sf = t["scale_factor"].get<double>();
  if (m.tone.op == ToneOperator::Reinhard) {
    if (!t.contains("white_nits")) return bad("tone_mapping.white_nits missing");
    // JSON has no infinity: a disabled white point is written as null.
    m.tone.white_nits = t["white_nits"].is_number() ? t["white_nits"].get<double>() : std::numeric_limits<double>::infinity();
    if (!(m.tone.white_nits > 0)) return bad("tone_mapping.white_nits not positive");
  }
  return m;
}

}  // namespace lumitex
