// lumitex's deflate encoders (formats/deflate.h), read back by zlib's and
// libdeflate's inflaters: every kind of block the hinted one writes, the
// Huffman lengths at their limit, matches at the window's edge, the hints'
// bytes on dithered rows; and the runs-only encoder's streams and matches.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <libdeflate.h>

#include "formats/deflate.h"

namespace lumitex {
namespace {

// What zlib's inflater makes of the stream (Adler-32 checked), or a message.
std::string inflate_with_zlib(const std::vector<uint8_t>& z, size_t n, std::vector<uint8_t>* out) {
  out->assign(n + 1, 0);
  uLongf got = uLongf(out->size());
  const int rc = uncompress(out->data(), &got, z.data(), uLong(z.size()));
  if (rc != Z_OK) return "zlib uncompress returned " + std::to_string(rc);
  out->resize(got);
  return "";
}

// The same through libdeflate, which lumitex's PNG reader inflates with.
std::string inflate_with_libdeflate(const std::vector<uint8_t>& z, size_t n, std::vector<uint8_t>* out) {
  out->assign(n + 1, 0);
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  size_t got = 0;
  const libdeflate_result r = libdeflate_zlib_decompress(d, z.data(), z.size(), out->data(), out->size(), &got);
  libdeflate_free_decompressor(d);
  if (r != LIBDEFLATE_SUCCESS) return "libdeflate_zlib_decompress returned " + std::to_string(int(r));
  out->resize(got);
  return "";
}

void expect_round_trip(const std::vector<uint8_t>& in, const DeflateOptions& o, size_t* bytes = nullptr) {
  const std::vector<uint8_t> z = zlib_compress_hinted(in.data(), in.size(), o);
  std::vector<uint8_t> back;
  EXPECT_EQ(inflate_with_zlib(z, in.size(), &back), "");
  EXPECT_TRUE(back == in) << in.size() << " bytes in, " << back.size() << " out (zlib)";
  EXPECT_EQ(inflate_with_libdeflate(z, in.size(), &back), "");
  EXPECT_TRUE(back == in) << in.size() << " bytes in, " << back.size() << " out (libdeflate)";
  EXPECT_EQ(z, zlib_compress_hinted(in.data(), in.size(), o));  // deterministic
  if (bytes) *bytes = z.size();
}

TEST(Deflate, EveryKindOfInputInflatesBackWithZlib) {
  std::mt19937 rng(7);
  DeflateOptions none;  // no hints, a chain of 16
  DeflateOptions hinted;
  hinted.distances = {3, 12, 300, 1200};
  std::vector<std::vector<uint8_t>> inputs = {{}, {42}, {1, 2, 3}, {200, 143, 144, 255, 0}};
  for (size_t n = 1; n <= 40; ++n) {  // short noise: fixed codes, literals of 8 and 9 bits
    std::vector<uint8_t> in(n);
    for (uint8_t& b : in) b = uint8_t(rng());
    inputs.push_back(in);
  }
  inputs.push_back(std::vector<uint8_t>(1 << 20, 0));  // one byte over and over: 258-byte matches at distance 1
  std::vector<uint8_t> noise(200000);
  for (uint8_t& b : noise) b = uint8_t(rng());
  inputs.push_back(noise);
  // A 40 KB block repeated: its matches lie beyond the window and exactly at it.
  for (size_t period : {32768, 32769, 40000}) {
    std::vector<uint8_t> rep(period * 3);
    for (size_t i = 0; i < rep.size(); ++i) rep[i] = i < period ? uint8_t(rng() % 16) : rep[i - period];
    inputs.push_back(rep);
  }
  // Rows of dithered light, 100 pixels a row, as an atlas's.
  std::vector<uint8_t> rows;
  for (int y = 0; y < 300; ++y) {
    rows.push_back(0);
    for (int x = 0; x < 300; ++x) rows.push_back(uint8_t(60 + x / 40 + ((x + y) % 4 == 0)));
  }
  inputs.push_back(rows);
  for (const std::vector<uint8_t>& in : inputs) {
    SCOPED_TRACE(in.size());
    expect_round_trip(in, none);
    expect_round_trip(in, hinted);
    DeflateOptions literal_only;
    literal_only.chain_depth = 0;
    expect_round_trip(in, literal_only);
  }
}

// Random mixtures of what atlases hold (runs, copies from up to 40 KB back,
// noise) with random hints and chain depths: every stream inflates back.
TEST(Deflate, RandomMixturesInflateBack) {
  std::mt19937 rng(2024);
  for (int k = 0; k < 120; ++k) {
    std::vector<uint8_t> in;
    const size_t n = rng() % 60000;
    while (in.size() < n) {
      const size_t len = 1 + rng() % 600;
      switch (rng() % 3) {
        case 0: in.insert(in.end(), len, uint8_t(rng())); break;
        case 1:
          for (size_t i = 0; i < len; ++i) in.push_back(uint8_t(rng() % (1 + rng() % 256)));
          break;
        default:
          if (in.empty()) break;
          const size_t from = in.size() - 1 - rng() % std::min<size_t>(in.size(), 40000);
          for (size_t i = 0; i < len; ++i) {  // may overlap what it writes
            const uint8_t b = in[from + i];
            in.push_back(b);
          }
      }
    }
    DeflateOptions o;
    o.chain_depth = int(rng() % 40);
    for (int h = int(rng() % 6); h > 0; --h) o.distances.push_back(1 + rng() % 40000);  // some beyond the window
    SCOPED_TRACE(k);
    expect_round_trip(in, o);
  }
}

// Each block takes the smallest of its own codes, the fixed ones and stored.
TEST(Deflate, BlocksAreStoredOrFixedWhenThatIsSmaller) {
  std::mt19937 rng(3);
  std::vector<uint8_t> noise(300000);
  for (uint8_t& b : noise) b = uint8_t(rng());
  size_t bytes = 0;
  expect_round_trip(noise, DeflateOptions{}, &bytes);
  // Stored: 5 bytes a piece of at most 65535 bytes, the zlib header and Adler-32 (Huffman
  // codes of 8 bits a literal would add the end symbol and a header).
  EXPECT_LE(bytes, noise.size() + 10 * (noise.size() / 65535 + 1) + 6 + 1);  // a block of 64 K literals is two pieces
  // Three bytes: the fixed codes (3 + 3 x 8 or 9 + 7 bits) beat a code table.
  expect_round_trip({'a', 'b', 'c'}, DeflateOptions{}, &bytes);
  EXPECT_LE(bytes, 2u + 5u + 4u);
  expect_round_trip({200, 201, 202}, DeflateOptions{}, &bytes);
  EXPECT_LE(bytes, 2u + 5u + 4u);
}

// Fibonacci frequencies 1, 2, 3, 5, ... beside the end-of-block symbol's 1
// make the Huffman tree a chain 21 deep, past deflate's 15 bits (from 1, 1,
// 2, ... the extra 1 pairs them up, 12 deep); the lengths are limited, and
// zlib (which refuses an over-subscribed or over-long code) reads the block.
TEST(Deflate, HuffmanLengthsAreLimitedToFifteenBits) {
  std::vector<uint8_t> in;
  uint64_t a = 1, b = 2;
  for (int s = 0; s < 21; ++s) {
    in.insert(in.end(), size_t(a), uint8_t(s * 9));
    const uint64_t c = a + b;
    a = b;
    b = c;
  }
  std::shuffle(in.begin(), in.end(), std::mt19937(11));
  ASSERT_LT(in.size(), size_t(1) << 16);  // one block, so one code holds all 21
  DeflateOptions literal_only;
  literal_only.chain_depth = 0;
  size_t bytes = 0;
  expect_round_trip(in, literal_only, &bytes);
  EXPECT_LT(bytes, in.size() / 2);  // the skew is still coded: about 2 bits a byte, not stored
}

// Rows under a 4x4 dither of smooth light: the hints (a pixel and 4 pixels
// left, 1-5 rows up, 4 rows up 4 pixels either side) find the repeats the
// chain alone misses. On this one gradient zlib 6 is a little smaller (its
// chains are deeper); on the benchmark's atlases of many charts the hinted
// rows are 7 % smaller (docs/BENCHMARKS.md).
TEST(Deflate, DitheredRowsWithTheirHintsAreSmallerThanWithout) {
  static const int kBayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  const int w = 2048, h = 256;
  const uint32_t s = uint32_t(w) * 3 + 1;
  std::vector<uint8_t> rows;
  for (int y = 0; y < h; ++y) {
    rows.push_back(0);
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double dx = x - 900.0 - 40.0 * c, dy = y - 100.0;  // a light spot, as a lamp casts
        const double light = 50.0 + 120.0 * std::exp(-(dx * dx + dy * dy) / (2.0 * 500.0 * 500.0));
        rows.push_back(uint8_t(std::floor(light + (kBayer[y & 3][x & 3] + 0.5) / 16.0)));
      }
  }
  DeflateOptions o;
  o.chain_depth = 32;  // --png-level 7's
  o.distances = {3, 6, 12, s, 2 * s, 3 * s, 4 * s, 4 * s - 12, 4 * s + 12, 5 * s};
  size_t hinted = 0, unhinted = 0;
  expect_round_trip(rows, o, &hinted);
  expect_round_trip(rows, DeflateOptions{}, &unhinted);
  uLongf zn = compressBound(uLong(rows.size()));
  std::vector<uint8_t> z(zn);
  ASSERT_EQ(compress2(z.data(), &zn, rows.data(), uLong(rows.size()), 6), Z_OK);
  EXPECT_LT(double(hinted), 1.05 * double(zn)) << "zlib 6: " << zn;
  EXPECT_LT(double(hinted), 0.9 * double(unhinted));  // the hints, not the chain, find the rows above
}

// The runs-only encoder (Paeth rows): every input above and random mixtures,
// at pixel sizes from 1 byte to beyond the window, inflate back.
void expect_runs_round_trip(const std::vector<uint8_t>& in, uint32_t pixel, size_t* bytes = nullptr) {
  const std::vector<uint8_t> z = zlib_compress_runs(in.data(), in.size(), pixel);
  std::vector<uint8_t> back;
  EXPECT_EQ(inflate_with_zlib(z, in.size(), &back), "");
  EXPECT_TRUE(back == in) << in.size() << " bytes in, " << back.size() << " out (zlib), pixel " << pixel;
  EXPECT_EQ(inflate_with_libdeflate(z, in.size(), &back), "");
  EXPECT_TRUE(back == in) << in.size() << " bytes in, " << back.size() << " out (libdeflate), pixel " << pixel;
  EXPECT_EQ(z, zlib_compress_runs(in.data(), in.size(), pixel));  // deterministic
  if (bytes) *bytes = z.size();
}

TEST(Deflate, RunsOnlyStreamsInflateBack) {
  std::mt19937 rng(99);
  std::vector<std::vector<uint8_t>> inputs = {{}, {42}, {1, 2, 3}, {7, 7, 7, 7, 7}, {1, 2, 3, 1, 2, 3, 1, 2, 3}};
  inputs.push_back(std::vector<uint8_t>(1 << 20, 0));  // 258-byte matches, many blocks
  std::vector<uint8_t> noise(200000);
  for (uint8_t& b : noise) b = uint8_t(rng());
  inputs.push_back(noise);  // stored blocks
  for (int k = 0; k < 60; ++k) {  // runs of bytes and of pixels of 1-6 bytes, and noise
    std::vector<uint8_t> in;
    const size_t n = rng() % 150000;
    while (in.size() < n) {
      const size_t len = 1 + rng() % 700;
      if (rng() % 3 == 0) {
        for (size_t i = 0; i < len; ++i) in.push_back(uint8_t(rng() % (1 + rng() % 256)));
      } else {
        const size_t period = 1 + rng() % 6;
        std::vector<uint8_t> px(period);
        for (uint8_t& b : px) b = uint8_t(rng());
        for (size_t i = 0; i < len; ++i) in.push_back(px[i % period]);
      }
    }
    inputs.push_back(in);
  }
  for (const std::vector<uint8_t>& in : inputs)
    for (uint32_t pixel : {1u, 2u, 3u, 4u, 6u, 32768u, 40000u}) {
      SCOPED_TRACE(in.size());
      expect_runs_round_trip(in, pixel);
    }
}

// It matches a pixel back and a byte back, nothing else: a repeated 3-byte
// pixel shrinks to a few bytes when the pixel is 3 bytes and stays near a
// third of its size when it is said to be 4 (no byte equals the one before
// it: three literals, a bit and a half each); runs of 8 random bytes, which
// repeat nothing 8 bytes back, shrink by their runs a byte back.
TEST(Deflate, RunsOnlyMatchesAPixelOrAByteBack) {
  std::vector<uint8_t> pixels(300000), runs(300000);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = uint8_t(10 + 90 * (i % 3));
  std::mt19937 rng(4);
  for (size_t i = 0; i < runs.size(); i += 8) std::fill_n(runs.begin() + long(i), 8, uint8_t(rng()));
  size_t z3 = 0, z4 = 0, z8 = 0;
  expect_runs_round_trip(pixels, 3, &z3);
  expect_runs_round_trip(pixels, 4, &z4);
  expect_runs_round_trip(runs, 8, &z8);
  EXPECT_LT(z3, pixels.size() / 100);
  EXPECT_GT(z4, pixels.size() / 10);
  EXPECT_LT(z8, runs.size() * 4 / 10);  // a literal and a match of 7 each 8 bytes; literals alone: about 1.0
}

}  // namespace
}  // namespace lumitex
