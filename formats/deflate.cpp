// The parse: at each position the hinted distances, then up to chain_depth
// earlier positions with the same 4-byte hash, the longest match kept; one
// step of lazy evaluation (a longer match at the next byte wins, the byte
// going out as a literal). Then each block of symbols gets its own Huffman
// codes, at most 15 bits (7 for the code-length code), written canonically.
#include "formats/deflate.h"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "exporter/scratch.h"

namespace lumitex {
namespace {

constexpr uint32_t kWindow = 32768, kMinMatch = 3, kMaxMatch = 258;
constexpr uint32_t kNiceMatch = 258;  // a match this long ends the search
constexpr uint32_t kLazyBelow = 32;    // shorter matches look one byte ahead
constexpr uint32_t kInsertUpTo = 32;   // longer matches put only their last positions in the chains
constexpr uint32_t kFarThree = 4096;   // a 3-byte match farther back costs more than 3 literals
constexpr int kMaxHashBits = 16;  // also the ring of chain links, indexed by position mod its size
constexpr uint32_t kNone = 0xffffffffu;
constexpr size_t kBlockSymbols = 1u << 16;
constexpr int kLitLenCodes = 286, kFixedLitLen = 288, kDistCodes = 30, kLenCodes = 19;

inline uint32_t load32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline uint32_t hash4(const uint8_t* p, int bits) { return (load32(p) * 2654435761u) >> (32 - bits); }

// Bytes equal at p and q, up to `limit`.
inline uint32_t match_length(const uint8_t* p, const uint8_t* q, uint32_t limit) {
  uint32_t m = 0;
  while (m + 8 <= limit) {
    uint64_t a, b;
    std::memcpy(&a, p + m, 8);
    std::memcpy(&b, q + m, 8);
    if (a != b) return m + uint32_t(__builtin_ctzll(a ^ b) >> 3);
    m += 8;
  }
  while (m < limit && p[m] == q[m]) ++m;
  return m;
}

// Length 3..258 to its symbol (257..285), extra bits and their value.
struct Code {
  uint16_t symbol;
  uint8_t extra_bits;
  uint16_t extra;
};
inline Code length_code(uint32_t len) {
  if (len == kMaxMatch) return {285, 0, 0};
  const uint32_t m = len - kMinMatch;
  if (m < 8) return {uint16_t(257 + m), 0, 0};
  const int b = 31 - __builtin_clz(m), e = b - 2;  // b in 3..7
  const uint32_t top = (m >> e) & 3;
  return {uint16_t(257 + 4 * (b - 1) + top), uint8_t(e), uint16_t(m - ((4 | top) << e))};
}
// Distance 1..32768 to its code (0..29), extra bits and their value.
inline Code distance_code(uint32_t dist) {
  const uint32_t m = dist - 1;
  if (m < 4) return {uint16_t(m), 0, 0};
  const int b = 31 - __builtin_clz(m), e = b - 1;  // b in 2..14
  const uint32_t top = (m >> e) & 1;
  return {uint16_t(2 * b + top), uint8_t(e), uint16_t(m - ((2 | top) << e))};
}

// Huffman code lengths of at most `limit` bits for n symbols; symbols of
// frequency 0 get none. At least two symbols get a length, so the code is
// complete (an inflater may refuse an incomplete one).
void code_lengths(std::vector<uint32_t> freq, int limit, uint8_t* len) {
  const int n = int(freq.size());
  std::fill(len, len + n, uint8_t(0));
  int used = int(std::count_if(freq.begin(), freq.end(), [](uint32_t f) { return f > 0; }));
  for (int s = 0; s < n && used < 2; ++s)
    if (freq[s] == 0) freq[s] = 1, ++used;
  // Leaves by frequency, ties by symbol, so the lengths are deterministic.
  std::vector<int> leaf;
  for (int s = 0; s < n; ++s)
    if (freq[s]) leaf.push_back(s);
  std::sort(leaf.begin(), leaf.end(), [&](int a, int b) { return freq[a] != freq[b] ? freq[a] < freq[b] : a < b; });
  const int m = int(leaf.size());
  // Two queues: the sorted leaves and the internal nodes, made in order of weight.
  std::vector<uint64_t> weight(size_t(2 * m - 1));
  std::vector<int> parent(size_t(2 * m - 1), -1);
  for (int i = 0; i < m; ++i) weight[i] = freq[leaf[i]];
  int next_leaf = 0, next_node = m;
  auto take = [&](int made) {
    const bool leaf_first = next_leaf < m && (next_node >= made || weight[next_leaf] <= weight[next_node]);
    return leaf_first ? next_leaf++ : next_node++;
  };
  for (int k = m; k < 2 * m - 1; ++k) {
    const int a = take(k), b = take(k);
    weight[k] = weight[a] + weight[b];
    parent[a] = parent[b] = k;
  }
  std::vector<int> depth(size_t(2 * m - 1), 0);
  std::array<int, 64> count{};
  for (int k = 2 * m - 3; k >= 0; --k) depth[k] = depth[parent[k]] + 1;
  for (int i = 0; i < m; ++i) ++count[size_t(std::min(depth[i], 63))];
  // Lengths over the limit go to the limit; then codes move down a level
  // until the lengths fit a complete code again (Kraft's sum exactly 1).
  for (int d = limit + 1; d < 64; ++d) count[size_t(limit)] += count[size_t(d)], count[size_t(d)] = 0;
  uint64_t kraft = 0;
  for (int d = 1; d <= limit; ++d) kraft += uint64_t(count[size_t(d)]) << (limit - d);
  while (kraft > (uint64_t(1) << limit)) {
    --count[size_t(limit)];
    for (int d = limit - 1; d > 0; --d)
      if (count[size_t(d)]) {
        --count[size_t(d)];
        count[size_t(d + 1)] += 2;
        break;
      }
    --kraft;
  }
  // The most frequent symbols get the shortest lengths.
  int i = m - 1;
  for (int d = 1; d <= limit; ++d)
    for (int c = 0; c < count[size_t(d)]; ++c) len[leaf[size_t(i--)]] = uint8_t(d);
}

// Canonical codes (RFC 1951, 3.2.2), bit-reversed for LSB-first output.
void canonical_codes(const uint8_t* len, int n, uint16_t* code) {
  std::array<uint16_t, 17> count{}, next{};
  for (int s = 0; s < n; ++s) ++count[len[s]];
  count[0] = 0;
  for (int b = 1, c = 0; b <= 16; ++b) next[size_t(b)] = uint16_t(c = (c + count[size_t(b - 1)]) << 1);
  for (int s = 0; s < n; ++s) {
    if (!len[s]) continue;
    uint32_t c = next[len[s]]++, r = 0;
    for (int k = 0; k < len[s]; ++k) r = (r << 1) | ((c >> k) & 1);
    code[s] = uint16_t(r);
  }
}

class BitWriter {
public:
  // Room for the whole stream at once, left uninitialised: only the pages
  // written are touched, and the buffer never moves.
  explicit BitWriter(size_t capacity) : out_(capacity) {}
  // Room for `bytes` more bytes of output, before a run of put()s.
  void reserve(size_t bytes) {
    if (out_.size() < at_ + bytes + 8) out_.resize(std::max(out_.size() * 2, at_ + bytes + 8));
  }
  void put(uint32_t bits, int n) {  // n <= 32 - 8
    buf_ |= uint64_t(bits) << fill_;
    fill_ += n;
    if (fill_ >= 32) {
      const uint32_t word = uint32_t(buf_);
      std::memcpy(out_.data() + at_, &word, 4);  // little-endian, as deflate's bits
      at_ += 4;
      buf_ >>= 32;
      fill_ -= 32;
    }
  }
  // put() without its branch, for runs of literals: 8 bytes stored each time
  // (room for them reserved), the whole bytes among them kept, so at most 7
  // bits are left in the buffer. n <= 64 - the bits already there (at most
  // 31 after put(), 7 after put_fast()).
  void put_fast(uint64_t bits, int n) {
    buf_ |= bits << fill_;
    fill_ += n;
    std::memcpy(out_.data() + at_, &buf_, 8);
    at_ += size_t(fill_ >> 3);
    buf_ >>= fill_ & ~7;
    fill_ &= 7;
  }
  void align() { put(0, (8 - fill_ % 8) % 8); }
  // Pads to a byte; the stream, then `tail`.
  std::vector<uint8_t> finish(const uint8_t* tail, size_t tail_n) {
    reserve(8);
    while (fill_ > 0) {
      out_[at_++] = uint8_t(buf_);
      buf_ >>= 8;
      fill_ = std::max(0, fill_ - 8);
    }
    std::vector<uint8_t> z(at_ + tail_n);
    std::memcpy(z.data(), out_.data(), at_);
    if (tail_n) std::memcpy(z.data() + at_, tail, tail_n);
    return z;
  }

private:
  std::vector<uint8_t, UninitializedAllocator<uint8_t>> out_;
  size_t at_ = 0;
  uint64_t buf_ = 0;
  int fill_ = 0;
};

// Deflate's fixed code lengths (RFC 1951, 3.2.6): literal/length symbols
// 0-287, then distance codes 0-29. Symbols 286 and 287 count too: without them
// the 9-bit codes would come out 4 lower.
constexpr std::array<uint8_t, kFixedLitLen + kDistCodes> fixed_lengths() {
  std::array<uint8_t, kFixedLitLen + kDistCodes> l{};
  for (int c = 0; c < kFixedLitLen + kDistCodes; ++c)
    l[size_t(c)] = c >= kFixedLitLen ? 5 : c < 144 ? 8 : c < 256 ? 9 : c < 280 ? 7 : 8;
  return l;
}
constexpr std::array<uint8_t, kFixedLitLen + kDistCodes> kFixedLengths = fixed_lengths();

struct Symbol {
  uint16_t lit_or_len;  // a literal byte, or a match's length
  uint16_t dist;        // 0 for a literal
};

// The codes one block's symbols are written with (begin_block): its own
// Huffman codes or deflate's fixed ones.
struct BlockCodes {
  uint8_t lens[kLitLenCodes + kDistCodes];
  const uint8_t* wl;  // the lengths written with: lens or kFixedLengths
  const uint8_t* wd;
  uint16_t lc[kFixedLitLen], dc[kDistCodes];
};

// Starts one block of symbols whose counts are lf (the end of block among
// them) and df, with extra_bits extra bits, and which code the `n` input
// bytes at `in`: with their own Huffman codes, deflate's fixed ones or
// stored, whichever is smallest (a small image's codes may cost more than
// they save; noise does not compress). Returns false when the block went out
// stored, whole; else the caller writes the symbols with *codes, then the end
// of block, and has room for them (BitWriter::reserve).
bool begin_block(const std::vector<uint32_t>& lf, const std::vector<uint32_t>& df, uint64_t extra_bits, const uint8_t* in,
                 size_t n, bool last, BitWriter* bw, BlockCodes* codes) {
  uint8_t* const lens = codes->lens;
  uint8_t* ll = lens;
  uint8_t* dl = lens + kLitLenCodes;
  code_lengths(lf, 15, ll);
  code_lengths(df, 15, dl);
  int hlit = kLitLenCodes, hdist = kDistCodes;
  while (hlit > 257 && !ll[hlit - 1]) --hlit;
  while (hdist > 1 && !dl[hdist - 1]) --hdist;
  // The lengths run-length coded: 16 repeats the previous 3-6 times, 17 and
  // 18 give 3-10 and 11-138 zeros.
  uint8_t all[kLitLenCodes + kDistCodes];
  std::memcpy(all, ll, size_t(hlit));
  std::memcpy(all + hlit, dl, size_t(hdist));
  const int total = hlit + hdist;
  std::vector<std::pair<uint8_t, uint8_t>> rle;  // symbol, extra value
  for (int i = 0; i < total;) {
    const uint8_t v = all[i];
    int run = 1;
    while (i + run < total && all[i + run] == v) ++run;
    i += run;
    if (v == 0) {
      for (; run >= 11; run -= std::min(run, 138)) rle.push_back({18, uint8_t(std::min(run, 138) - 11)});
      if (run >= 3) rle.push_back({17, uint8_t(run - 3)}), run = 0;
      for (; run > 0; --run) rle.push_back({0, 0});
    } else {
      rle.push_back({v, 0});
      for (--run; run >= 3; run -= std::min(run, 6)) rle.push_back({16, uint8_t(std::min(run, 6) - 3)});
      for (; run > 0; --run) rle.push_back({v, 0});
    }
  }
  std::vector<uint32_t> cf(kLenCodes, 0);
  for (auto [s, x] : rle) ++cf[s];
  uint8_t cl[kLenCodes];
  code_lengths(cf, 7, cl);
  static const uint8_t kOrder[kLenCodes] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  static const uint8_t kRleExtra[3] = {2, 3, 7};
  int hclen = kLenCodes;
  while (hclen > 4 && !cl[kOrder[hclen - 1]]) --hclen;

  // Each way's size in bits.
  const uint8_t* const fixed = kFixedLengths.data();
  uint64_t dynamic_bits = 3 + 14 + 3 * uint64_t(hclen) + extra_bits, fixed_bits = 3 + extra_bits;
  for (auto [s, x] : rle) dynamic_bits += cl[s] + (s >= 16 ? kRleExtra[s - 16] : 0);
  for (int c = 0; c < kLitLenCodes; ++c) dynamic_bits += uint64_t(lf[c]) * ll[c], fixed_bits += uint64_t(lf[c]) * fixed[c];
  for (int c = 0; c < kDistCodes; ++c) dynamic_bits += uint64_t(df[c]) * dl[c], fixed_bits += uint64_t(df[c]) * 5;
  const uint64_t stored_bits = (n / 65535 + 1) * 42 + 8 * uint64_t(n);  // a piece: 3 header bits, up to 7 of padding, 32 of lengths

  if (stored_bits < std::min(dynamic_bits, fixed_bits)) {
    bw->reserve(n + (n / 65535 + 1) * 5 + 8);
    size_t at = 0;
    do {
      const size_t piece = std::min<size_t>(65535, n - at);
      bw->put(last && at + piece == n ? 1 : 0, 1);
      bw->put(0, 2);  // stored
      bw->align();
      bw->put(uint32_t(piece), 16);
      bw->put(uint32_t(piece) ^ 0xffffu, 16);
      for (size_t k = 0; k < piece; ++k) bw->put(in[at + k], 8);
      at += piece;
    } while (at < n);
    return false;
  }
  const bool use_fixed = fixed_bits <= dynamic_bits;
  const uint8_t* const wl = codes->wl = use_fixed ? fixed : ll;
  const uint8_t* const wd = codes->wd = use_fixed ? fixed + kFixedLitLen : dl;
  uint16_t* const lc = codes->lc;
  uint16_t* const dc = codes->dc;
  std::fill_n(lc, kFixedLitLen, uint16_t(0));
  std::fill_n(dc, kDistCodes, uint16_t(0));
  uint16_t cc[kLenCodes] = {};
  canonical_codes(wl, use_fixed ? kFixedLitLen : kLitLenCodes, lc);
  canonical_codes(wd, kDistCodes, dc);

  bw->reserve(size_t(std::min(dynamic_bits, fixed_bits) / 8) + 8);
  bw->put(last ? 1 : 0, 1);
  if (use_fixed) {
    bw->put(1, 2);  // fixed Huffman
  } else {
    canonical_codes(cl, kLenCodes, cc);
    bw->put(2, 2);  // dynamic Huffman
    bw->put(uint32_t(hlit - 257), 5);
    bw->put(uint32_t(hdist - 1), 5);
    bw->put(uint32_t(hclen - 4), 4);
    for (int k = 0; k < hclen; ++k) bw->put(cl[kOrder[k]], 3);
    for (auto [s, x] : rle) {
      bw->put(cc[s], cl[s]);
      if (s >= 16) bw->put(x, kRleExtra[s - 16]);
    }
  }
  return true;
}

// A match's length and distance in the block's codes.
inline void put_match(const BlockCodes& c, const Code& l, const Code& d, BitWriter* bw) {
  bw->put(c.lc[l.symbol], c.wl[l.symbol]);
  if (l.extra_bits) bw->put(l.extra, l.extra_bits);
  bw->put(c.dc[d.symbol], c.wd[d.symbol]);
  if (d.extra_bits) bw->put(d.extra, d.extra_bits);
}

// Writes one block of `syms`, which code the `n` input bytes at `in`
// (begin_block chooses how).
void write_block(const std::vector<Symbol>& syms, const uint8_t* in, size_t n, bool last, BitWriter* bw) {
  std::vector<uint32_t> lf(kLitLenCodes, 0), df(kDistCodes, 0);
  uint64_t extra_bits = 0;
  for (const Symbol& s : syms) {
    if (!s.dist) {
      ++lf[s.lit_or_len];
    } else {
      const Code l = length_code(s.lit_or_len), d = distance_code(s.dist);
      ++lf[l.symbol];
      ++df[d.symbol];
      extra_bits += l.extra_bits + d.extra_bits;
    }
  }
  lf[256] = 1;
  BlockCodes c;
  if (!begin_block(lf, df, extra_bits, in, n, last, bw, &c)) return;
  for (const Symbol& s : syms) {
    if (!s.dist) bw->put(c.lc[s.lit_or_len], c.wl[s.lit_or_len]);
    else put_match(c, length_code(s.lit_or_len), distance_code(s.dist), bw);
  }
  bw->put(c.lc[256], c.wl[256]);
}

class Parser {
public:
  Parser(const uint8_t* data, size_t n, const DeflateOptions& o)
      : data_(data), n_(n), depth_(std::max(0, o.chain_depth)) {
    // Tables sized to the input, so a small image does not pay for clearing
    // 512 KB. The ring is as long as the hash table: at least n (it never
    // wraps) or kMaxRing, over twice the window.
    while (hash_bits_ < kMaxHashBits && (size_t(1) << hash_bits_) < n) ++hash_bits_;
    ring_mask_ = (uint32_t(1) << hash_bits_) - 1;
    head_.assign(size_t(1) << hash_bits_, kNone);
    prev_.assign(size_t(ring_mask_) + 1, kNone);
    for (uint32_t d : o.distances)
      if (d >= 1 && d <= kWindow && std::find(distances_.begin(), distances_.end(), d) == distances_.end())
        distances_.push_back(d);
  }

  // The longest match at p (length, distance); length 0 if none pays.
  std::pair<uint32_t, uint32_t> best(size_t p) {
    if (p + 4 > n_) return {0, 0};
    if (depth_) insert_up_to(p);
    const uint8_t* cur = data_ + p;
    const uint32_t limit = uint32_t(std::min<size_t>(kMaxMatch, n_ - p));
    const uint32_t first3 = load32(cur) & 0xffffffu;
    uint32_t len = 0, dist = 0;
    for (uint32_t d : distances_) {
      if (len >= limit) break;
      if (d > p) continue;
      // Only a candidate whose first 3 bytes and byte `len` match can be longer.
      const uint8_t* cand = cur - d;
      if ((load32(cand) & 0xffffffu) != first3 || cand[len] != cur[len]) continue;
      const uint32_t l = match_length(cur, cand, limit);
      if (l > len) len = l, dist = d;
    }
    uint32_t q = prev_[p & ring_mask_];
    for (int t = 0; t < depth_ && len < std::min(kNiceMatch, limit) && q != kNone && p - q <= kWindow; ++t) {
      const uint8_t* cand = data_ + q;
      if (cand[len] == cur[len] && load32(cand) == load32(cur)) {  // len < limit, and limit >= 4
        const uint32_t l = match_length(cur, cand, limit);
        if (l > len) len = l, dist = uint32_t(p - q);
      }
      const uint32_t next = prev_[q & ring_mask_];
      if (next >= q) break;  // a link overwritten by a later position
      q = next;
    }
    if (len < kMinMatch || (len == kMinMatch && dist > kFarThree)) return {0, 0};
    return {len, dist};
  }

  // Positions up to p into the hash chains; a long match's inside skipped.
  void insert_up_to(size_t p) {
    for (; inserted_ <= p && inserted_ + 4 <= n_; ++inserted_) {
      const uint32_t h = hash4(data_ + inserted_, hash_bits_);
      prev_[inserted_ & ring_mask_] = head_[h];
      head_[h] = uint32_t(inserted_);
    }
  }
  void skip_inside(size_t p, uint32_t len) {
    if (len > kInsertUpTo && inserted_ < p + len - 3) inserted_ = p + len - 3;
  }

private:
  const uint8_t* data_;
  size_t n_;
  int depth_;
  int hash_bits_ = 8;
  uint32_t ring_mask_ = 0;
  std::vector<uint32_t> distances_;
  std::vector<uint32_t> head_, prev_;
  size_t inserted_ = 0;
};

// The stream's end: its bits padded to a byte, then zlib's Adler-32 of the input.
std::vector<uint8_t> finish_zlib(BitWriter& bw, const uint8_t* data, size_t n) {
  const uint32_t adler = libdeflate_adler32(1, data, n);
  const uint8_t tail[4] = {uint8_t(adler >> 24), uint8_t(adler >> 16), uint8_t(adler >> 8), uint8_t(adler)};
  return bw.finish(tail, 4);
}

}  // namespace

std::vector<uint8_t> zlib_compress_hinted(const uint8_t* data, size_t n, const DeflateOptions& options) {
  // Blocks are never larger than stored: 5 bytes a 65535-byte piece, and a
  // block of 65536 literals is two pieces.
  BitWriter bw(n + 10 * (n / 65535 + 1) + 64);
  bw.put(0x78, 8);  // CMF: deflate, 32 KB window
  bw.put(0x9c, 8);  // FLG: default level, check bits
  Parser parser(data, n, options);
  std::vector<Symbol> syms;
  syms.reserve(kBlockSymbols);
  size_t p = 0, block_start = 0;
  std::pair<uint32_t, uint32_t> m = parser.best(0);
  while (p < n) {
    if (m.first) {
      const std::pair<uint32_t, uint32_t> next = m.first < kLazyBelow ? parser.best(p + 1) : std::pair<uint32_t, uint32_t>{0, 0};
      if (next.first > m.first) {
        syms.push_back({data[p], 0});
        ++p;
        m = next;
      } else {
        syms.push_back({uint16_t(m.first), uint16_t(m.second)});
        parser.skip_inside(p, m.first);
        p += m.first;
        m = parser.best(p);
      }
    } else {
      syms.push_back({data[p], 0});
      ++p;
      m = parser.best(p);
    }
    if (syms.size() >= kBlockSymbols) {
      write_block(syms, data + block_start, p - block_start, false, &bw);
      syms.clear();
      block_start = p;
    }
  }
  write_block(syms, data + block_start, n - block_start, true, &bw);
  return finish_zlib(bw, data, n);
}

std::vector<uint8_t> zlib_compress_runs(const uint8_t* data, size_t n, uint32_t pixel) {
  pixel = std::clamp(pixel, 1u, kWindow);
  BitWriter bw(n + 10 * (n / 65535 + 1) + 64);
  bw.put(0x78, 8);  // CMF: deflate, 32 KB window
  bw.put(0x01, 8);  // FLG: fastest, check bits
  // A block's symbols in 16 bits: a literal byte, or kMatch | length, with
  // kOne when the match is a byte back rather than a pixel.
  constexpr uint16_t kMatch = 0x8000, kOne = 0x4000;
  std::vector<uint16_t> syms(kBlockSymbols);
  const Code to_pixel = distance_code(pixel), to_one = distance_code(1);
  std::vector<uint32_t> lf(kLitLenCodes), df(kDistCodes);
  // The literals of a stretch counted in four histograms by position, added
  // into lf at the block's end: residuals repeat a few byte values, and one
  // histogram made each count wait for the last one's store.
  uint32_t counts[4][256];
  size_t p = 0;
  do {
    const size_t block_start = p;
    std::fill(lf.begin(), lf.end(), 0u);
    std::fill(df.begin(), df.end(), 0u);
    std::memset(counts, 0, sizeof counts);
    uint64_t extra_bits = 0;
    size_t k = 0;
    // The parse: at each position a match of at least 4 bytes a pixel back,
    // or a byte back if that is longer, else a literal.
    while (k < kBlockSymbols && p < n) {
#if defined(__SSE2__)
      // 16 bytes compared with those a pixel and a byte back at once: where
      // no 4 equal bytes in a row start among the first 13 positions, those
      // are literals (what the test below would find one at a time).
      if (p >= pixel && n - p >= 16 && kBlockSymbols - k >= 13) {
        const __m128i cur = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + p));
        const uint32_t e = uint32_t(_mm_movemask_epi8(
            _mm_cmpeq_epi8(cur, _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + p - pixel)))));
        const uint32_t f = uint32_t(_mm_movemask_epi8(
            _mm_cmpeq_epi8(cur, _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + p - 1)))));
        const uint32_t starts = ((e & e >> 1 & e >> 2 & e >> 3) | (f & f >> 1 & f >> 2 & f >> 3)) & 0x1fffu;
        const int literals = starts ? __builtin_ctz(starts) : 13;
        for (int j = 0; j < literals; ++j, ++k) {
          ++counts[j & 3][data[p]];
          syms[k] = data[p++];
        }
        if (literals == 13) continue;  // else a match starts at p
      }
#endif
      uint32_t len = 0;
      uint16_t one = 0;
      if (p >= pixel && n - p >= 4) {
        const uint32_t cur = load32(data + p), limit = uint32_t(std::min<size_t>(kMaxMatch, n - p));
        if (load32(data + p - pixel) == cur) len = match_length(data + p + 4, data + p + 4 - pixel, limit - 4) + 4;
        if (pixel > 1 && len < limit && load32(data + p - 1) == cur) {
          const uint32_t l = match_length(data + p + 4, data + p + 3, limit - 4) + 4;
          if (l > len) len = l, one = kOne;
        }
      }
      if (len) {
        const Code l = length_code(len), &d = one ? to_one : to_pixel;
        ++lf[l.symbol];
        ++df[d.symbol];
        extra_bits += l.extra_bits + d.extra_bits;
        syms[k++] = uint16_t(kMatch | one | len);
        p += len;
      } else {
        ++lf[data[p]];
        syms[k++] = data[p++];
      }
    }
    for (int b = 0; b < 256; ++b) lf[b] += counts[0][b] + counts[1][b] + counts[2][b] + counts[3][b];
    lf[256] = 1;
    BlockCodes c;
    if (!begin_block(lf, df, extra_bits, data + block_start, p - block_start, p == n, &bw, &c)) continue;
    uint32_t literal[256];  // code | length << 16
    for (int b = 0; b < 256; ++b) literal[b] = c.lc[b] | uint32_t(c.wl[b]) << 16;
    // Literals up to three at a time (at most 15 bits each), gathered and
    // then stored at once above the at most 7 bits put_fast leaves; a match's
    // put()s may leave 31, so put_fast(0, 0) stores those first.
    bw.put_fast(0, 0);
    for (size_t i = 0; i < k;) {
      if (!(syms[i] & kMatch)) {
        uint64_t bits = 0;
        int nbits = 0;
        for (int m = 0; m < 3 && i < k && !(syms[i] & kMatch); ++m, ++i) {
          const uint32_t e = literal[syms[i]];
          bits |= uint64_t(e & 0xffffu) << nbits;
          nbits += int(e >> 16);
        }
        bw.put_fast(bits, nbits);
      } else {
        const uint16_t s = syms[i++];
        put_match(c, length_code(s & 0x3fffu), s & kOne ? to_one : to_pixel, &bw);
        bw.put_fast(0, 0);
      }
    }
    bw.put(c.lc[256], c.wl[256]);
  } while (p < n);
  return finish_zlib(bw, data, n);
}

}  // namespace lumitex
