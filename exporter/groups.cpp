#include "exporter/groups.h"

#include <algorithm>
#include <cstring>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace lumitex {

template <size_t N>
std::vector<uint32_t> weld(std::vector<std::array<double, N>> keys, uint32_t* count) {
  struct Hashed { uint64_t hash; uint32_t index; };
  const size_t n = keys.size();
  // Blocks of keys in parallel for every pass but the sort's own; each pass
  // gives what its serial loop gives, so the ids do not depend on threads.
  constexpr size_t kBlock = 1 << 16;
  const size_t n_blocks = (n + kBlock - 1) / kBlock;
  auto for_blocks = [n, n_blocks](auto&& body) {
    tbb::parallel_for(size_t(0), n_blocks, [&](size_t b) { body(b, b * kBlock, std::min(n, (b + 1) * kBlock)); });
  };
  std::vector<Hashed> h(n);
  for_blocks([&](size_t, size_t from, size_t to) {
    for (size_t i = from; i < to; ++i) {
      uint64_t x = 1469598103934665603ull;
      for (double& v : keys[i]) {
        v += 0.0;
        uint64_t bits;
        std::memcpy(&bits, &v, 8);
        x = (x ^ bits) * 1099511628211ull;
        x ^= x >> 29;
      }
      h[i] = {x, uint32_t(i)};
    }
  });
  tbb::parallel_sort(h.begin(), h.end(), [](const Hashed& a, const Hashed& b) {
    return a.hash < b.hash || (a.hash == b.hash && a.index < b.index);
  });
  // Equal keys have equal hashes; within a run of one hash (almost always a
  // single key) keys are told apart exactly. first[i] is the first key equal
  // to key i. A run belongs to the block it starts in.
  std::vector<uint32_t> first(n);
  for_blocks([&](size_t, size_t from, size_t to) {
    size_t i = from;
    while (i > 0 && i < to && h[i].hash == h[i - 1].hash) ++i;  // the block before holds this run
    while (i < to) {
      size_t j = i;
      while (j < n && h[j].hash == h[i].hash) ++j;
      for (size_t k = i; k < j; ++k) {
        size_t same = k;
        for (size_t r = i; r < k; ++r)
          if (keys[h[r].index] == keys[h[k].index]) { same = r; break; }
        first[h[k].index] = h[same].index;
      }
      i = j;
    }
  });
  // Ids in the order keys first appear: each first key's is the number of
  // first keys before it (a block's count, then a prefix over the blocks);
  // every other key takes its first key's.
  std::vector<uint32_t> firsts_before(n_blocks + 1, 0);
  for_blocks([&](size_t b, size_t from, size_t to) {
    uint32_t c = 0;
    for (size_t i = from; i < to; ++i) c += first[i] == i;
    firsts_before[b + 1] = c;
  });
  for (size_t b = 0; b < n_blocks; ++b) firsts_before[b + 1] += firsts_before[b];
  std::vector<uint32_t> id(n);
  for_blocks([&](size_t b, size_t from, size_t to) {
    uint32_t next = firsts_before[b];
    for (size_t i = from; i < to; ++i)
      if (first[i] == i) id[i] = next++;
  });
  for_blocks([&](size_t, size_t from, size_t to) {
    for (size_t i = from; i < to; ++i)
      if (first[i] != i) id[i] = id[first[i]];
  });
  if (count) *count = firsts_before[n_blocks];
  return id;
}

template std::vector<uint32_t> weld<3>(std::vector<std::array<double, 3>>, uint32_t*);
template std::vector<uint32_t> weld<5>(std::vector<std::array<double, 5>>, uint32_t*);

Adjacency build_adjacency(const std::vector<std::array<uint32_t, 3>>& welded) {
  const uint32_t n = uint32_t(welded.size());
  uint32_t n_vertices = 0;
  for (const auto& t : welded)
    for (uint32_t w : t) n_vertices = std::max(n_vertices, w + 1);
  // The triangles at each vertex: its corners (3 t + k) grouped by vertex,
  // ascending, so a triangle with a corner repeated is there once per corner.
  const Groups at = group_by(size_t(n) * 3, n_vertices, [&welded](size_t c) { return welded[c / 3][c % 3]; });
  // Across an edge (a, b) of t: the other triangles at a that have b too. Two
  // distinct corners of a triangle are always the ends of one of its edges.
  // Blocks of triangles in parallel, each into its own rows, then joined.
  constexpr uint32_t kBlock = 1 << 16;
  const uint32_t n_blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<uint32_t>> rows(n_blocks);
  Adjacency adj;
  adj.offsets.assign(size_t(n) + 1, 0);
  tbb::parallel_for(uint32_t(0), n_blocks, [&](uint32_t blk) {
    const uint32_t end = uint32_t(std::min<size_t>(n, size_t(blk + 1) * kBlock));
    std::vector<uint32_t>& out = rows[blk];
    out.reserve(3 * size_t(end - blk * kBlock));  // a closed mesh's share
    std::vector<uint32_t> row;
    for (uint32_t t = blk * kBlock; t < end; ++t) {
      row.clear();
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = welded[t][k], b = welded[t][(k + 1) % 3];
        if (a == b) continue;
        for (uint32_t i = at.offsets[a]; i < at.offsets[a + 1]; ++i) {
          const uint32_t o = at.members[i] / 3;
          const std::array<uint32_t, 3>& ow = welded[o];
          if (o != t && (ow[0] == b || ow[1] == b || ow[2] == b)) row.push_back(o);
        }
      }
      std::sort(row.begin(), row.end());
      row.erase(std::unique(row.begin(), row.end()), row.end());
      out.insert(out.end(), row.begin(), row.end());
      adj.offsets[t + 1] = uint32_t(row.size());  // the row's length, summed below
    }
  });
  for (size_t t = 0; t < n; ++t) adj.offsets[t + 1] += adj.offsets[t];
  adj.neighbours.resize(adj.offsets[n]);
  tbb::parallel_for(uint32_t(0), n_blocks, [&](uint32_t blk) {
    std::copy(rows[blk].begin(), rows[blk].end(), adj.neighbours.begin() + adj.offsets[blk * kBlock]);
    std::vector<uint32_t>().swap(rows[blk]);
  });
  return adj;
}

}  // namespace lumitex
