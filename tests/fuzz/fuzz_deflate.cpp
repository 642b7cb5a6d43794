// libFuzzer target: lumitex's deflate encoders (formats/deflate.cpp) on
// arbitrary bytes: the hinted one with a chain depth and hints taken from the
// input's first bytes, and the runs-only one with a pixel size from them; each
// stream must inflate back (libdeflate) to exactly the input.
// Seeds: tests/fuzz/seeds_png/ (any bytes do).
#include <libdeflate.h>

#include <cstring>
#include <vector>

#include "formats/deflate.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  lumitex::DeflateOptions o;
  o.chain_depth = data[0] % 64;
  const size_t hints = data[1] % 8;
  size_t at = 2;
  for (size_t k = 0; k < hints && at + 2 <= size; ++k, at += 2)
    o.distances.push_back(1 + ((uint32_t(data[at]) << 8 | data[at + 1]) % 40000));  // some beyond the window
  const uint32_t pixel = 1 + data[0] % 8;
  for (const std::vector<uint8_t>& z : {lumitex::zlib_compress_hinted(data + at, size - at, o),
                                        lumitex::zlib_compress_runs(data + at, size - at, pixel)}) {
    std::vector<uint8_t> back(size - at + 1);
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    size_t got = 0;
    const libdeflate_result r = libdeflate_zlib_decompress(d, z.data(), z.size(), back.data(), back.size(), &got);
    libdeflate_free_decompressor(d);
    if (r != LIBDEFLATE_SUCCESS || got != size - at || std::memcmp(back.data(), data + at, got) != 0) __builtin_trap();
  }
  return 0;
}
