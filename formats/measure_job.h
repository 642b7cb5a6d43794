// `lumitex measure IN OUT_DIR`: reads the export's input and every output in
// OUT_DIR back from disk (the .glb after Draco decoding, the VRML file as
// parsed, the vertex-colour baseline), and measures what each shows against the
// exact display value (exporter/measure.h).
#pragma once
#include <functional>
#include <string>

#include "exporter/measure.h"
#include "exporter/status.h"
#include "formats/gltf_reader.h"

namespace lumitex {

struct MeasureJob {
  std::string input, output_dir;
  size_t samples = 200000;
  std::string lights_json;  // optional: analytic lights (examples' lights.json)
  std::string json_out;     // optional: write the figures here
  double surface_tolerance_m = 0;  // nearest output surface within this shows a point; 0: diagonal / 1000
  ReadOptions read;
  std::function<void(const std::string& line)> log;
};

struct MeasureOutcome {
  Status status;
  bool output_failure = false;
  MeasureResult result;
  std::string table;  // human-readable, for stdout
  std::string json;
};

MeasureOutcome run_measure(const MeasureJob& job);

// Reads examples/generate.py's lights.json.
StatusOr<AnalyticLights> read_lights_json(const std::string& path);

}  // namespace lumitex
