// The report, as JSON (OUT/<stem>.report.json).
#pragma once
#include <string>

#include "exporter/bake.h"
#include "exporter/pipeline.h"
#include "exporter/status.h"
#include "formats/baseline_writer.h"
#include "formats/gltf_writer.h"
#include "formats/vrml_writer.h"

namespace lumitex {

struct ReportFiles {
  std::vector<std::string> atlases;  // file names, relative to the output folder
  std::string legend;                // false-colour legend, or empty
  int png_compression_level = 0;
  std::string image_format = "png";
  std::vector<std::pair<std::string, uint64_t>> bytes;  // every output but the report, with its size
  std::string vrml, gltf, baseline;                     // file names, empty if not written
  VrmlWriteStats vrml_stats;
  GltfWriteStats gltf_stats;
  bool draco = false;
  BaselineStats baseline_stats;
  std::string lightmap_scene;        // --lightmap-scene, or empty
};

// The whole report as a JSON document (pretty-printed, keys in a fixed order).
std::string report_to_json(const BakedScene& baked, const ExportSettings& settings, const ReportFiles& files);

// The display mapping an export used, read back from its report: the tone
// mapper's resolved parameters, or the false-colour bands. The error names the
// report and the missing or malformed field.
StatusOr<DisplayMapping> display_mapping_from_report(const std::string& report_path);

}  // namespace lumitex
