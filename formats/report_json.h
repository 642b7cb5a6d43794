// The report, as JSON (OUT/<stem>.report.json).
#pragma once
#include <string>

#include "exporter/pipeline.h"

namespace lumitex {

struct ReportFiles {
  std::vector<std::string> atlases;  // file names, relative to the output folder
  std::string legend;                // false-colour legend, or empty
  int png_compression_level = 0;
};

// The whole report as a JSON document (pretty-printed, keys in a fixed order).
std::string report_to_json(const BakedScene& baked, const ExportSettings& settings, const ReportFiles& files);

}  // namespace lumitex
