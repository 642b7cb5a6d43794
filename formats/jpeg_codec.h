// JPEG decoding without OpenImageIO (formats/jpeg_codec.cpp: libjpeg-turbo's
// TurboJPEG API), optionally at 1/2, 1/4 or 1/8 of the size in the decoder's
// own DCT scaling: a texture whose finest reachable mip level is coarser than
// the image is decoded at that level's size (docs/ENGINE.md, "Images").
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace lumitex {

bool is_jpeg(const uint8_t* bytes, size_t size);

struct JpegPixels {
  int width = 0, height = 0;
  int channels = 0;  // 1 grey, 3 RGB
  std::vector<uint8_t> samples;
};

// The image's size and channels from its header. CMYK and YCCK JPEGs are not
// for this decoder (*supported = false: OpenImageIO reads them).
std::string jpeg_header(const uint8_t* bytes, size_t size, int* width, int* height, int* channels, bool* supported);

// Decodes at 1 / 2^reduce of the size (reduce 0..3; the size must divide).
// Returns an empty string or the error message (warnings of corrupt data count).
std::string decode_jpeg(const uint8_t* bytes, size_t size, int reduce, JpegPixels* out);

}  // namespace lumitex
