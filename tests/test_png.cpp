// PNG and JPEG without OpenImageIO: lumitex's libdeflate writer and its reader
// give back exactly the pixels written, for every channel count and
// level, and agree with OpenImageIO (libpng) on files lumitex did not write:
// 16-bit, palette with transparency, grey; libjpeg-turbo gives OpenImageIO's
// JPEG samples, and at 1/2-1/8 of the size nearly its mip levels. And the point
// of it: a PNG export of a scene with PNG or JPEG textures never loads
// OpenImageIO, while a JPEG export does.
#include <gtest/gtest.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <tuple>

#include "formats/image_io.h"
#include "formats/png_codec.h"
#include "tests/test_util.h"

using namespace lumitex;

namespace {

// What libpng (through OpenImageIO) decodes the bytes to, as 8-bit samples,
// colour not multiplied by alpha.
std::vector<uint8_t> oiio_decode(const std::vector<uint8_t>& png, int* w, int* h, int* nc) {
  OIIO::Filesystem::IOMemReader mem(png.data(), png.size());
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  void* proxy = &mem;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  auto in = OIIO::ImageInput::open("x.png", &config, &mem);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  *w = in->spec().width;
  *h = in->spec().height;
  *nc = in->spec().nchannels;
  std::vector<uint8_t> px(size_t(*w) * *h * *nc);
  EXPECT_TRUE(in->read_image(0, 0, 0, *nc, OIIO::TypeDesc::UINT8, px.data()));
  return px;
}

// A dithered gradient like an atlas's, plus noise: something to compress.
std::vector<uint8_t> test_pixels(int w, int h, int nc, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> px(size_t(w) * h * nc);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < nc; ++c)
        px[(size_t(y) * w + x) * nc + c] = uint8_t((x * 255 / std::max(1, w - 1) + ((x ^ y) & 7) + (rng() % 3) + 40 * c) & 255);
  return px;
}

// The filter-type byte of every row of a PNG lumitex wrote (IDAT inflated by zlib).
std::vector<uint8_t> row_filters(const std::vector<uint8_t>& png, size_t row_bytes, int h) {
  std::vector<uint8_t> z;
  for (size_t at = 8; at + 12 <= png.size();) {
    const size_t n = size_t(png[at]) << 24 | size_t(png[at + 1]) << 16 | size_t(png[at + 2]) << 8 | png[at + 3];
    if (std::memcmp(&png[at + 4], "IDAT", 4) == 0) z.insert(z.end(), &png[at + 8], &png[at + 8] + n);
    at += 12 + n;
  }
  std::vector<uint8_t> raw(size_t(h) * (row_bytes + 1));
  uLongf got = uLongf(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &got, z.data(), uLong(z.size())), Z_OK);
  EXPECT_EQ(got, raw.size());
  std::vector<uint8_t> types;
  for (int y = 0; y < h; ++y) types.push_back(raw[size_t(y) * (row_bytes + 1)]);
  return types;
}

// A 16-bit PNG written by OpenImageIO (libpng), in memory: lumitex writes 8-bit only.
std::vector<uint8_t> png16_by_oiio(int w, int h, int nc, const std::vector<uint16_t>& px) {
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput vec(bytes);
  auto out = OIIO::ImageOutput::create("png");
  EXPECT_TRUE(out && out->set_ioproxy(&vec));
  if (!out) return {};
  EXPECT_TRUE(out->open("m.png", OIIO::ImageSpec(w, h, nc, OIIO::TypeDesc::UINT16)));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, px.data()));
  EXPECT_TRUE(out->close());
  return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

void put32(std::vector<uint8_t>& o, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) o.push_back(uint8_t(v >> s));
}
void chunk(std::vector<uint8_t>& o, const char* type, const std::vector<uint8_t>& d) {
  put32(o, uint32_t(d.size()));
  std::vector<uint8_t> td(type, type + 4);
  td.insert(td.end(), d.begin(), d.end());
  o.insert(o.end(), td.begin(), td.end());
  put32(o, uint32_t(crc32(0, td.data(), uInt(td.size()))));
}

// A PNG file assembled by hand: IHDR, then `chunks` (name, data) in order,
// then `raw` (the filtered rows) compressed by zlib at `level` into `idats`
// IDAT chunks, then IEND.
std::vector<uint8_t> png_file(uint32_t w, uint32_t h, int depth, int type, bool interlace,
                              const std::vector<std::pair<const char*, std::vector<uint8_t>>>& chunks,
                              const std::vector<uint8_t>& raw, int level = 6, size_t idats = 1) {
  std::vector<uint8_t> o = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'}, ihdr;
  put32(ihdr, w);
  put32(ihdr, h);
  ihdr.insert(ihdr.end(), {uint8_t(depth), uint8_t(type), 0, 0, uint8_t(interlace)});
  chunk(o, "IHDR", ihdr);
  for (const auto& c : chunks) chunk(o, c.first, c.second);
  uLongf n = compressBound(uLong(raw.size()));
  std::vector<uint8_t> z(n);
  compress2(z.data(), &n, raw.data(), uLong(raw.size()), level);
  z.resize(n);
  for (size_t i = 0; i < idats; ++i)
    chunk(o, "IDAT", std::vector<uint8_t>(z.begin() + z.size() * i / idats, z.begin() + z.size() * (i + 1) / idats));
  chunk(o, "IEND", {});
  return o;
}

// A 4 x 2 palette PNG with a tRNS chunk, assembled by hand (zlib for IDAT).
std::vector<uint8_t> palette_png() {
  return png_file(4, 2, 8, 3, false,
                  {{"PLTE", {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30}},
                   {"tRNS", {255, 128, 0}}},  // entry 3 has none: opaque
                  {0, 0, 1, 2, 3, 0, 3, 2, 1, 0}, 9);
}

}  // namespace

TEST(Png, EveryChannelCountLevelAndFilterDecodesToThePixelsWritten) {
  for (int nc = 1; nc <= 4; ++nc)
    for (int level : {0, 1, 6, kPngDefaultLevel, kPngMaxLevel})
      for (PngFilter filter : {PngFilter::kChoose, PngFilter::kNone, PngFilter::kPaeth})
      for (auto [w, h] : {std::pair{1, 1}, std::pair{37, 5}, std::pair{256, 64}, std::pair{45, 300}}) {
        SCOPED_TRACE("channels " + std::to_string(nc) + " level " + std::to_string(level) + " filter " +
                     std::to_string(int(filter)) + " " + std::to_string(w) + "x" + std::to_string(h));
        std::vector<uint8_t> px = test_pixels(w, h, nc, unsigned(nc * 100 + level));
        PngOptions o;
        o.compression_level = level;
        o.filter = filter;
        StatusOr<std::vector<uint8_t>> png = encode_png(w, h, nc, px.data(), o);
        ASSERT_TRUE(png.ok()) << png.status().message();
        // libpng, through OpenImageIO, checks every chunk's CRC and the adler32.
        int ow = 0, oh = 0, onc = 0;
        EXPECT_EQ(oiio_decode(png.value(), &ow, &oh, &onc), px);
        EXPECT_EQ(ow, w);
        EXPECT_EQ(oh, h);
        EXPECT_EQ(onc, nc);
        // lumitex's reader spreads grey to RGB and fills alpha.
        PngPixels sp;
        ASSERT_EQ(decode_png(png.value().data(), png.value().size(), nullptr, &sp), "");
        EXPECT_EQ(sp.channels, nc);
        ASSERT_FALSE(sp.sixteen_bit);
        ASSERT_EQ(sp.rgba8.size(), size_t(w) * h * 4);
        size_t wrong = 0;
        for (size_t i = 0; i < size_t(w) * h; ++i)
          for (int c = 0; c < 4; ++c) {
            int want = nc >= 3 ? (c < 3 ? px[i * nc + c] : nc == 4 ? px[i * nc + 3] : 255)
                               : (c < 3 ? px[i * nc] : nc == 2 ? px[i * nc + 1] : 255);
            wrong += sp.rgba8[4 * i + c] != want;
          }
        EXPECT_EQ(wrong, 0u);
      }
}

namespace {

// A PNG whose rows are random bytes behind random filter types (half of them
// Paeth), so every filter meets every kind of byte: colour type `type` at `depth` bits, with a
// tRNS chunk or not (types 0, 2, 3), Adam7-interlaced or not. Some pixels of
// unfiltered rows are the tRNS colour, so it is met.
std::vector<uint8_t> random_png(int w, int h, int type, int depth, bool trns, bool interlace, unsigned seed) {
  std::mt19937 rng(seed);
  const int channels = type == 2 ? 3 : type == 4 ? 2 : type == 6 ? 4 : 1;
  const int bits = channels * depth;
  const uint16_t key_max = uint16_t((1u << depth) - 1);
  const uint16_t key[3] = {uint16_t(rng() & key_max), uint16_t(rng() & key_max), uint16_t(rng() & key_max)};
  std::vector<uint8_t> raw;
  auto rows = [&](int pw, int ph) {
    if (pw <= 0 || ph <= 0) return;
    const size_t row = (size_t(pw) * bits + 7) / 8;
    for (int y = 0; y < ph; ++y) {
      // Half the rows Paeth, so runs of them (undone two at a time) are met.
      const uint8_t f = uint8_t(std::min<uint32_t>(rng() % 8, 4));
      raw.push_back(f);
      const size_t at = raw.size();
      for (size_t i = 0; i < row; ++i) raw.push_back(uint8_t(rng()));
      if (f == 0 && trns && depth >= 8 && type != 3)
        for (int x = 0; x < pw; x += 5)
          for (int c = 0; c < channels; ++c) {
            const uint16_t v = key[type == 2 ? c : 0];
            if (depth == 16) { raw[at + (size_t(x) * channels + c) * 2] = uint8_t(v >> 8); raw[at + (size_t(x) * channels + c) * 2 + 1] = uint8_t(v); }
            else raw[at + size_t(x) * channels + c] = uint8_t(v);
          }
    }
  };
  if (!interlace) rows(w, h);
  else {
    const int x0[7] = {0, 4, 0, 2, 0, 1, 0}, y0[7] = {0, 0, 4, 0, 2, 0, 1}, dx[7] = {8, 8, 4, 4, 2, 2, 1}, dy[7] = {8, 8, 8, 4, 4, 2, 2};
    for (int p = 0; p < 7; ++p) rows((w - x0[p] + dx[p] - 1) / dx[p], (h - y0[p] + dy[p] - 1) / dy[p]);
  }
  std::vector<std::pair<const char*, std::vector<uint8_t>>> chunks = {{"tEXt", {'a', 0, 'b'}}};  // ancillary: skipped
  if (type == 3) {
    std::vector<uint8_t> plte(3 << depth);
    for (uint8_t& b : plte) b = uint8_t(rng());
    chunks.push_back({"PLTE", plte});
  }
  if (trns) {
    std::vector<uint8_t> t;
    if (type == 3) for (int i = 0; i < (1 << depth) / 2 + 1; ++i) t.push_back(uint8_t(rng()));
    else for (int c = 0; c < (type == 2 ? 3 : 1); ++c) { t.push_back(uint8_t(key[c] >> 8)); t.push_back(uint8_t(key[c])); }
    chunks.push_back({"tRNS", t});
  }
  return png_file(uint32_t(w), uint32_t(h), depth, type, interlace, chunks, raw, 6, 2);
}

}  // namespace

// lumitex's reader against libspng on every colour type and bit depth, with
// and without tRNS, interlaced or not, odd sizes: the same samples, bit for bit.
TEST(Png, EveryColourTypeAndDepthDecodesAsLibspngDecodesIt) {
  int compared = 0;
  for (int type : {0, 2, 3, 4, 6})
    for (int depth : {1, 2, 4, 8, 16})
      for (bool trns : {false, true})
        for (bool interlace : {false, true})
          for (auto [w, h] : {std::pair{1, 1}, std::pair{37, 23}, std::pair{5, 64}}) {
            const bool valid = type == 0 || (type == 3 ? depth <= 8 : depth >= 8);
            if (!valid || (trns && (type == 4 || type == 6))) continue;
            SCOPED_TRACE("type " + std::to_string(type) + " depth " + std::to_string(depth) + " tRNS " + std::to_string(trns) +
                         " interlace " + std::to_string(interlace) + " " + std::to_string(w) + "x" + std::to_string(h));
            const std::vector<uint8_t> png = random_png(w, h, type, depth, trns, interlace, unsigned(type * 1000 + depth * 10 + w));
            PngPixels px;
            ASSERT_EQ(decode_png(png.data(), png.size(), nullptr, &px), "");
            ASSERT_EQ(px.width, w);
            ASSERT_EQ(px.height, h);
            EXPECT_EQ(px.channels, (type == 0 ? 1 : type == 4 ? 2 : type == 6 ? 4 : 3) + (trns ? 1 : 0));
            ASSERT_EQ(px.sixteen_bit, depth == 16);
            // libspng, what lumitex read every PNG with before its own reader.
            PngPixels want;
            ASSERT_EQ(decode_png_spng(png.data(), png.size(), nullptr, &want), "");
            ASSERT_EQ(want.channels, px.channels);
            if (depth == 16) {
              ASSERT_EQ(want.rgba16.size(), px.rgba16.size());
              ASSERT_EQ(std::memcmp(want.rgba16.data(), px.rgba16.data(), 2 * want.rgba16.size()), 0);
            } else {
              ASSERT_EQ(want.rgba8.size(), px.rgba8.size());
              ASSERT_EQ(std::memcmp(want.rgba8.data(), px.rgba8.data(), want.rgba8.size()), 0);
            }
            ++compared;
          }
  EXPECT_EQ(compared, 3 * (5 * 2 * 2 + 4 * 2 * 2 + 2 * 2 * 2 + 2 * 2 + 2 * 2));
}

// Broken files are errors that say what is wrong, never a crash or a huge
// allocation: every prefix of a file, every byte of it changed, a bad CRC, a
// filter type past 4, a palette index past the palette, a size no data fits.
TEST(Png, BrokenFilesAreClearErrors) {
  const std::vector<uint8_t> good = random_png(19, 11, 2, 8, true, false, 5);
  PngPixels whole;
  ASSERT_EQ(decode_png(good.data(), good.size(), nullptr, &whole), "");
  for (size_t n = 0; n < good.size(); ++n) {
    PngPixels px;
    const std::string e = decode_png(good.data(), n, nullptr, &px);
    if (n < good.size() - 12) EXPECT_NE(e, "") << n;  // without all of the image data or its IEND
  }
  for (size_t i = 8; i < good.size(); ++i) {
    std::vector<uint8_t> b = good;
    b[i] ^= 0x10;
    PngPixels px;
    const std::string e = decode_png(b.data(), b.size(), nullptr, &px);
    // Bytes 37-47 are the tEXt chunk but its length, skipped; a chunk renamed by
    // the change may be skipped too (tRNS to dRNS), anything else fails.
    if (i >= 37 && i < 48) EXPECT_EQ(e, "") << i;
    if (i >= 37 && i < 48) EXPECT_EQ(px.rgba8, whole.rgba8) << i;
  }
  std::vector<uint8_t> odd = good;
  odd[37] = 0x01;  // the tEXt chunk's type, now not a letter
  PngPixels unread;
  EXPECT_NE(decode_png(odd.data(), odd.size(), nullptr, &unread).find("unknown critical chunk ?EXt"), std::string::npos);
  std::vector<uint8_t> crc = good;
  crc[8 + 8 + 2] ^= 1;  // IHDR's height
  PngPixels px;
  EXPECT_NE(decode_png(crc.data(), crc.size(), nullptr, &px).find("chunk IHDR fails its CRC check"), std::string::npos);

  auto assemble = [](uint32_t w, uint32_t h, int type, const std::vector<uint8_t>& raw, const std::vector<uint8_t>& plte) {
    std::vector<std::pair<const char*, std::vector<uint8_t>>> chunks;
    if (!plte.empty()) chunks.push_back({"PLTE", plte});
    return png_file(w, h, 8, type, false, chunks, raw);
  };
  std::vector<uint8_t> f = assemble(2, 2, 0, {0, 1, 2, 7, 3, 4}, {});
  EXPECT_NE(decode_png(f.data(), f.size(), nullptr, &px).find("row 1 has filter type 7"), std::string::npos);
  std::vector<uint8_t> p = assemble(2, 1, 3, {0, 1, 2}, {9, 9, 9, 8, 8, 8});
  EXPECT_NE(decode_png(p.data(), p.size(), nullptr, &px).find("names palette entry 2 of 2"), std::string::npos);
  std::vector<uint8_t> shorter = assemble(2, 2, 0, {0, 1, 2, 0, 3}, {});
  EXPECT_NE(decode_png(shorter.data(), shorter.size(), nullptr, &px).find("fewer bytes than a 2 x 2 image"), std::string::npos);
  std::vector<uint8_t> longer = assemble(2, 2, 0, {0, 1, 2, 0, 3, 4, 5}, {});
  EXPECT_NE(decode_png(longer.data(), longer.size(), nullptr, &px).find("more bytes than a 2 x 2 image"), std::string::npos);
  // 2^31-1 squared: refused by the data's length, before any allocation.
  std::vector<uint8_t> huge = assemble(0x7FFFFFFF, 0x7FFFFFFF, 6, {0, 1, 2, 3, 4}, {});
  EXPECT_NE(decode_png(huge.data(), huge.size(), nullptr, &px).find("too short for a 2147483647 x 2147483647 image"), std::string::npos);
}

TEST(Png, HigherLevelsAreSmallerAndBadArgumentsAreRefused) {
  std::vector<uint8_t> px = test_pixels(512, 256, 3, 7);
  // Strictly smaller unfiltered; never larger with the filter chosen (levels
  // 1 to 7 compress Paeth rows at the same level 1).
  size_t last = SIZE_MAX, last_chosen = SIZE_MAX;
  for (int level : {0, 1, 6, 12}) {
    PngOptions o;
    o.compression_level = level;
    o.filter = PngFilter::kNone;
    StatusOr<std::vector<uint8_t>> png = encode_png(512, 256, 3, px.data(), o);
    ASSERT_TRUE(png.ok());
    EXPECT_LT(png.value().size(), last) << "level " << level;
    last = png.value().size();
    o.filter = PngFilter::kChoose;
    png = encode_png(512, 256, 3, px.data(), o);
    ASSERT_TRUE(png.ok());
    EXPECT_LE(png.value().size(), last_chosen) << "level " << level;
    EXPECT_LE(png.value().size(), last) << "level " << level;
    last_chosen = png.value().size();
  }
  PngOptions bad;
  bad.compression_level = 13;
  StatusOr<std::vector<uint8_t>> r = encode_png(4, 4, 3, px.data(), bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("outside 0..12"), std::string::npos) << r.status().message();
  EXPECT_FALSE(encode_png(0, 4, 3, px.data()).ok());
  EXPECT_FALSE(encode_png(4, 4, 5, px.data()).ok());
}

// The dithered image compresses smaller unfiltered, the textured one smaller
// Paeth-filtered. The chosen filter is the one that is smaller on the
// whole image, on every row, and the output is then that filter's, byte for
// byte; level 0 stores rows unfiltered.
// The 4x4 ordered dither of smooth light (what an untextured atlas holds),
// and a smooth texture with sensor-like noise; columns from `textured_from`
// on are textured in the first (so 0 makes it the second).
std::vector<uint8_t> filter_test_image(int w, int h, int textured_from) {
  static const int kBayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  std::vector<uint8_t> px(size_t(w) * h * 3);
  std::mt19937 rng(5);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double light = 80.0 + 6.0 * std::sin(x / 150.0 + c) + 4.0 * std::cos(y / 120.0);
        const double tex = 128.0 + 90.0 * std::sin(x / 23.0 + c) * std::cos(y / 31.0) + double(rng() % 5);
        px[(size_t(y) * w + x) * 3 + c] = x >= textured_from ? uint8_t(std::lround(tex))
                                                             : uint8_t(std::floor(light + (kBayer[y & 3][x & 3] + 0.5) / 16.0));
      }
  return px;
}

TEST(Png, RowsAreFilteredTheWayThatCompressesSmaller) {
  const int w = 512, h = 512;
  const std::vector<uint8_t> dithered = filter_test_image(w, h, w), textured = filter_test_image(w, h, 0);
  auto encode = [&](const std::vector<uint8_t>& px, PngFilter f, int level) {
    PngOptions o;
    o.filter = f;
    o.compression_level = level;
    StatusOr<std::vector<uint8_t>> png = encode_png(w, h, 3, px.data(), o);
    EXPECT_TRUE(png.ok());
    return png.ok() ? png.value() : std::vector<uint8_t>();
  };
  for (auto [px, name, smaller] : {std::tuple{&dithered, "dithered", uint8_t(0)}, std::tuple{&textured, "textured", uint8_t(4)}}) {
    SCOPED_TRACE(name);
    const std::vector<uint8_t> none = encode(*px, PngFilter::kNone, kPngDefaultLevel);
    const std::vector<uint8_t> paeth = encode(*px, PngFilter::kPaeth, kPngDefaultLevel);
    const std::vector<uint8_t> chosen = encode(*px, PngFilter::kChoose, kPngDefaultLevel);
    EXPECT_LT(smaller == 0 ? none.size() : paeth.size(), smaller == 0 ? paeth.size() : none.size());
    EXPECT_EQ(chosen, smaller == 0 ? none : paeth);
    EXPECT_EQ(row_filters(chosen, size_t(w) * 3, h), std::vector<uint8_t>(h, smaller));
    EXPECT_EQ(row_filters(encode(*px, PngFilter::kChoose, 0), size_t(w) * 3, h), std::vector<uint8_t>(h, 0));
  }
  int last = 0;
  for (int level = 0; level <= kPngMaxLevel; ++level) {  // from 0 (stored) to 12, never lower for a higher level
    EXPECT_GE(png_paeth_level(level), last) << level;
    last = png_paeth_level(level);
  }
  EXPECT_EQ(png_paeth_level(0), 0);
  EXPECT_EQ(png_paeth_level(kPngDefaultLevel), 1);
  EXPECT_EQ(png_paeth_level(kPngMaxLevel), kPngMaxLevel);
}

// The filter is chosen on half the sample's bands (4 of 8, 64 rows) when they
// leave no doubt: Paeth more than 12 % smaller (textured, or 3/8 textured),
// or more than 25 % larger (dithered): the filter that is smaller on the
// whole image. Else on all 8 (23/32 dithered, 9/32 textured), where Paeth
// must win by 6 %: the choice is then within 6 % of the smaller here. (With
// libdeflate 1 for Paeth rows the mix was 1/4 textured; the runs-only
// encoder's larger Paeth rows leave that one to unfiltered rows, 5.5 % larger,
// and at 188/256 to unfiltered rows 8.8 % larger: docs/BENCHMARKS.md.)
// An image of at most 256 rows is its own sample.
TEST(Png, HalfTheSampleDecidesWhenItLeavesNoDoubt) {
  const int w = 256, h = 1024;
  for (auto [textured_from, filter, rows] : {std::tuple{0, PngFilter::kPaeth, 64}, std::tuple{160, PngFilter::kPaeth, 64},
                                             std::tuple{184, PngFilter::kPaeth, 128}, std::tuple{256, PngFilter::kNone, 64}}) {
    SCOPED_TRACE(textured_from);
    const std::vector<uint8_t> px = filter_test_image(w, h, textured_from);
    StatusOr<PngFilterChoice> c = choose_png_filter(w, h, 3, px.data(), kPngDefaultLevel);
    ASSERT_TRUE(c.ok()) << c.status().message();
    EXPECT_EQ(c.value().filter, filter);
    EXPECT_EQ(c.value().sample_rows, rows);
    size_t bytes[2];
    for (PngFilter f : {PngFilter::kNone, PngFilter::kPaeth}) {
      PngOptions o;
      o.filter = f;
      StatusOr<std::vector<uint8_t>> png = encode_png(w, h, 3, px.data(), o);
      ASSERT_TRUE(png.ok());
      bytes[f == PngFilter::kPaeth] = png.value().size();
    }
    const bool paeth = c.value().filter == PngFilter::kPaeth;
    const size_t chosen = bytes[paeth], other = bytes[!paeth];
    if (rows == 64) EXPECT_LT(chosen, other);
    else EXPECT_LT(double(chosen), 1.06 * double(other));
  }
  const std::vector<uint8_t> small = filter_test_image(w, 256, 0);
  StatusOr<PngFilterChoice> c = choose_png_filter(w, 256, 3, small.data(), kPngDefaultLevel);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.value().sample_rows, 256);
  EXPECT_FALSE(choose_png_filter(w, 256, 3, small.data(), 0).ok());
}

TEST(Png, FilesLumitexDidNotWriteDecodeAsOpenImageIoDecodesThem) {
  // 16-bit RGB, written by OpenImageIO (libpng): decode_image gives v / 65535.
  const int w = 9, h = 3;
  std::vector<uint16_t> px16(w * h * 3);
  for (size_t i = 0; i < px16.size(); ++i) px16[i] = uint16_t(i * 2411 + 17);
  std::vector<uint8_t> bytes = png16_by_oiio(w, h, 3, px16);
  ASSERT_FALSE(bytes.empty());
  StatusOr<TextureLevel> lv = decode_image("16bit.png", bytes, false);
  ASSERT_TRUE(lv.ok()) << lv.status().message();
  ASSERT_EQ(lv.value().width, w);
  ASSERT_EQ(lv.value().height, h);
  for (size_t i = 0; i < size_t(w) * h; ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(lv.value().texels[i][c], px16[i * 3 + c] / 65535.0f) << i;
    EXPECT_EQ(lv.value().texels[i].a, 1.0f);
  }
  // Palette with tRNS: the same RGBA as libpng.
  std::vector<uint8_t> pal = palette_png();
  int ow, oh, onc;
  std::vector<uint8_t> ref = oiio_decode(pal, &ow, &oh, &onc);
  ASSERT_EQ(onc, 4);
  StatusOr<TextureLevel> p = decode_image("palette.png", pal, false);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_EQ(p.value().texels.size(), 8u);
  for (size_t i = 0; i < 8; ++i)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(std::lround(p.value().texels[i][c] * 255), ref[i * 4 + c]) << i << " " << c;
  EXPECT_EQ(ref[1 * 4 + 3], 128);  // entry 1 half transparent: the fixture is what it says
  // A corrupt IDAT is an error naming the image, not a crash.
  std::vector<uint8_t> broken = pal;
  broken[broken.size() - 20] ^= 0x55;
  StatusOr<TextureLevel> b = decode_image("broken.png", broken, false);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("broken.png"), std::string::npos) << b.status().message();
}

namespace {

// How many OpenImageIO libraries a lumitex run initialises (the dynamic
// loader's own account, LD_DEBUG=libs).
int oiio_libraries_loaded(const std::string& args) {
  std::string log = test::temp_dir("png_ld") + "/ld.txt";
  std::string cmd = std::string("LD_DEBUG=libs ") + LUMITEX_BINARY + " " + args + " >/dev/null 2>" + log;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::string text = test::slurp(log);
  int n = 0;
  for (size_t at = 0; (at = text.find("calling init: ", at)) != std::string::npos; ++at)
    if (text.compare(text.find_last_of('/', text.find('\n', at)) + 1, 14, "libOpenImageIO") == 0) ++n;
  return n;
}

}  // namespace

TEST(Png, AnExportToPngLoadsOpenImageIoOnlyWhenAFormatNeedsIt) {
  for (const char* ex : {"curved_spot", "spot_room"}) {  // no texture; a PNG texture
    std::string out = test::temp_dir(std::string("png_lazy_") + ex);
    EXPECT_EQ(oiio_libraries_loaded("export " + test::source_path(std::string("examples/") + ex + "/scene.gltf") + " -o " + out + " --quiet"), 0)
        << ex;
  }
  std::string out = test::temp_dir("png_lazy_jpeg");
  EXPECT_GE(oiio_libraries_loaded("export " + test::source_path("examples/curved_spot/scene.gltf") + " -o " + out +
                                  " --quiet --image-format jpeg"),
            1);
}

TEST(Png, AMissingImageModuleIsAClearError) {
  std::string out = test::temp_dir("png_nomodule");
  std::string err = out + "/err.txt";
  std::string cmd = std::string("LUMITEX_OIIO_MODULE=/nonexistent/liblumitex_oiio.so ") + LUMITEX_BINARY + " export " +
                    test::source_path("examples/curved_spot/scene.gltf") + " -o " + out + "/o --quiet --image-format jpeg 2>" + err;
  int rc = std::system(cmd.c_str());
  std::string text = test::slurp(err);
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 0) << text;
  EXPECT_NE(text.find("cannot load liblumitex_oiio.so"), std::string::npos) << text;
  EXPECT_NE(text.find("/nonexistent/liblumitex_oiio.so"), std::string::npos) << text;
  // And a PNG export does not need it at all.
  cmd = std::string("LUMITEX_OIIO_MODULE=/nonexistent/liblumitex_oiio.so ") + LUMITEX_BINARY + " export " +
        test::source_path("examples/spot_room/scene.gltf") + " -o " + out + "/p --quiet";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

TEST(Jpeg, DecodedAsOpenImageIoDecodesItAndAtReducedSizes) {
  const int w = 96, h = 64;
  std::vector<uint8_t> px = test_pixels(w, h, 3, 11);
  std::string dir = test::temp_dir("jpeg_decode");
  ImageWriteOptions o;
  o.format = ImageFormat::Jpeg;
  ASSERT_TRUE(write_image_rgb(dir + "/t.jpg", w, h, px.data(), o).ok());
  std::string text = test::slurp(dir + "/t.jpg");
  std::vector<uint8_t> bytes(text.begin(), text.end());
  int sw = 0, sh = 0;
  ASSERT_TRUE(encoded_image_size(bytes, &sw, &sh));
  EXPECT_EQ(sw, w);
  EXPECT_EQ(sh, h);
  // libjpeg-turbo here, libjpeg through OpenImageIO there: the same samples.
  OIIO::Filesystem::IOMemReader mem(bytes.data(), bytes.size());
  OIIO::ImageSpec config;
  void* proxy = &mem;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  auto in = OIIO::ImageInput::open("x.jpg", &config, &mem);
  ASSERT_TRUE(in);
  std::vector<uint8_t> ref(size_t(w) * h * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, ref.data()));
  StatusOr<TextureLevel> full = decode_image("t.jpg", bytes, false);
  ASSERT_TRUE(full.ok()) << full.status().message();
  ASSERT_EQ(full.value().width, w);
  size_t wrong = 0;
  for (size_t i = 0; i < size_t(w) * h; ++i)
    for (int c = 0; c < 3; ++c) wrong += std::lround(full.value().texels[i][c] * 255.0f) != ref[3 * i + c];
  EXPECT_EQ(wrong, 0u);
  // At 1/2, 1/4, 1/8: that size, and close to the box-filtered mip of the whole.
  Texture whole;
  whole.levels.push_back(full.value());
  build_mips(whole);
  for (int r = 1; r <= 3; ++r) {
    StatusOr<TextureLevel> part = decode_image("t.jpg", bytes, false, uint64_t(1) << 30, r);
    ASSERT_TRUE(part.ok());
    ASSERT_EQ(part.value().width, w >> r);
    ASSERT_EQ(part.value().height, h >> r);
    double diff = 0;
    for (size_t i = 0; i < part.value().texels.size(); ++i)
      for (int c = 0; c < 3; ++c) diff += std::fabs(part.value().texels[i][c] - whole.levels[r].texels[i][c]);
    // Measured 2.6 / 255 at 1/2 on this noise-like content: the DCT low-passes
    // differently from a 2 x 2 box.
    EXPECT_LT(diff / (3.0 * part.value().texels.size()), 4.0 / 255) << "level " << r;
  }
  // Deeper than 1/8 the decoder cannot go: 1/8 it is.
  StatusOr<TextureLevel> deep = decode_image("t.jpg", bytes, false, uint64_t(1) << 30, 7);
  ASSERT_TRUE(deep.ok());
  EXPECT_EQ(deep.value().width, w >> 3);
}

TEST(Png, DecodedAtAReducedSizeIsTheMipLevelOfTheWhole) {
  // decode_image builds a PNG's level r from bands of 2^r rows: the same floats
  // as the whole image's mip chain (so dropping levels changes no texel), for
  // 8- and 16-bit, colour and data; a size 2^r does not divide comes whole.
  const int w = 96, h = 64;
  for (bool sixteen : {false, true})
    for (bool srgb : {true, false}) {
      SCOPED_TRACE(testing::Message() << (sixteen ? "16-bit" : "8-bit") << (srgb ? ", sRGB" : ", linear"));
      std::vector<uint8_t> bytes;
      if (!sixteen) {
        StatusOr<std::vector<uint8_t>> png = encode_png(w, h, 4, test_pixels(w, h, 4, 7).data());
        ASSERT_TRUE(png.ok());
        bytes = png.take();
      } else {
        std::vector<uint16_t> px(size_t(w) * h * 4);
        for (size_t i = 0; i < px.size(); ++i) px[i] = uint16_t((i * 2654435761u) >> 9);
        bytes = png16_by_oiio(w, h, 4, px);
        ASSERT_FALSE(bytes.empty());
      }
      StatusOr<TextureLevel> full = decode_image("t.png", bytes, srgb);
      ASSERT_TRUE(full.ok()) << full.status().message();
      Texture whole;
      whole.levels.push_back(full.value());
      build_mips(whole);
      for (int r = 1; r <= 5; ++r) {
        StatusOr<TextureLevel> part = decode_image("t.png", bytes, srgb, uint64_t(1) << 30, r);
        ASSERT_TRUE(part.ok());
        ASSERT_EQ(part.value().width, w >> r);
        ASSERT_EQ(part.value().height, h >> r);
        size_t differ = 0;
        for (size_t i = 0; i < part.value().texels.size(); ++i)
          differ += part.value().texels[i] != whole.levels[r].texels[i];
        EXPECT_EQ(differ, 0u) << "level " << r;
      }
      StatusOr<TextureLevel> odd = decode_image("t.png", bytes, srgb, uint64_t(1) << 30, 6);  // 96 % 64 != 0
      ASSERT_TRUE(odd.ok());
      EXPECT_EQ(odd.value().width, w);
    }
}

TEST(Jpeg, AJpegTexturedExportLoadsNoOpenImageIo) {
  // examples/spot_room with its floor texture as a JPEG.
  std::string dir = test::temp_dir("jpeg_scene");
  StatusOr<RgbImage> tiles = read_image_rgb8(test::source_path("examples/spot_room/floor_tiles.png"));
  ASSERT_TRUE(tiles.ok());
  ImageWriteOptions o;
  o.format = ImageFormat::Jpeg;
  ASSERT_TRUE(write_image_rgb(dir + "/floor_tiles.jpg", tiles.value().width, tiles.value().height, tiles.value().pixels.data(), o).ok());
  std::string gltf = test::slurp(test::source_path("examples/spot_room/scene.gltf"));
  size_t at = gltf.find("floor_tiles.png");
  ASSERT_NE(at, std::string::npos);
  gltf.replace(at, 15, "floor_tiles.jpg");
  std::filesystem::copy_file(test::source_path("examples/spot_room/scene.bin"), dir + "/scene.bin",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/scene.gltf") << gltf;
  EXPECT_EQ(oiio_libraries_loaded("export " + dir + "/scene.gltf -o " + dir + "/out --quiet"), 0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/scene_atlas_00.png"));
}
