// Indices grouped by a label, as compressed rows: group g holds
// members[offsets[g] .. offsets[g + 1]), in ascending index order. Ids for
// equal keys (welding). And the triangles' neighbours through shared edges, as
// compressed rows too.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lumitex {

struct Groups {
  std::vector<uint32_t> offsets;  // n_groups + 1
  std::vector<uint32_t> members;  // one per index grouped
};

// Indices 0 .. n - 1 grouped by label_of(i), which is below n_groups.
template <class LabelOf>
Groups group_by(size_t n, uint32_t n_groups, LabelOf&& label_of) {
  Groups g;
  g.offsets.assign(size_t(n_groups) + 1, 0);
  g.members.resize(n);
  for (size_t i = 0; i < n; ++i) ++g.offsets[size_t(label_of(i)) + 1];
  for (size_t c = 0; c < n_groups; ++c) g.offsets[c + 1] += g.offsets[c];
  std::vector<uint32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
  for (size_t i = 0; i < n; ++i) g.members[fill[label_of(i)]++] = uint32_t(i);
  return g;
}

// label[i] < n_groups for every i.
inline Groups group_by_label(const std::vector<uint32_t>& label, uint32_t n_groups) {
  return group_by(label.size(), n_groups, [&label](size_t i) { return label[i]; });
}

// Ids for keys, equal exactly when the keys are (+0.0 so that -0.0 welds with
// 0.0), numbered in the order the keys first appear (so nearby corners keep
// nearby ids, and lookups by id stay in cache); *count, if given, is how many.
// A sort of the keys' hashes, not a hash map: at millions of keys several
// times faster, and the same ids every run. N is 3 (positions) or 5
// (positions and uv).
template <size_t N>
std::vector<uint32_t> weld(std::vector<std::array<double, N>> keys, uint32_t* count = nullptr);

// Triangle adjacency through shared welded edges: triangle t's neighbours are
// neighbours[offsets[t] .. offsets[t + 1]), ascending, each once. Triangle o
// is one when o != t has both ends of an edge of t (non-manifold edges too;
// an edge whose ends are one vertex joins nothing).
struct Adjacency {
  std::vector<uint32_t> offsets, neighbours;
};
Adjacency build_adjacency(const std::vector<std::array<uint32_t, 3>>& welded);

}  // namespace lumitex
