// JPEG through libjpeg-turbo's TurboJPEG API (Debian's libturbojpeg0-dev), with
// the defaults OpenImageIO's libjpeg reader uses (accurate integer DCT, fancy
// upsampling), so the samples are the same.
#include "formats/jpeg_codec.h"

#include <turbojpeg.h>

#include <memory>

namespace lumitex {
namespace {

struct TjFree {
  void operator()(void* h) const { tjDestroy(h); }
};
using Tj = std::unique_ptr<void, TjFree>;

}  // namespace

bool is_jpeg(const uint8_t* b, size_t n) { return n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF; }

std::string jpeg_header(const uint8_t* bytes, size_t size, int* width, int* height, int* channels, bool* supported) {
  Tj tj(tjInitDecompress());
  if (!tj) return "cannot start the JPEG decoder";
  int subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(tj.get(), bytes, static_cast<unsigned long>(size), width, height, &subsamp, &colorspace) != 0)
    return tjGetErrorStr2(tj.get());
  *supported = colorspace != TJCS_CMYK && colorspace != TJCS_YCCK;
  *channels = colorspace == TJCS_GRAY ? 1 : 3;
  return std::string();
}

std::string decode_jpeg(const uint8_t* bytes, size_t size, int reduce, JpegPixels* out) {
  Tj tj(tjInitDecompress());
  if (!tj) return "cannot start the JPEG decoder";
  int w = 0, h = 0, subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(tj.get(), bytes, static_cast<unsigned long>(size), &w, &h, &subsamp, &colorspace) != 0)
    return tjGetErrorStr2(tj.get());
  if (colorspace == TJCS_CMYK || colorspace == TJCS_YCCK) return "CMYK/YCCK JPEG";
  const int nc = colorspace == TJCS_GRAY ? 1 : 3;
  if (reduce < 0 || reduce > 3 || w % (1 << reduce) != 0 || h % (1 << reduce) != 0) return "bad JPEG scale";
  out->width = w >> reduce;
  out->height = h >> reduce;
  out->channels = nc;
  out->samples.resize(size_t(out->width) * out->height * nc);
  if (tjDecompress2(tj.get(), bytes, static_cast<unsigned long>(size), out->samples.data(), out->width, 0, out->height,
                    nc == 1 ? TJPF_GRAY : TJPF_RGB, 0) != 0)
    return tjGetErrorStr2(tj.get());
  return std::string();
}

}  // namespace lumitex
