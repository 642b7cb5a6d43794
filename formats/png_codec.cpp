// PNG in and out without OpenImageIO. Writing: lumitex's own chunk writer
// around libdeflate (Debian's libdeflate-dev), every row unfiltered (type 0:
// the 8x8 ordered dither of smooth light repeats, and deflate's matches find
// it) or every row Paeth-filtered (type 4: texture detail and noise), whichever
// compresses a sample of the rows smaller; docs/BENCHMARKS.md, "PNG".
// Reading: libspng (Debian's libspng-dev), samples as stored (no gamma
// applied), the same values OpenImageIO gave.
#include "formats/png_codec.h"

#include <libdeflate.h>
#include <spng.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <utility>
#include <vector>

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
using Compressor = std::unique_ptr<libdeflate_compressor, CompressorFree>;

// A zlib stream of `raw`, or an empty vector if libdeflate failed.
std::vector<uint8_t> compress(libdeflate_compressor* c, const std::vector<uint8_t>& raw) {
  std::vector<uint8_t> z(libdeflate_zlib_compress_bound(c, raw.size()));
  z.resize(libdeflate_zlib_compress(c, raw.data(), raw.size(), z.data(), z.size()));
  return z;
}

// Row y of the image as PNG stores it: the filter-type byte, then the row
// unfiltered or each byte minus its Paeth predictor from the byte `bpp` to
// the left (a), the one above (b) and above-left (c), zero outside the image
// (ISO/IEC 15948, 9.4). Written in 16-bit lanes, so the compiler vectorises it.
void filter_row(PngFilter f, const uint8_t* px, int y, size_t row, int bpp, uint8_t* out) {
  const uint8_t* cur = px + size_t(y) * row;
  if (f == PngFilter::kNone) {
    out[0] = 0;
    std::memcpy(out + 1, cur, row);
    return;
  }
  out[0] = 4;
  uint8_t* o = out + 1;
  if (y == 0) {  // b = c = 0, so the predictor is a
    std::memcpy(o, cur, size_t(bpp));
    for (size_t i = size_t(bpp); i < row; ++i) o[i] = uint8_t(cur[i] - cur[i - bpp]);
    return;
  }
  const uint8_t* up = cur - row;
  for (int i = 0; i < bpp; ++i) o[i] = uint8_t(cur[i] - up[i]);  // a = c = 0: b
  const uint8_t* __restrict a = cur;
  const uint8_t* __restrict b = up + bpp;
  const uint8_t* __restrict c = up;
  const uint8_t* __restrict x = cur + bpp;
  uint8_t* __restrict r = o + bpp;
  for (size_t i = 0; i < row - size_t(bpp); ++i) {
    const int16_t ai = a[i], bi = b[i], ci = c[i];
    int16_t pa = int16_t(bi - ci), pb = int16_t(ai - ci), pc = int16_t(ai + bi - 2 * ci);
    pa = pa < 0 ? int16_t(-pa) : pa;
    pb = pb < 0 ? int16_t(-pb) : pb;
    pc = pc < 0 ? int16_t(-pc) : pc;
    const int16_t bc = pb <= pc ? bi : ci;
    r[i] = uint8_t(x[i] - ((pa <= pb && pa <= pc) ? ai : bc));
  }
}

// The rows [y0, y1) of each band, filtered, one after the other.
std::vector<uint8_t> filter_rows(PngFilter f, const uint8_t* px, const std::vector<std::pair<int, int>>& bands,
                                 size_t row, int bpp) {
  size_t n = 0;
  for (auto [y0, y1] : bands) n += size_t(y1 - y0);
  std::vector<uint8_t> raw(n * (row + 1));
  uint8_t* out = raw.data();
  for (auto [y0, y1] : bands)
    for (int y = y0; y < y1; ++y, out += row + 1) filter_row(f, px, y, row, bpp, out);
  return raw;
}

// The rows the filter is chosen on: 8 bands of 16 rows (6 % of a 2048-row
// atlas), or the whole image if it has at most 256 rows. Band k lies in the
// k-th eighth of the image, at an offset that steps by the golden ratio's
// fraction, so the bands do not all meet the same row of a grid of charts
// (atlases pack charts in power-of-two cells; at the eighths' midpoints every
// band met a gutter).
constexpr int kSampleBands = 8, kSampleRows = 16;
std::vector<std::pair<int, int>> sample_bands(int h) {
  if (h <= 2 * kSampleBands * kSampleRows) return {{0, h}};
  std::vector<std::pair<int, int>> bands;
  const int64_t span = h / kSampleBands - kSampleRows;  // where a band can start in its part
  for (int k = 0; k < kSampleBands; ++k) {
    const int64_t offset = (int64_t(k + 1) * 40503 % 65536) * span / 65536;  // 40503 / 2^16: the golden ratio's fraction
    const int y0 = int(int64_t(k) * h / kSampleBands + offset);
    bands.push_back({y0, y0 + kSampleRows});
  }
  return bands;
}

}  // namespace

int png_paeth_level(int level) {
  if (level <= kPngDefaultLevel) return std::min(level, 1);
  return 1 + (level - kPngDefaultLevel) * (kPngMaxLevel - 1) / (kPngMaxLevel - kPngDefaultLevel);
}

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
  const size_t row = size_t(w) * channels;
  const int level = o.compression_level;
  // Level 0 stores the rows: a filter would only cost time.
  PngFilter filter = level == 0 ? PngFilter::kNone : o.filter;
  Compressor unfiltered, paeth;
  auto compressor = [&](PngFilter f) {
    Compressor& c = f == PngFilter::kPaeth ? paeth : unfiltered;
    if (!c) c.reset(libdeflate_alloc_compressor(f == PngFilter::kPaeth ? png_paeth_level(level) : level));
    return c.get();
  };
  std::vector<uint8_t> z;  // the zlib stream of the filtered rows
  if (filter == PngFilter::kChoose) {
    libdeflate_compressor* cn = compressor(PngFilter::kNone);
    libdeflate_compressor* cp = compressor(PngFilter::kPaeth);
    if (!cn || !cp) return Status::error("PNG encode: out of memory for the compressor");
    const std::vector<std::pair<int, int>> bands = sample_bands(h);
    if (bands.size() == 1) {  // the sample is the image: keep the smaller
      std::vector<uint8_t> zn = compress(cn, filter_rows(PngFilter::kNone, px, bands, row, channels));
      std::vector<uint8_t> zp = compress(cp, filter_rows(PngFilter::kPaeth, px, bands, row, channels));
      if (zn.empty() || zp.empty()) return Status::error("PNG encode: compression failed");
      filter = zp.size() < zn.size() ? PngFilter::kPaeth : PngFilter::kNone;
      z = std::move(filter == PngFilter::kPaeth ? zp : zn);
    } else {
      // Every other band first, and the rest only if that leaves it within
      // 25 %. A band's first rows have no rows above them in deflate's
      // window, which costs unfiltered rows more than Paeth ones: the sample
      // put Paeth at 0.85-1.06 of its whole-image ratio (docs/BENCHMARKS.md),
      // so Paeth must win it by 6 %.
      size_t sn = 0, sp = 0;
      for (int half = 0; half < 2; ++half) {
        std::vector<std::pair<int, int>> part;
        for (size_t k = size_t(half); k < bands.size(); k += 2) part.push_back(bands[k]);
        const size_t n = compress(cn, filter_rows(PngFilter::kNone, px, part, row, channels)).size();
        const size_t p = compress(cp, filter_rows(PngFilter::kPaeth, px, part, row, channels)).size();
        if (n == 0 || p == 0) return Status::error("PNG encode: compression failed");
        sn += n;
        sp += p;
        if (4 * sp < 3 * sn || 4 * sp > 5 * sn) break;
      }
      filter = 50 * sp < 47 * sn ? PngFilter::kPaeth : PngFilter::kNone;
    }
  }
  if (z.empty()) {
    libdeflate_compressor* c = compressor(filter);
    if (!c) return Status::error("PNG encode: out of memory for the compressor");
    z = compress(c, filter_rows(filter, px, {{0, h}}, row, channels));
    if (z.empty()) return Status::error("PNG encode: compression failed");
  }
  const size_t zn = z.size();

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
