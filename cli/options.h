// Command-line options of `lumitex export`, as a table: each option's name,
// argument, help text and effect sit together (the help is generated from it).
#pragma once
#include <string>
#include <vector>

#include "exporter/pipeline.h"
#include "exporter/status.h"

namespace lumitex {

struct CliOptions {
  std::string command;  // "export", "tonemap" or "measure"
  std::string input, output;
  ExportSettings settings;
  std::string false_color_table_path;
  int png_level = 0;  // used when png_level_given; otherwise the writer's default
  bool png_level_given = false;
  bool write_vrml = true, write_gltf = true;  // --formats
  bool gzip = false, gltf_separate = false, draco = true;
  int draco_speed = 5;
  int draco_position_bits = 0, draco_uv_bits = 0;  // --draco-bits
  std::string image_format = "png";
  int image_quality = -1;                      // -1: not given (90)
  bool baseline = false;
  bool lightmap_scene = false;
  bool allow_outside_uris = false;
  double max_memory_gib = 8.0;
  bool quiet = false;
  // lumitex tonemap HDR --like REPORT -o PNG [--scale NITS_PER_UNIT]
  std::string like_report;
  double tonemap_scale = 1.0;
  // lumitex measure IN OUTDIR [--samples N] [--lights FILE] [--json FILE]
  double measure_samples = 200000;
  double measure_surface_tolerance = 0;  // 0: the scene's diagonal / 1000
  std::string lights_json, json_out;
  bool help = false, version = false;
};

// Exit codes, documented in --help and README.md.
enum ExitCode { kExitOk = 0, kExitInput = 1, kExitUsage = 2, kExitOutput = 3 };

// Parses argv; an error names the offending option.
StatusOr<CliOptions> parse_command_line(int argc, const char* const* argv);
std::string help_text();

}  // namespace lumitex
