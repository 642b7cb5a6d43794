// `lumitex tonemap`: a linear image (a path-traced reference, in the scene's
// luminance units times `scale`) mapped to 8-bit sRGB with exactly the display
// mapping an export used, read from that export's report. The mapping is the
// engine's own (map_display_value), so a reference and the atlases can be
// compared value for value.
#pragma once
#include <functional>
#include <string>

#include "exporter/status.h"

namespace lumitex {

struct TonemapJob {
  std::string input;          // EXR, HDR or any float image OpenImageIO reads
  std::string like_report;    // OUT/<stem>.report.json
  std::string output;         // PNG
  double scale = 1.0;         // nits per image unit
  std::function<void(const std::string& line)> log;
};

struct TonemapOutcome {
  Status status;
  bool output_failure = false;  // the input was fine, writing failed
  uint64_t pixels = 0, clipped = 0, non_finite = 0;
};

TonemapOutcome run_tonemap(const TonemapJob& job);

}  // namespace lumitex
