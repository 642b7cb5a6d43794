#include "exporter/groups.h"

#include <algorithm>

namespace lumitex {

Adjacency build_adjacency(const std::vector<std::array<uint32_t, 3>>& welded) {
  const uint32_t n = uint32_t(welded.size());
  uint32_t n_vertices = 0;
  for (const auto& t : welded)
    for (uint32_t w : t) n_vertices = std::max(n_vertices, w + 1);
  // The triangles at each vertex: its corners (3 t + k) grouped by vertex,
  // ascending, so a triangle with a corner repeated is there once per corner.
  std::vector<uint32_t> vertex_of(size_t(n) * 3);
  for (uint32_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) vertex_of[size_t(t) * 3 + k] = welded[t][k];
  const Groups at = group_by_label(vertex_of, n_vertices);
  // Across an edge (a, b) of t: the other triangles at a that have b too. Two
  // distinct corners of a triangle are always the ends of one of its edges.
  Adjacency adj;
  adj.offsets.assign(size_t(n) + 1, 0);
  adj.neighbours.reserve(size_t(n) * 3);
  std::vector<uint32_t> row;
  for (uint32_t t = 0; t < n; ++t) {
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
    adj.neighbours.insert(adj.neighbours.end(), row.begin(), row.end());
    adj.offsets[t + 1] = uint32_t(adj.neighbours.size());
  }
  return adj;
}

}  // namespace lumitex
