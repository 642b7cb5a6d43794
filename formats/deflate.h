// lumitex's own deflate encoder (RFC 1951 in a zlib stream, RFC 1950), for
// atlas rows whose repeats sit at distances known in advance: an ordered
// dither's period across and down a row of pixels. libdeflate and zlib find
// matches only through hash chains, and in dithered light the chains fill with
// the near repeats, so the long match 4 rows up is reached only by a deep
// search (libdeflate needs level 7 to be no larger than zlib 6). Here those
// distances are tried first at every position, then a short hash chain for
// the rest (charts that repeat). docs/ENGINE.md, "Images"; the measurements in
// docs/BENCHMARKS.md.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lumitex {

struct DeflateOptions {
  // Distances (1..32768 bytes back) tried at every position before the hash
  // chain, e.g. a pixel left, the dither's period left, a row up.
  std::vector<uint32_t> distances;
  int chain_depth = 16;  // hash-chain candidates tried per position, at least 0
};

// A zlib stream of `n` bytes in dynamic-Huffman blocks; any inflater reads it.
// Deterministic: the same bytes for the same input and options.
std::vector<uint8_t> zlib_compress_hinted(const uint8_t* data, size_t n, const DeflateOptions& options);

// The fastest parse, for Paeth-filtered rows of textured light, where
// libdeflate's level 1 still spends most of its time hashing for matches
// that are rare: only runs, a match at least 4 bytes long one `pixel` (1..32768
// bytes) back or one byte back, else a literal; then the blocks' own Huffman
// codes as above. On the paper scene's atlases 1.10-1.12x libdeflate 1's bytes
// (0.89x zlib 6's on the same images unfiltered) at 4.3-4.8x its speed
// (docs/BENCHMARKS.md). A zlib stream any inflater reads; deterministic.
std::vector<uint8_t> zlib_compress_runs(const uint8_t* data, size_t n, uint32_t pixel);

}  // namespace lumitex
