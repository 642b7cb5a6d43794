// Images in and out. PNG is read and written without OpenImageIO
// (formats/png_codec.cpp: libspng, libdeflate), JPEG is read without it
// (formats/jpeg_codec.cpp: libjpeg-turbo); WebP, CMYK JPEG, EXR, writing JPEG
// and WebP and the rest go through OpenImageIO, loaded on first use
// (formats/oiio_module.h).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "exporter/falsecolor.h"
#include "exporter/scene.h"
#include "exporter/status.h"

namespace lumitex {

// Decodes an encoded image (PNG, JPEG, ... by content) into linear RGBA float.
// srgb: decode the colour channels through the sRGB curve (alpha stays linear).
// Refuses, before decoding, an image whose float texels and mip chain would need
// more than `max_bytes`.
// reduce: an image is decoded at 1 / 2^reduce of its size where that can be done
// without its full-size level: a JPEG whose size 2^r divides, r = min(reduce,
// 3), by the decoder's DCT scaling; a PNG whose size 2^reduce divides, as its
// box-filtered mip level `reduce` (halve_level on bands of rows: the floats of
// the whole chain's level). Other images come whole. The caller tells which
// from the level's size.
StatusOr<TextureLevel> decode_image(const std::string& name, const std::vector<uint8_t>& bytes, bool srgb,
                                    uint64_t max_bytes = uint64_t(8) << 30, int reduce = 0);

// The size of an encoded PNG or JPEG from its header; false for other formats
// or a header that does not parse (decoding then says why).
bool encoded_image_size(const std::vector<uint8_t>& bytes, int* width, int* height);

// Levels 0..12, as libdeflate's: 0 stores the rows. Unfiltered rows at 1..9
// go through lumitex's hinted encoder (formats/deflate.h), whose hash chains
// get deeper with the level; at 10..12 through libdeflate's near-optimal
// parse. docs/BENCHMARKS.md, "PNG", has the measurements.
constexpr int kPngMaxLevel = 12;
constexpr int kPngHintedMaxLevel = 9;
constexpr int kPngDefaultLevel = 7;
// The rows' filter: one for the whole image. Unfiltered rows keep the ordered
// dither's repeats for deflate's matches; Paeth rows turn texture detail and
// noise into small residuals. kChoose compresses a sample of rows both ways.
enum class PngFilter { kChoose, kNone, kPaeth };
struct PngOptions {
  int compression_level = kPngDefaultLevel;  // of unfiltered rows; Paeth rows at png_paeth_level() of it
  PngFilter filter = PngFilter::kChoose;
};
// The level Paeth-filtered rows are compressed at for a level of unfiltered
// ones: 1 up to the default 7, then up to 12 at 12. Level 1 is lumitex's
// runs-only encoder (formats/deflate.h), the others libdeflate's. Paeth residuals leave
// libdeflate's slower levels little to find (levels 1 to 4 save 2-8 % of
// the bytes for 50-60 % more time), unfiltered dither a lot (1 to 7: 47 %).
int png_paeth_level(int level);
// What kChoose decides for an image at a level (1..12), as encode_png does:
// the filter, and how many of the image's rows it compressed each way to
// decide (16-row bands, or the whole image up to 256 rows).
struct PngFilterChoice {
  PngFilter filter = PngFilter::kNone;
  int sample_rows = 0;
};
StatusOr<PngFilterChoice> choose_png_filter(int width, int height, int channels, const uint8_t* pixels, int level);

// Atlas image formats: PNG (lossless), JPEG and WebP (lossy, `quality` 1..100).
enum class ImageFormat { Png, Jpeg, Webp };
const char* image_extension(ImageFormat f);  // "png", "jpg", "webp"
const char* image_mime(ImageFormat f);
struct ImageWriteOptions {
  ImageFormat format = ImageFormat::Png;
  PngOptions png;
  int quality = 90;
};
Status write_image_rgb(const std::string& path, int width, int height, const uint8_t* rgb, const ImageWriteOptions& options);

// Encodes 8-bit sRGB pixels (1..4 channels: grey, grey+alpha, RGB, RGBA;
// interleaved, top row first) as PNG bytes in memory.
StatusOr<std::vector<uint8_t>> encode_png(int width, int height, int channels, const uint8_t* pixels,
                                          const PngOptions& options = PngOptions{});
StatusOr<std::vector<uint8_t>> encode_png_rgb(int width, int height, const uint8_t* rgb);

// Writes 8-bit RGB as PNG.
Status write_png_rgb(const std::string& path, int width, int height, const uint8_t* rgb, const PngOptions& options);

// Reads an image file as 8-bit RGB (tests and tools).
StatusOr<RgbImage> read_image_rgb8(const std::string& path);

// Reads a (typically high dynamic range: EXR, HDR, float TIFF) image file as
// linear RGB float, row-major, top row first; grey images are spread to RGB and
// alpha is dropped. Refuses images above `max_pixels`.
struct FloatRgbImage {
  int width = 0, height = 0;
  std::vector<glm::vec3> pixels;
};
StatusOr<FloatRgbImage> read_image_rgb_float(const std::string& path, uint64_t max_pixels = uint64_t(1) << 28);

}  // namespace lumitex
