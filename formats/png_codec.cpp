// PNG in and out without OpenImageIO. Writing: lumitex's own chunk writer
// around libdeflate (Debian's libdeflate-dev), rows unfiltered (filter type 0),
// which compresses the atlases' 8x8 ordered dither best; docs/BENCHMARKS.md,
// "PNG". Reading: libspng (Debian's libspng-dev), samples as stored (no gamma
// applied), the same values OpenImageIO gave.
#include "formats/png_codec.h"

#include <libdeflate.h>
#include <spng.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "formats/image_io.h"

namespace lumitex {
namespace {

const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

struct SpngFree {
  void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};

void put32(std::vector<uint8_t>& o, uint32_t v) {
  const uint8_t b[4] = {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)};
  o.insert(o.end(), b, b + 4);
}

// Length, type, data, and the CRC-32 of type and data (ISO/IEC 15948, 5.3).
void chunk(std::vector<uint8_t>& o, const char* type, const uint8_t* data, size_t n) {
  put32(o, uint32_t(n));
  const size_t start = o.size();
  o.insert(o.end(), type, type + 4);
  if (n) o.insert(o.end(), data, data + n);
  put32(o, libdeflate_crc32(0, o.data() + start, 4 + n));
}

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

}  // namespace

bool is_png(const uint8_t* b, size_t n) { return n >= 8 && std::memcmp(b, kSignature, 8) == 0; }

bool png_size(const uint8_t* bytes, size_t size, int* width, int* height) {
  std::unique_ptr<spng_ctx, SpngFree> ctx(spng_ctx_new(0));
  spng_ihdr ihdr;
  if (!ctx || spng_set_png_buffer(ctx.get(), bytes, size) != 0 || spng_get_ihdr(ctx.get(), &ihdr) != 0) return false;
  *width = int(ihdr.width);
  *height = int(ihdr.height);
  return true;
}

std::string decode_png(const uint8_t* bytes, size_t size, const PngSizeCheck& check, PngPixels* out) {
  std::unique_ptr<spng_ctx, SpngFree> ctx(spng_ctx_new(0));
  if (!ctx) return "out of memory for the PNG decoder";
  int e = spng_set_png_buffer(ctx.get(), bytes, size);
  spng_ihdr ihdr;
  if (!e) e = spng_get_ihdr(ctx.get(), &ihdr);
  if (e) return spng_strerror(e);
  int channels = 3;
  switch (ihdr.color_type) {
    case SPNG_COLOR_TYPE_GRAYSCALE: channels = 1; break;
    case SPNG_COLOR_TYPE_GRAYSCALE_ALPHA: channels = 2; break;
    case SPNG_COLOR_TYPE_TRUECOLOR_ALPHA: channels = 4; break;
    default: channels = 3;
  }
  // A tRNS chunk gives the image an alpha channel (applied below).
  spng_trns trns;
  if (channels < 4 && spng_get_trns(ctx.get(), &trns) == 0) channels = channels == 1 ? 2 : 4;
  if (check) {
    std::string refused = check(int(ihdr.width), int(ihdr.height), channels);
    if (!refused.empty()) return refused;
  }
  out->width = int(ihdr.width);
  out->height = int(ihdr.height);
  out->channels = channels;
  out->sixteen_bit = ihdr.bit_depth == 16;
  const int fmt = out->sixteen_bit ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8;
  size_t n = 0;
  e = spng_decoded_image_size(ctx.get(), fmt, &n);
  if (e) return spng_strerror(e);
  if (out->sixteen_bit) {
    out->rgba16.resize(n / 2);
    e = spng_decode_image(ctx.get(), out->rgba16.data(), n, fmt, SPNG_DECODE_TRNS);
  } else {
    out->rgba8.resize(n);
    e = spng_decode_image(ctx.get(), out->rgba8.data(), n, fmt, SPNG_DECODE_TRNS);
  }
  if (e) return spng_strerror(e);
  return std::string();
}

StatusOr<std::vector<uint8_t>> encode_png(int w, int h, int channels, const uint8_t* px, const PngOptions& o) {
  if (w <= 0 || h <= 0 || channels < 1 || channels > 4) return Status::error("PNG encode: bad image shape");
  if (o.compression_level < 0 || o.compression_level > kPngMaxLevel)
    return Status::error("PNG encode: compression level " + std::to_string(o.compression_level) + " is outside 0.." +
                         std::to_string(kPngMaxLevel));
  // Filter-type byte 0 in front of each row, then the row as it is.
  const size_t row = size_t(w) * channels;
  std::vector<uint8_t> raw(size_t(h) * (row + 1));
  for (int y = 0; y < h; ++y) {
    raw[size_t(y) * (row + 1)] = 0;
    std::memcpy(&raw[size_t(y) * (row + 1) + 1], px + size_t(y) * row, row);
  }
  std::unique_ptr<libdeflate_compressor, CompressorFree> c(libdeflate_alloc_compressor(o.compression_level));
  if (!c) return Status::error("PNG encode: out of memory for the compressor");
  std::vector<uint8_t> z(libdeflate_zlib_compress_bound(c.get(), raw.size()));
  const size_t zn = libdeflate_zlib_compress(c.get(), raw.data(), raw.size(), z.data(), z.size());
  if (zn == 0) return Status::error("PNG encode: compression failed");
  raw = std::vector<uint8_t>();

  static const uint8_t kColourType[5] = {0, 0, 4, 2, 6};  // grey, grey+alpha, RGB, RGBA
  std::vector<uint8_t> out;
  out.reserve(zn + 128);
  out.insert(out.end(), kSignature, kSignature + 8);
  std::vector<uint8_t> ihdr;
  put32(ihdr, uint32_t(w));
  put32(ihdr, uint32_t(h));
  ihdr.insert(ihdr.end(), {8, kColourType[channels], 0, 0, 0});  // 8 bits, deflate, adaptive filtering, no interlace
  chunk(out, "IHDR", ihdr.data(), ihdr.size());
  // Every 8-bit image lumitex writes is sRGB-encoded: sRGB (perceptual intent)
  // and the gAMA value the PNG specification pairs with it.
  const uint8_t intent = 0;
  chunk(out, "sRGB", &intent, 1);
  std::vector<uint8_t> gama;
  put32(gama, 45455);
  chunk(out, "gAMA", gama.data(), gama.size());
  static const char kSoftware[] = "Software\0lumitex";
  chunk(out, "tEXt", reinterpret_cast<const uint8_t*>(kSoftware), sizeof kSoftware - 1);
  // IDAT chunks of at most 1 GiB (a chunk's length must stay below 2^31).
  constexpr size_t kMaxChunk = size_t(1) << 30;
  for (size_t at = 0; at < zn; at += kMaxChunk) chunk(out, "IDAT", z.data() + at, std::min(kMaxChunk, zn - at));
  chunk(out, "IEND", nullptr, 0);
  return out;
}

StatusOr<std::vector<uint8_t>> encode_png_rgb(int w, int h, const uint8_t* rgb) { return encode_png(w, h, 3, rgb, PngOptions{}); }

Status write_png_rgb(const std::string& path, int w, int h, const uint8_t* rgb, const PngOptions& o) {
  StatusOr<std::vector<uint8_t>> png = encode_png(w, h, 3, rgb, o);
  if (!png.ok()) return Status::error(path + ": " + png.status().message());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Status::error(path + ": cannot open for writing: " + std::strerror(errno));
  const std::vector<uint8_t>& b = png.value();
  const bool wrote = std::fwrite(b.data(), 1, b.size(), f) == b.size();
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed)
    return Status::error(path + ": write failed: " + std::strerror(wrote ? errno : write_errno));
  return Status();
}

}  // namespace lumitex
