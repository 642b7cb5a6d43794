// The whole `lumitex export`: read the input, bake, write atlases, legend and
// report atomically into the output folder (after Draco's transcoder: the CLI
// only turns argv into this job's settings and its status into an exit code).
#pragma once
#include <functional>
#include <string>

#include "exporter/pipeline.h"
#include "exporter/status.h"
#include "formats/gltf_reader.h"
#include "formats/gltf_writer.h"
#include "formats/image_io.h"
#include "formats/vrml_writer.h"

namespace lumitex {

struct ExportJob {
  std::string input, output_dir;
  ExportSettings settings;
  std::string false_color_table_path;
  int png_level = kPngDefaultLevel;
  ImageWriteOptions image;         // atlas format (png_level overrides image.png)
  bool write_vrml = true, write_gltf = true;  // --formats
  VrmlWriteOptions vrml;
  GltfWriteOptions gltf;
  bool baseline = false;           // --baseline vertex-color
  bool lightmap_scene = false;     // --lightmap-scene: <stem>.lightmap.glb for other bakers
  ReadOptions read;
  std::function<void(const std::string& line)> log;  // progress lines; may be empty
};

enum class JobFailure { None, Input, Output };

struct ExportOutcome {
  Status status;
  JobFailure failure = JobFailure::None;
  std::vector<std::string> written;  // file names in the output folder
  std::vector<std::string> warnings;
};

ExportOutcome run_export(const ExportJob& job);

}  // namespace lumitex
