// PNG in and out without OpenImageIO. Writing: lumitex's own chunk writer,
// every row unfiltered (type 0: the 4x4 ordered dither of smooth light
// repeats, and deflate's matches find it; compressed by lumitex's hinted
// encoder, formats/deflate.h) or every row Paeth-filtered (type 4: texture
// detail and noise; compressed by libdeflate, Debian's libdeflate-dev),
// whichever compresses a sample of the rows smaller; docs/BENCHMARKS.md, "PNG".
// Reading: lumitex's own reader around libdeflate for non-interlaced 8- and
// 16-bit images, libspng (Debian's libspng-dev) for the rest; samples as
// stored (no gamma applied), the same values OpenImageIO gave.
#include "formats/png_codec.h"

#include <libdeflate.h>
#include <spng.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "exporter/tonemap.h"
#include "formats/deflate.h"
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

// The hinted encoder's hash-chain depth for unfiltered rows at a level 1..9.
int png_chain_depth(int level) {
  static const int kDepth[kPngHintedMaxLevel + 1] = {0, 1, 2, 4, 8, 12, 16, 32, 64, 128};
  return kDepth[std::clamp(level, 0, kPngHintedMaxLevel)];
}

// Rows filtered one way, compressed at one level: unfiltered rows at levels
// 1-9 by the hinted encoder (formats/deflate.h) with the dither's distances,
// Paeth rows up to the default level by the runs-only encoder (deflate.h), the
// rest by libdeflate (level 0 stores; 10-12 its near-optimal parse).
class RowCompressor {
public:
  RowCompressor(PngFilter filter, int level, size_t row, int bpp) {
    if (filter == PngFilter::kPaeth && png_paeth_level(level) == 1) {
      runs_ = bpp;  // in Paeth residuals libdeflate 1 finds little but these runs, at a third of the speed
    } else if (filter == PngFilter::kNone && level >= 1 && level <= kPngHintedMaxLevel) {
      hinted_ = true;
      hints_.chain_depth = png_chain_depth(level);
      // One, two and the dither's period of pixels left; 1 to 5 rows up; the
      // dither's period of rows up, a period of pixels to either side.
      const uint32_t b = uint32_t(bpp), s = uint32_t(row + 1), k = uint32_t(SrgbEncoder::kDitherPeriod);
      hints_.distances = {b, 2 * b, k * b, s, 2 * s, 3 * s, k * s, k * s - k * b, k * s + k * b, 5 * s};
    } else {
      deflate_.reset(libdeflate_alloc_compressor(filter == PngFilter::kPaeth ? png_paeth_level(level) : level));
    }
  }
  bool ok() const { return runs_ || hinted_ || deflate_; }
  // A zlib stream of `raw`, or an empty vector if compression failed.
  std::vector<uint8_t> compress(const std::vector<uint8_t>& raw) const {
    if (runs_) return zlib_compress_runs(raw.data(), raw.size(), uint32_t(runs_));
    if (hinted_) return zlib_compress_hinted(raw.data(), raw.size(), hints_);
    std::vector<uint8_t> z(libdeflate_zlib_compress_bound(deflate_.get(), raw.size()));
    z.resize(libdeflate_zlib_compress(deflate_.get(), raw.data(), raw.size(), z.data(), z.size()));
    return z;
  }

private:
  int runs_ = 0;  // Paeth rows by zlib_compress_runs, matches a pixel of this many bytes back
  bool hinted_ = false;
  DeflateOptions hints_;
  std::unique_ptr<libdeflate_compressor, CompressorFree> deflate_;
};

#if defined(__SSE2__)
// Paeth's predictor of 16 bytes at once, in bytes: pa = |b - c| and
// pb = |a - c| exactly; pc = |(b - c) + (a - c)| is pa + pb where the two
// differences have the same sign (saturated at 255: pa and pb are at most 255,
// so they compare with it as with the true sum) and |pa - pb| where they do
// not. Then a where pa <= pb and pa <= pc, else b where pb <= pc, else c, as
// PNG 9.4 says.
inline __m128i paeth16(__m128i a, __m128i b, __m128i c) {
  auto absdiff = [](__m128i x, __m128i y) { return _mm_or_si128(_mm_subs_epu8(x, y), _mm_subs_epu8(y, x)); };
  auto le = [](__m128i x, __m128i y) { return _mm_cmpeq_epi8(_mm_min_epu8(x, y), x); };  // x <= y, unsigned
  const __m128i zero = _mm_setzero_si128();
  const __m128i pa = absdiff(b, c), pb = absdiff(a, c);
  const __m128i b_below_c = _mm_cmpeq_epi8(_mm_subs_epu8(c, b), zero);  // b >= c
  const __m128i a_below_c = _mm_cmpeq_epi8(_mm_subs_epu8(c, a), zero);  // a >= c
  const __m128i same = _mm_cmpeq_epi8(b_below_c, a_below_c);
  const __m128i pc = _mm_or_si128(_mm_and_si128(same, _mm_adds_epu8(pa, pb)), _mm_andnot_si128(same, absdiff(pa, pb)));
  const __m128i take_a = _mm_and_si128(le(pa, pb), le(pa, pc));
  const __m128i take_b = le(pb, pc);
  const __m128i bc = _mm_or_si128(_mm_and_si128(take_b, b), _mm_andnot_si128(take_b, c));
  return _mm_or_si128(_mm_and_si128(take_a, a), _mm_andnot_si128(take_a, bc));
}
#endif

// Row y of the image as PNG stores it: the filter-type byte, then the row
// unfiltered or each byte minus its Paeth predictor from the byte `bpp` to
// the left (a), the one above (b) and above-left (c), zero outside the image
// (ISO/IEC 15948, 9.4). 16 bytes at a time in SSE2 (paeth16), the rest in
// 16-bit lanes, which the compiler vectorises (half as many a vector).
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
  size_t i = 0;
#if defined(__SSE2__)
  for (; i + 16 <= row - size_t(bpp); i += 16) {
    auto load = [](const uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
    const __m128i pred = paeth16(load(a + i), load(b + i), load(c + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(r + i), _mm_sub_epi8(load(x + i), pred));
  }
#endif
  for (; i < row - size_t(bpp); ++i) {
    const int16_t ai = a[i], bi = b[i], ci = c[i];
    int16_t pa = int16_t(bi - ci), pb = int16_t(ai - ci), pc = int16_t(ai + bi - 2 * ci);
    pa = pa < 0 ? int16_t(-pa) : pa;
    pb = pb < 0 ? int16_t(-pb) : pb;
    pc = pc < 0 ? int16_t(-pc) : pc;
    const int16_t bc = pb <= pc ? bi : ci;
    r[i] = uint8_t(x[i] - ((pa <= pb && pa <= pc) ? ai : bc));
  }
}

// The rows [y0, y1) of each band, filtered, one after the other. Not inlined:
// inlined into encode_png, GCC 12 left filter_row's Paeth loop scalar (the
// paper scene's PNG encoding took 6.7 CPU-s instead of 5.8).
[[gnu::noinline]] std::vector<uint8_t> filter_rows(PngFilter f, const uint8_t* px,
                                                   const std::vector<std::pair<int, int>>& bands, size_t row, int bpp) {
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

std::string decode_png_spng(const uint8_t* bytes, size_t size, const PngSizeCheck& check, PngPixels* out) {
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

namespace {

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

// Paeth's predictor (PNG 9.4) for the bpp bytes of one pixel at once, in the
// 16-bit lanes of one vector (SSE2 on x86-64, NEON on ARM): a row's bytes
// depend on the pixel before, so lanes across a pixel are what runs in
// parallel. Rows are read up to 8 bytes past a pixel (the buffer is padded);
// only the pixel's bytes are written.
typedef int16_t Lanes16 __attribute__((vector_size(16)));
typedef uint8_t Bytes8 __attribute__((vector_size(8)));

inline Lanes16 load_pixel(const uint8_t* p) {
  Bytes8 b;
  std::memcpy(&b, p, 8);
  return __builtin_convertvector(b, Lanes16);
}

// The pixel x (filtered) plus Paeth's predictor of its left neighbour a, the
// pixel above b and the pixel above left c, in the low 8 bits of each lane.
inline Lanes16 unpaeth_pixel(Lanes16 x, Lanes16 a, Lanes16 b, Lanes16 c) {
  const Lanes16 p = b - c, q = a - c, pc0 = p + q;
  const Lanes16 pa = p < 0 ? -p : p, pb = q < 0 ? -q : q, pc = pc0 < 0 ? -pc0 : pc0;
  const Lanes16 pred = (pa <= pb) & (pa <= pc) ? a : (pb <= pc ? b : c);
  return (x + pred) & 0xFF;
}

// The pixel's kBpp bytes of v stored at r.
template <size_t kBpp>
inline void store_pixel(uint8_t* r, Lanes16 v) {
  const Bytes8 out = __builtin_convertvector(v, Bytes8);
  uint64_t bytes;  // through a general register: a copy of kBpp bytes went by the stack
  std::memcpy(&bytes, &out, 8);
  if constexpr (__BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__) {
    for (size_t k = 0; k < kBpp; ++k) r[k] = out[k];
  } else if constexpr (kBpp == 3 || kBpp == 6) {
    const uint32_t head = uint32_t(bytes);
    std::memcpy(r, &head, kBpp - kBpp / 3);
    r[kBpp - 1] = uint8_t(bytes >> (8 * (kBpp - 1)));
    if constexpr (kBpp == 6) r[4] = uint8_t(bytes >> 32);
  } else {
    std::memcpy(r, &bytes, kBpp);
  }
}

template <size_t kBpp>
void unpaeth_row(uint8_t* r, const uint8_t* prev, size_t n) {
  for (size_t i = 0; i < kBpp; ++i) r[i] = uint8_t(r[i] + prev[i]);  // the predictor is the byte above
  Lanes16 a = load_pixel(r), c = load_pixel(prev);
  for (size_t i = kBpp; i < n; i += kBpp) {
    const Lanes16 b = load_pixel(prev + i), v = unpaeth_pixel(load_pixel(r + i), a, b, c);
    store_pixel<kBpp>(r + i, v);
    a = v;
    c = b;
  }
}

// Two Paeth rows, r0 below prev and r1 below r0, undone together: row r1 one
// pixel behind r0, so each step has two independent chains of pixels where
// one row has one (a pixel needs its left neighbour first). r1's pixels
// above come from r0's in registers, not from memory: a load of bytes just
// stored in pieces waits for the stores.
template <size_t kBpp>
void unpaeth_two_rows(uint8_t* r0, uint8_t* r1, const uint8_t* prev, size_t n) {
  for (size_t i = 0; i < kBpp; ++i) r0[i] = uint8_t(r0[i] + prev[i]);
  for (size_t i = 0; i < kBpp; ++i) r1[i] = uint8_t(r1[i] + r0[i]);
  Lanes16 a0 = load_pixel(r0), c0 = load_pixel(prev);  // r0: its last pixel and the one above it
  Lanes16 a1 = load_pixel(r1), c1 = a0;                // r1: the same; r1's above is r0
  size_t i = kBpp;
  for (; i < n; i += kBpp) {
    const Lanes16 b0 = load_pixel(prev + i), v0 = unpaeth_pixel(load_pixel(r0 + i), a0, b0, c0);
    store_pixel<kBpp>(r0 + i, v0);
    if (i > kBpp) {  // r1's pixel i - kBpp: above it r0's a0, above left c1
      const Lanes16 v1 = unpaeth_pixel(load_pixel(r1 + i - kBpp), a1, a0, c1);
      store_pixel<kBpp>(r1 + i - kBpp, v1);
      a1 = v1;
      c1 = a0;
    }
    a0 = v0;
    c0 = b0;
  }
  if (n > kBpp) {  // r1's last pixel
    const Lanes16 v1 = unpaeth_pixel(load_pixel(r1 + n - kBpp), a1, a0, c1);
    store_pixel<kBpp>(r1 + n - kBpp, v1);
  }
}

// f(k) with k the bytes per pixel as a constant (std::integral_constant), for
// the Paeth loops' templates: 1, 2, 3, 4, 6 or 8.
template <class F>
void with_bpp(size_t bpp, F&& f) {
  switch (bpp) {
    case 1: f(std::integral_constant<size_t, 1>()); break;
    case 2: f(std::integral_constant<size_t, 2>()); break;
    case 3: f(std::integral_constant<size_t, 3>()); break;
    case 4: f(std::integral_constant<size_t, 4>()); break;
    case 6: f(std::integral_constant<size_t, 6>()); break;
    default: f(std::integral_constant<size_t, 8>()); break;
  }
}

// One row's filter undone in place (PNG 9.2-9.4); prev is the row above,
// already unfiltered (zeros above the first).
void unfilter_row(uint8_t type, uint8_t* r, const uint8_t* prev, size_t n, size_t bpp) {
  switch (type) {
    case 1:
      for (size_t i = bpp; i < n; ++i) r[i] = uint8_t(r[i] + r[i - bpp]);
      break;
    case 2:
      for (size_t i = 0; i < n; ++i) r[i] = uint8_t(r[i] + prev[i]);
      break;
    case 3:
      for (size_t i = 0; i < bpp; ++i) r[i] = uint8_t(r[i] + (prev[i] >> 1));
      for (size_t i = bpp; i < n; ++i) r[i] = uint8_t(r[i] + ((unsigned(r[i - bpp]) + prev[i]) >> 1));
      break;
    case 4:
      with_bpp(bpp, [&](auto k) { unpaeth_row<k()>(r, prev, n); });
      break;
    default:
      break;
  }
}

// Two consecutive Paeth rows undone together (unpaeth_two_rows).
void unpaeth_two(uint8_t* r0, uint8_t* r1, const uint8_t* prev, size_t n, size_t bpp) {
  with_bpp(bpp, [&](auto k) { unpaeth_two_rows<k()>(r0, r1, prev, n); });
}

struct DecompressorFree {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

}  // namespace

// lumitex's own reader for what textures are: non-interlaced images of 8 or
// 16 bits a sample, in every colour type. The chunks are walked once, the
// zlib stream inflated by libdeflate into the size the header gives, rows
// unfiltered in place and spread to RGBA with tRNS applied, as libspng's
// SPNG_FMT_RGBA8 / RGBA16 with SPNG_DECODE_TRNS gives them
// (tests/test_png.cpp compares the two). On the paper scene's 5,000 PNG
// textures 2.9x libspng's speed (`lumitex_bench png-decode`,
// docs/BENCHMARKS.md).
std::string decode_png(const uint8_t* bytes, size_t size, const PngSizeCheck& check, PngPixels* out) {
  if (!is_png(bytes, size)) return "no PNG signature";
  uint32_t w = 0, h = 0;
  int depth = 0, type = -1, interlace = 0;
  const uint8_t* plte = nullptr;
  size_t plte_n = 0;
  const uint8_t* trns = nullptr;
  size_t trns_n = 0;
  // The zlib stream: where it lies in the file when it is one IDAT chunk (as
  // lumitex writes images below 1 GiB), else the chunks' data copied together.
  const uint8_t* stream = nullptr;
  size_t stream_n = 0;
  std::vector<uint8_t> joined;
  bool idat_seen = false, idat_done = false, iend = false;
  for (size_t at = 8; !iend;) {
    if (size - at < 12) return idat_seen ? "the file ends before its IEND chunk" : "the file ends before its image data";
    const uint32_t len = be32(bytes + at);
    const uint8_t* tag = bytes + at + 4;
    std::string name(reinterpret_cast<const char*>(tag), 4);
    for (char& c : name)  // chunk types are letters; a corrupt file's are shown readable
      if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) c = '?';
    if (len > 0x7FFFFFFFu || size - at - 12 < len) return "chunk " + name + " runs past the end of the file";
    const uint8_t* data = tag + 4;
    const bool critical = !(tag[0] & 0x20);
    const bool known = name == "IHDR" || name == "PLTE" || name == "IDAT" || name == "IEND" || name == "tRNS";
    if (critical && !known) return "unknown critical chunk " + name;
    if (at == 8 && name != "IHDR") return "the first chunk is " + name + ", not IHDR";
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // the fuzzers reach past CRCs (CMakeLists.txt)
    if (known && libdeflate_crc32(0, tag, size_t(len) + 4) != be32(data + len)) return "chunk " + name + " fails its CRC check";
#endif
    if (name == "IHDR") {
      if (at != 8) return "a second IHDR chunk";
      if (len != 13) return "an IHDR chunk of " + std::to_string(len) + " bytes (PNG has 13)";
      w = be32(data);
      h = be32(data + 4);
      depth = data[8];
      type = data[9];
      interlace = data[12];
      const bool valid = (type == 0 && (depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16)) ||
                         (type == 3 && (depth == 1 || depth == 2 || depth == 4 || depth == 8)) ||
                         ((type == 2 || type == 4 || type == 6) && (depth == 8 || depth == 16));
      if (w == 0 || h == 0 || w > 0x7FFFFFFFu || h > 0x7FFFFFFFu) return "image size " + std::to_string(w) + " x " + std::to_string(h);
      if (!valid) return "colour type " + std::to_string(type) + " at bit depth " + std::to_string(depth);
      if (data[10] != 0 || data[11] != 0 || interlace > 1) return "an unknown compression, filter or interlace method";
      if (interlace || depth < 8) return decode_png_spng(bytes, size, check, out);
    } else if (name == "PLTE") {
      if (idat_seen) return "a PLTE chunk after the image data";
      if (len == 0 || len % 3 != 0 || len > 768) return "a PLTE chunk of " + std::to_string(len) + " bytes";
      plte = data;
      plte_n = len / 3;
    } else if (name == "tRNS") {
      if (idat_seen) return "a tRNS chunk after the image data";
      trns = data;
      trns_n = len;
    } else if (name == "IDAT") {
      if (idat_done) return "IDAT chunks that are not consecutive";
      if (idat_seen && joined.empty()) joined.assign(stream, stream + stream_n);  // a second chunk
      if (idat_seen) joined.insert(joined.end(), data, data + len);
      idat_seen = true;
      stream = joined.empty() ? data : joined.data();
      stream_n = joined.empty() ? len : joined.size();
    } else if (name == "IEND") {
      iend = true;
    }
    if (idat_seen && name != "IDAT") idat_done = true;
    at += size_t(len) + 12;
  }
  if (!idat_seen) return "no image data (IDAT)";
  if (type == 3 && !plte) return "a palette image without a PLTE chunk";
  const int file_channels = type == 0 ? 1 : type == 2 ? 3 : type == 3 ? 1 : type == 4 ? 2 : 4;
  if (trns) {
    const size_t want = type == 0 ? 2 : type == 2 ? 6 : 0;
    if (type == 4 || type == 6) return "a tRNS chunk in an image with an alpha channel";
    if (type == 3 ? trns_n > plte_n : trns_n != want) return "a tRNS chunk of " + std::to_string(trns_n) + " bytes";
  }
  int channels = type == 0 ? 1 : type == 4 ? 2 : type == 6 ? 4 : 3;
  if (trns && channels < 4) channels = channels == 1 ? 2 : 4;
  if (check) {
    std::string refused = check(int(w), int(h), channels);
    if (!refused.empty()) return refused;
  }
  const size_t sample = size_t(depth / 8), bpp = size_t(file_channels) * sample, row = size_t(w) * bpp;
  const size_t raw_size = size_t(h) * (row + 1);
  // Deflate expands at most 1032 to 1: a stream too short for the image is
  // refused before anything that size is allocated.
  const std::string dims = std::to_string(w) + " x " + std::to_string(h);
  if (raw_size / 1032 > stream_n + 64) return "the image data is too short for a " + dims + " image";
  std::unique_ptr<uint8_t[]> raw(new uint8_t[raw_size + 8]);  // + 8: unpaeth_row reads past a row
  std::memset(raw.get() + raw_size, 0, 8);
  std::unique_ptr<libdeflate_decompressor, DecompressorFree> d(libdeflate_alloc_decompressor());
  if (!d) return "out of memory for the PNG decoder";
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  const libdeflate_result inflated = libdeflate_zlib_decompress(d.get(), stream, stream_n, raw.get(), raw_size, nullptr);
#else  // the deflate stream without zlib's header and adler32
  size_t used = 0;
  const libdeflate_result inflated = stream_n < 2 ? LIBDEFLATE_BAD_DATA
      : libdeflate_deflate_decompress_ex(d.get(), stream + 2, stream_n - 2, raw.get(), raw_size, &used, nullptr);
#endif
  switch (inflated) {
    case LIBDEFLATE_SUCCESS: break;
    case LIBDEFLATE_SHORT_OUTPUT: return "the image data holds fewer bytes than a " + dims + " image needs";
    case LIBDEFLATE_INSUFFICIENT_SPACE: return "the image data holds more bytes than a " + dims + " image needs";
    default: return "the image data is not a valid zlib stream";
  }
  std::vector<uint8_t>().swap(joined);
  out->width = int(w);
  out->height = int(h);
  out->channels = channels;
  out->sixteen_bit = depth == 16;
  const size_t n = size_t(w) * h;
  if (out->sixteen_bit) out->rgba16.resize(4 * n);
  else out->rgba8.resize(4 * n);
  // tRNS's transparent colour (types 0 and 2), compared at the sample's depth.
  uint16_t key[3] = {0, 0, 0};
  if (trns && type == 0) key[0] = key[1] = key[2] = uint16_t(trns[0] << 8 | trns[1]);
  if (trns && type == 2)
    for (int c = 0; c < 3; ++c) key[c] = uint16_t(trns[2 * c] << 8 | trns[2 * c + 1]);
  uint8_t pal[256][4];
  for (int i = 0; i < 256; ++i) {
    const bool in = size_t(i) < plte_n;
    for (int c = 0; c < 3; ++c) pal[i][c] = in ? plte[3 * i + c] : 0;
    pal[i][3] = size_t(i) < trns_n && type == 3 ? trns[i] : 255;
  }
  const std::vector<uint8_t> zeros(row + 8, 0);
  const uint8_t* prev = zeros.data();
  bool undone = false;  // the row's filter undone with the row above's
  for (uint32_t y = 0; y < h; ++y) {
    uint8_t* r = raw.get() + size_t(y) * (row + 1);
    if (r[0] > 4) return "row " + std::to_string(y) + " has filter type " + std::to_string(r[0]) + " (PNG has 0 to 4)";
    uint8_t* next = r + row + 1;
    if (undone) {
      undone = false;
    } else if (r[0] == 4 && y + 1 < h && next[0] == 4) {
      unpaeth_two(r + 1, next + 1, prev, row, bpp);
      undone = true;
    } else {
      unfilter_row(r[0], r + 1, prev, row, bpp);
    }
    const uint8_t* s = r + 1;
    prev = s;
    if (!out->sixteen_bit) {
      uint8_t* o = out->rgba8.data() + size_t(y) * w * 4;
      switch (type) {
        case 0:
          for (uint32_t x = 0; x < w; ++x, o += 4) {
            o[0] = o[1] = o[2] = s[x];
            o[3] = trns && s[x] == key[0] ? 0 : 255;
          }
          break;
        case 2:
          for (uint32_t x = 0; x < w; ++x, o += 4, s += 3) {
            o[0] = s[0];
            o[1] = s[1];
            o[2] = s[2];
            o[3] = trns && s[0] == key[0] && s[1] == key[1] && s[2] == key[2] ? 0 : 255;
          }
          break;
        case 3:
          for (uint32_t x = 0; x < w; ++x, o += 4) {
            if (size_t(s[x]) >= plte_n)
              return "pixel " + std::to_string(x) + " of row " + std::to_string(y) + " names palette entry " + std::to_string(s[x]) +
                     " of " + std::to_string(plte_n);
            std::memcpy(o, pal[s[x]], 4);
          }
          break;
        case 4:
          for (uint32_t x = 0; x < w; ++x, o += 4, s += 2) {
            o[0] = o[1] = o[2] = s[0];
            o[3] = s[1];
          }
          break;
        default:
          std::memcpy(o, s, size_t(w) * 4);
          break;
      }
    } else {
      uint16_t* o = out->rgba16.data() + size_t(y) * w * 4;
      auto at = [&](uint32_t x, int c) { return uint16_t(s[(size_t(x) * file_channels + c) * 2] << 8 | s[(size_t(x) * file_channels + c) * 2 + 1]); };
      for (uint32_t x = 0; x < w; ++x, o += 4)
        switch (type) {
          case 0: o[0] = o[1] = o[2] = at(x, 0); o[3] = trns && o[0] == key[0] ? 0 : 65535; break;
          case 2:
            for (int c = 0; c < 3; ++c) o[c] = at(x, c);
            o[3] = trns && o[0] == key[0] && o[1] == key[1] && o[2] == key[2] ? 0 : 65535;
            break;
          case 4: o[0] = o[1] = o[2] = at(x, 0); o[3] = at(x, 1); break;
          default:
            for (int c = 0; c < 4; ++c) o[c] = at(x, c);
            break;
        }
    }
  }
  return std::string();
}

namespace {

// kChoose's decision, with cn and cp the compressors of unfiltered and Paeth
// rows. When the sample is the whole image, *z is the chosen stream.
StatusOr<PngFilterChoice> choose_filter(const RowCompressor& cn, const RowCompressor& cp, int w, int h,
                                        int channels, const uint8_t* px, std::vector<uint8_t>* z) {
  const size_t row = size_t(w) * channels;
  const std::vector<std::pair<int, int>> bands = sample_bands(h);
  PngFilterChoice choice;
  if (bands.size() == 1) {  // the sample is the image: keep the smaller
    std::vector<uint8_t> zn = cn.compress(filter_rows(PngFilter::kNone, px, bands, row, channels));
    std::vector<uint8_t> zp = cp.compress(filter_rows(PngFilter::kPaeth, px, bands, row, channels));
    if (zn.empty() || zp.empty()) return Status::error("PNG encode: compression failed");
    choice.filter = zp.size() < zn.size() ? PngFilter::kPaeth : PngFilter::kNone;
    choice.sample_rows = h;
    *z = std::move(choice.filter == PngFilter::kPaeth ? zp : zn);
    return choice;
  }
  // Every other band first, and the rest only if that leaves it in doubt:
  // Paeth less than 12 % smaller and less than 25 % larger. A band's first rows have no
  // rows above them in deflate's window, which costs unfiltered rows more
  // than Paeth ones: the sample put Paeth at 0.85-1.06 of its whole-image
  // ratio (docs/BENCHMARKS.md), so Paeth must win it by 6 %. Where it wins
  // the first half by more than 12 %, the textured atlases measured (0.93-1.04
  // of the whole image's ratio there) leave it the smaller.
  size_t sn = 0, sp = 0;
  for (int half = 0; half < 2; ++half) {
    std::vector<std::pair<int, int>> part;
    for (size_t k = size_t(half); k < bands.size(); k += 2) part.push_back(bands[k]);
    const size_t n = cn.compress(filter_rows(PngFilter::kNone, px, part, row, channels)).size();
    const size_t p = cp.compress(filter_rows(PngFilter::kPaeth, px, part, row, channels)).size();
    if (n == 0 || p == 0) return Status::error("PNG encode: compression failed");
    sn += n;
    sp += p;
    for (auto [y0, y1] : part) choice.sample_rows += y1 - y0;
    if (25 * sp < 22 * sn || 4 * sp > 5 * sn) break;
  }
  choice.filter = 50 * sp < 47 * sn ? PngFilter::kPaeth : PngFilter::kNone;
  return choice;
}

}  // namespace

StatusOr<PngFilterChoice> choose_png_filter(int w, int h, int channels, const uint8_t* px, int level) {
  if (w <= 0 || h <= 0 || channels < 1 || channels > 4 || level < 1 || level > kPngMaxLevel)
    return Status::error("PNG filter choice: bad image shape or level");
  const size_t row = size_t(w) * channels;
  const RowCompressor cn(PngFilter::kNone, level, row, channels), cp(PngFilter::kPaeth, level, row, channels);
  if (!cn.ok() || !cp.ok()) return Status::error("PNG encode: out of memory for the compressor");
  std::vector<uint8_t> z;
  return choose_filter(cn, cp, w, h, channels, px, &z);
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
  std::unique_ptr<RowCompressor> unfiltered, paeth;
  auto compressor = [&](PngFilter f) -> const RowCompressor& {
    std::unique_ptr<RowCompressor>& c = f == PngFilter::kPaeth ? paeth : unfiltered;
    if (!c) c = std::make_unique<RowCompressor>(f, level, row, channels);
    return *c;
  };
  std::vector<uint8_t> z;  // the zlib stream of the filtered rows
  if (filter == PngFilter::kChoose) {
    const RowCompressor& cn = compressor(PngFilter::kNone);
    const RowCompressor& cp = compressor(PngFilter::kPaeth);
    if (!cn.ok() || !cp.ok()) return Status::error("PNG encode: out of memory for the compressor");
    StatusOr<PngFilterChoice> choice = choose_filter(cn, cp, w, h, channels, px, &z);
    if (!choice.ok()) return choice.status();
    filter = choice.value().filter;
  }
  if (z.empty()) {
    const RowCompressor& c = compressor(filter);
    if (!c.ok()) return Status::error("PNG encode: out of memory for the compressor");
    z = c.compress(filter_rows(filter, px, {{0, h}}, row, channels));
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
