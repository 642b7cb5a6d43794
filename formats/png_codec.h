// PNG decoding without OpenImageIO (formats/png_codec.cpp), for image_io.cpp.
// Encoding is declared in image_io.h.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "exporter/scratch.h"

namespace lumitex {

bool is_png(const uint8_t* bytes, size_t size);

// The image's size from its IHDR chunk; false if that does not parse.
bool png_size(const uint8_t* bytes, size_t size, int* width, int* height);

struct PngPixels {
  int width = 0, height = 0;
  int channels = 0;          // the file's: 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA (tRNS counts as alpha)
  bool sixteen_bit = false;  // samples in rgba16, else in rgba8
  // Every sample is written by the decoder: not zeroed first.
  std::vector<uint8_t, UninitializedAllocator<uint8_t>> rgba8;
  std::vector<uint16_t, UninitializedAllocator<uint16_t>> rgba16;  // host order
};

// Called with the image's size before its pixels are decoded; a message refuses it.
using PngSizeCheck = std::function<std::string(int width, int height, int channels)>;

// Decodes PNG bytes to RGBA (grey spread to RGB, alpha 1 where the file has
// none). Returns an empty string or the error message.
std::string decode_png(const uint8_t* bytes, size_t size, const PngSizeCheck& check, PngPixels* out);

// The same through libspng (SPNG_FMT_RGBA8 / RGBA16, SPNG_DECODE_TRNS): what
// decode_png hands interlaced images and 1-4 bit samples to, and what tests
// and `lumitex_bench png-decode` compare it with.
std::string decode_png_spng(const uint8_t* bytes, size_t size, const PngSizeCheck& check, PngPixels* out);

}  // namespace lumitex
