#include "formats/tonemap_job.h"

#include <cmath>
#include <cstdio>

#include "exporter/bake.h"
#include "formats/image_io.h"
#include "formats/report_json.h"

namespace lumitex {

TonemapOutcome run_tonemap(const TonemapJob& job) {
  TonemapOutcome r;
  if (!(job.scale > 0) || !std::isfinite(job.scale)) {
    r.status = Status::error("--scale must be a positive number of nits per image unit");
    return r;
  }
  StatusOr<DisplayMapping> mapping = display_mapping_from_report(job.like_report);
  if (!mapping.ok()) { r.status = mapping.status(); return r; }
  StatusOr<FloatRgbImage> image = read_image_rgb_float(job.input);
  if (!image.ok()) { r.status = image.status(); return r; }
  FloatRgbImage& img = image.value();
  // Scale into nits; a renderer's NaN or negative pixel (fireflies, filter
  // ringing) shows as black and is counted rather than poisoning the mapping.
  for (glm::vec3& p : img.pixels)
    for (int c = 0; c < 3; ++c) {
      float v = p[c] * float(job.scale);
      if (!std::isfinite(v)) { ++r.non_finite; v = 0.0f; }
      p[c] = std::max(v, 0.0f);
    }
  r.pixels = img.pixels.size();
  RgbImage out = map_display_image(img.pixels, img.width, img.height, mapping.value(), &r.clipped);
  const std::string tmp = job.output + ".lumitex-tmp.png";  // OpenImageIO picks the writer by extension
  Status w = write_png_rgb(tmp, out.width, out.height, out.pixels.data(), PngOptions{});
  if (w.ok() && std::rename(tmp.c_str(), job.output.c_str()) != 0)
    w = Status::error(job.output + ": cannot move the written image into place");
  if (!w.ok()) {
    std::remove(tmp.c_str());
    r.status = w;
    r.output_failure = true;
    return r;
  }
  if (job.log)
    job.log(job.output + ": " + std::to_string(img.width) + "x" + std::to_string(img.height) + ", " +
            std::to_string(r.clipped) + " pixels clipped" +
            (r.non_finite ? ", " + std::to_string(r.non_finite) + " non-finite values shown black" : std::string()));
  return r;
}

}  // namespace lumitex
