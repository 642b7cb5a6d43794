#include "exporter/charts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <numeric>
#include <type_traits>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "exporter/groups.h"

namespace lumitex {

namespace {

double triangle_area(const glm::dvec3 p[3]) { return 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0])); }

using Key3 = std::array<double, 3>;
using Key5 = std::array<double, 5>;

// Welded ids of the corners of `members`, keyed per source vertex (so each
// vertex is hashed once, however many triangles share it).
template <class KeyOf>
std::vector<std::array<uint32_t, 3>> weld_corners(const Scene& scene, const Surface& surface,
                                                  const std::vector<uint32_t>& members, KeyOf&& key_of) {
  std::vector<std::vector<int32_t>> slot(scene.primitives.size());
  std::vector<std::invoke_result_t<KeyOf&, const Primitive&, uint32_t>> keys;  // Key3 or Key5
  std::vector<std::array<uint32_t, 3>> corner(members.size());
  for (size_t i = 0; i < members.size(); ++i) {
    const SurfaceTriangle& t = surface.triangles[members[i]];
    const Primitive& pr = scene.primitives[t.prim];
    std::vector<int32_t>& sl = slot[t.prim];
    if (sl.empty()) sl.assign(pr.positions_m.size(), -1);
    for (int k = 0; k < 3; ++k) {
      uint32_t v = pr.indices[3 * t.index + k];
      if (sl[v] < 0) { sl[v] = int32_t(keys.size()); keys.push_back(key_of(pr, v)); }
      corner[i][k] = uint32_t(sl[v]);
    }
  }
  std::vector<uint32_t> ids = weld(std::move(keys));
  for (auto& c : corner)
    for (uint32_t& k : c) k = ids[k];
  return corner;
}

// Interiors of two 2D triangles overlap (touching edges or vertices do not count).
bool interiors_overlap(const glm::dvec2 a[3], const glm::dvec2 b[3], double eps) {
  const glm::dvec2* tris[2] = {a, b};
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      glm::dvec2 e = tris[t][(k + 1) % 3] - tris[t][k];
      glm::dvec2 n(-e.y, e.x);
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (int i = 0; i < 3; ++i) {
        double pa = glm::dot(n, a[i]), pb = glm::dot(n, b[i]);
        amin = std::min(amin, pa); amax = std::max(amax, pa);
        bmin = std::min(bmin, pb); bmax = std::max(bmax, pb);
      }
      double tol = eps * glm::length(n);
      if (amax <= bmin + tol || bmax <= amin + tol) return false;  // a separating axis
    }
  return true;
}

// A sparse grid over the chart plane for the overlap test. A triangle that spans
// more than 4096 cells (huge next to the seed, or coordinates beyond the grid's
// integer range) goes to `big` instead, which every test also checks.
struct PlaneGrid {
  double cell;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
  std::vector<uint32_t> big;
  // Calls f(key) for every cell the triangle's bounding box touches; returns false
  // (calling nothing) for a triangle that belongs in `big`.
  template <class F>
  bool for_cells(const glm::dvec2 q[3], F&& f) const {
    glm::dvec2 lo = glm::min(q[0], glm::min(q[1], q[2])), hi = glm::max(q[0], glm::max(q[1], q[2]));
    double fx0 = std::floor(lo.x / cell), fx1 = std::floor(hi.x / cell);
    double fy0 = std::floor(lo.y / cell), fy1 = std::floor(hi.y / cell);
    const double range = 1e9;  // keys hold 32-bit cell coordinates
    if (!(std::fabs(fx0) < range && std::fabs(fx1) < range && std::fabs(fy0) < range && std::fabs(fy1) < range)) return false;
    if ((fx1 - fx0 + 1) * (fy1 - fy0 + 1) > 4096) return false;
    for (int64_t y = int64_t(fy0); y <= int64_t(fy1); ++y)
      for (int64_t x = int64_t(fx0); x <= int64_t(fx1); ++x) f((uint64_t(uint32_t(int32_t(x))) << 32) | uint32_t(int32_t(y)));
    return true;
  }
};

// Whether any two triangles of a chart (3 corners each) overlap, with a flat grid
// of about one cell per triangle over the chart's bounding box.
bool any_overlap(const std::vector<glm::dvec2>& corners, double eps) {
  size_t n = corners.size() / 3;
  if (n < 2) return false;
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const glm::dvec2& q : corners) { lo = glm::min(lo, q); hi = glm::max(hi, q); }
  glm::dvec2 ext = glm::max(hi - lo, glm::dvec2(1e-300));
  double cell = std::sqrt(ext.x * ext.y / double(n));
  if (!(cell > 0)) cell = std::max(ext.x, ext.y);
  int gx = int(std::clamp(ext.x / cell + 1.0, 1.0, 4096.0)), gy = int(std::clamp(ext.y / cell + 1.0, 1.0, 4096.0));
  std::vector<std::vector<uint32_t>> cells(size_t(gx) * gy);
  auto range = [&](const glm::dvec2* q, int* x0, int* x1, int* y0, int* y1) {
    glm::dvec2 a = glm::min(q[0], glm::min(q[1], q[2])) - lo, b = glm::max(q[0], glm::max(q[1], q[2])) - lo;
    auto cell_of = [](double v, double e, int g) { return int(std::clamp(v / e * g, 0.0, double(g - 1))); };
    *x0 = cell_of(a.x, ext.x, gx); *x1 = cell_of(b.x, ext.x, gx);
    *y0 = cell_of(a.y, ext.y, gy); *y1 = cell_of(b.y, ext.y, gy);
  };
  for (uint32_t t = 0; t < n; ++t) {
    int x0, x1, y0, y1;
    range(&corners[3 * t], &x0, &x1, &y0, &y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        std::vector<uint32_t>& c = cells[size_t(y) * gx + x];
        for (uint32_t o : c)
          if (interiors_overlap(&corners[3 * t], &corners[3 * o], eps)) return true;
        c.push_back(t);
      }
  }
  return false;
}

}  // namespace

Surface collect_surface(const Scene& scene) {
  Surface s;
  for (uint32_t p = 0; p < scene.primitives.size(); ++p) {
    const Primitive& pr = scene.primitives[p];
    for (uint32_t t = 0; t < pr.triangle_count(); ++t) {
      SurfaceTriangle st{p, t};
      glm::dvec3 q[3];
      triangle_positions(scene, st, q);
      double area = triangle_area(q);
      double e = std::max({glm::dot(q[1] - q[0], q[1] - q[0]), glm::dot(q[2] - q[1], q[2] - q[1]),
                           glm::dot(q[0] - q[2], q[0] - q[2])});
      // Relative test: a 1e6:1 sliver is kept, a collapsed triangle is not.
      if (!(area > 1e-13 * e) || !(area > 0.0)) {
        s.degenerate.push_back(st);
        continue;
      }
      s.triangles.push_back(st);
      s.area_m2 += area;
    }
  }
  return s;
}

void normalize_chart(Chart& c) {
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const glm::dvec2& q : c.corners_m) { lo = glm::min(lo, q); hi = glm::max(hi, q); }
  if (c.corners_m.empty()) lo = hi = glm::dvec2(0.0);
  for (glm::dvec2& q : c.corners_m) q -= lo;
  c.extent_m = hi - lo;
}

bool split_chart(const Chart& c, Chart* a, Chart* b) {
  size_t n = c.triangles.size();
  if (n < 2) return false;
  int axis = c.extent_m.x >= c.extent_m.y ? 0 : 1;
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto centroid = [&](uint32_t i) {
    return (c.corners_m[3 * i][axis] + c.corners_m[3 * i + 1][axis] + c.corners_m[3 * i + 2][axis]);
  };
  std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return centroid(x) < centroid(y); });
  for (Chart* out : {a, b}) {
    *out = Chart();
    out->side = c.side;
    out->from_uv1 = c.from_uv1;
  }
  // Keep the original triangle order inside each half (deterministic, cache friendly).
  std::vector<uint8_t> half(n, 0);
  for (size_t k = n / 2; k < n; ++k) half[order[k]] = 1;
  double area_scale = c.area_m2 / std::max(1e-300, [&] {
    double s = 0;
    for (size_t i = 0; i < n; ++i) {
      glm::dvec2 e1 = c.corners_m[3 * i + 1] - c.corners_m[3 * i], e2 = c.corners_m[3 * i + 2] - c.corners_m[3 * i];
      s += 0.5 * std::fabs(e1.x * e2.y - e1.y * e2.x);
    }
    return s;
  }());
  for (size_t i = 0; i < n; ++i) {
    Chart* out = half[i] ? b : a;
    out->triangles.push_back(c.triangles[i]);
    for (int k = 0; k < 3; ++k) out->corners_m.push_back(c.corners_m[3 * i + k]);
    glm::dvec2 e1 = c.corners_m[3 * i + 1] - c.corners_m[3 * i], e2 = c.corners_m[3 * i + 2] - c.corners_m[3 * i];
    out->area_m2 += 0.5 * std::fabs(e1.x * e2.y - e1.y * e2.x) * area_scale;
  }
  normalize_chart(*a);
  normalize_chart(*b);
  return true;
}

static void build_uv1_charts(const Scene& scene, const Surface& surface, const std::vector<uint32_t>& members,
                             std::vector<Chart>& charts) {
  // Weld on (position, uv1): the user's seams stay seams.
  std::vector<std::array<uint32_t, 3>> welded = weld_corners(scene, surface, members, [](const Primitive& pr, uint32_t v) {
    const glm::dvec3& p = pr.positions_m[v];
    return Key5{p.x, p.y, p.z, double(pr.uv1[v].x), double(pr.uv1[v].y)};
  });
  Adjacency adj = build_adjacency(welded);
  std::vector<int32_t> comp(members.size(), -1);
  for (size_t seed = 0; seed < members.size(); ++seed) {
    if (comp[seed] >= 0) continue;
    Chart c;
    c.from_uv1 = true;
    std::deque<uint32_t> queue{uint32_t(seed)};
    comp[seed] = 1;
    std::vector<uint32_t> local;
    while (!queue.empty()) {
      uint32_t t = queue.front();
      queue.pop_front();
      local.push_back(t);
      for (uint32_t k = adj.offsets[t]; k < adj.offsets[t + 1]; ++k) {
        uint32_t o = adj.neighbours[k];
        if (comp[o] < 0) { comp[o] = 1; queue.push_back(o); }
      }
    }
    std::sort(local.begin(), local.end());
    double uv_area = 0.0;
    for (uint32_t t : local) {
      const SurfaceTriangle& st = surface.triangles[members[t]];
      const Primitive& pr = scene.primitives[st.prim];
      glm::dvec2 q[3];
      for (int k = 0; k < 3; ++k) q[k] = glm::dvec2(pr.uv1[pr.indices[3 * st.index + k]]);
      glm::dvec3 p[3];
      triangle_positions(scene, st, p);
      c.area_m2 += triangle_area(p);
      glm::dvec2 e1 = q[1] - q[0], e2 = q[2] - q[0];
      uv_area += 0.5 * std::fabs(e1.x * e2.y - e1.y * e2.x);
      c.triangles.push_back(members[t]);
      for (int k = 0; k < 3; ++k) c.corners_m.push_back(q[k]);
    }
    // One uniform scale turns the user's UV units into metres (same area).
    double s = uv_area > 0 ? std::sqrt(c.area_m2 / uv_area) : 1.0;
    for (glm::dvec2& q : c.corners_m) q *= s;
    normalize_chart(c);
    charts.push_back(std::move(c));
  }
}

static void build_grown_charts(const Scene& scene, const Surface& surface, const std::vector<uint32_t>& members,
                               const ChartSettings& settings, ChartStats* stats, std::vector<Chart>& charts) {
  std::vector<glm::dvec3> normals(members.size());
  std::vector<double> areas(members.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, members.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      glm::dvec3 p[3];
      triangle_positions(scene, surface.triangles[members[i]], p);
      glm::dvec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      areas[i] = 0.5 * glm::length(n);
      normals[i] = glm::normalize(n);
    }
  });
  std::vector<std::array<uint32_t, 3>> welded = weld_corners(scene, surface, members, [](const Primitive& pr, uint32_t v) {
    const glm::dvec3& p = pr.positions_m[v];
    return Key3{p.x, p.y, p.z};
  });
  Adjacency adj = build_adjacency(welded);
  const double cos_cone = std::cos(settings.cone_degrees * M_PI / 180.0);
  std::vector<uint8_t> assigned(members.size(), 0);
  std::vector<uint32_t> stamp(members.size(), 0);  // last seed that tried a triangle

  // Growth never leaves a connected component of the adjacency, so components
  // grow in parallel, each with its seeds in the serial order; the charts are
  // then put in the order of their seeds, as one serial loop would make them.
  // `assigned` and `stamp` are shared: a component touches only its own entries.
  std::vector<uint32_t> component(members.size(), UINT32_MAX);
  uint32_t n_comp = 0;
  {
    std::vector<uint32_t> stack;
    for (uint32_t i = 0; i < members.size(); ++i) {
      if (component[i] != UINT32_MAX) continue;
      component[i] = n_comp;
      stack.assign(1, i);
      while (!stack.empty()) {
        const uint32_t t = stack.back();
        stack.pop_back();
        for (uint32_t k = adj.offsets[t]; k < adj.offsets[t + 1]; ++k)
          if (component[adj.neighbours[k]] == UINT32_MAX) {
            component[adj.neighbours[k]] = n_comp;
            stack.push_back(adj.neighbours[k]);
          }
      }
      ++n_comp;
    }
  }
  const Groups by_comp = group_by_label(component, n_comp);  // triangles ascending in each

  // One chart from `seed`, which no chart holds yet; seed_id counts the
  // component's growth attempts (the stamps' marks).
  auto grow = [&](size_t seed, uint32_t& seed_id, size_t* overlap_splits) {
    ++seed_id;
    const glm::dvec3 n = normals[seed];
    // Basis of the projection plane: t along the axis least aligned with n.
    glm::dvec3 axis = std::fabs(n.x) < std::fabs(n.y) ? (std::fabs(n.x) < std::fabs(n.z) ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 0, 1))
                                                       : (std::fabs(n.y) < std::fabs(n.z) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
    glm::dvec3 tu = glm::normalize(glm::cross(axis, n)), tv = glm::cross(n, tu);
    glm::dvec3 origin;
    {
      glm::dvec3 p[3];
      triangle_positions(scene, surface.triangles[members[seed]], p);
      origin = p[0];
    }
    auto project = [&](uint32_t t, glm::dvec2 q[3]) {
      glm::dvec3 p[3];
      triangle_positions(scene, surface.triangles[members[t]], p);
      for (int k = 0; k < 3; ++k) q[k] = glm::dvec2(glm::dot(p[k] - origin, tu), glm::dot(p[k] - origin, tv));
    };
    PlaneGrid grid;
    grid.cell = std::max(1e-12, 2.0 * std::sqrt(areas[seed]));
    std::vector<uint32_t> local;
    std::vector<glm::dvec2> corners;
    bool checked = false;  // test every new triangle against the chart so far
    auto accept = [&](uint32_t t) {
      glm::dvec2 q[3];
      project(t, q);
      if (!checked) {
        local.push_back(t);
        for (int k = 0; k < 3; ++k) corners.push_back(q[k]);
        return true;
      }
      double eps = 1e-9 * grid.cell;
      bool overlap = false;
      for (uint32_t j : grid.big)
        if (interiors_overlap(q, &corners[3 * j], eps)) return false;
      bool in_grid = grid.for_cells(q, [&](uint64_t key) {
        if (overlap) return;
        auto it = grid.cells.find(key);
        if (it == grid.cells.end()) return;
        for (uint32_t j : it->second)
          if (interiors_overlap(q, &corners[3 * j], eps)) { overlap = true; return; }
      });
      if (!in_grid)  // a big triangle: against everything so far
        for (size_t j = 0; j < local.size() && !overlap; ++j) overlap = interiors_overlap(q, &corners[3 * j], eps);
      if (overlap) return false;
      uint32_t j = uint32_t(local.size());
      local.push_back(t);
      for (int k = 0; k < 3; ++k) corners.push_back(q[k]);
      if (in_grid)
        grid.for_cells(q, [&](uint64_t key) {
          auto& v = grid.cells[key];
          if (v.empty() || v.back() != j) v.push_back(j);
        });
      else
        grid.big.push_back(j);
      return true;
    };
    // Grow breadth-first within the normal cone. Most charts never overlap
    // themselves, so the first growth skips the overlap test and the whole chart
    // is checked once; only a chart that does overlap is grown again with every
    // triangle tested as it joins.
    bool stopped_by_overlap = false;
    for (int attempt = 0; attempt < 2; ++attempt) {
      checked = attempt == 1;
      local.clear();
      corners.clear();
      grid.cells.clear();
      grid.big.clear();
      accept(uint32_t(seed));
      assigned[seed] = 1;
      std::deque<uint32_t> queue{uint32_t(seed)};
      while (!queue.empty()) {
        uint32_t t = queue.front();
        queue.pop_front();
        for (uint32_t k = adj.offsets[t]; k < adj.offsets[t + 1]; ++k) {
          uint32_t o = adj.neighbours[k];
          if (assigned[o] || stamp[o] == seed_id) continue;
          stamp[o] = seed_id;
          if (glm::dot(normals[o], n) < cos_cone) continue;
          if (!accept(o)) { stopped_by_overlap = true; continue; }
          assigned[o] = 1;
          queue.push_back(o);
        }
      }
      if (checked || !any_overlap(corners, 1e-9 * grid.cell)) break;
      for (uint32_t t : local) assigned[t] = 0;  // grow again, checked
      ++seed_id;
    }
    if (stopped_by_overlap) ++*overlap_splits;
    Chart c;
    // Triangles in surface order inside the chart, with their corners.
    std::vector<uint32_t> order(local.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return local[a] < local[b]; });
    for (uint32_t j : order) {
      c.triangles.push_back(members[local[j]]);
      c.area_m2 += areas[local[j]];
      for (int k = 0; k < 3; ++k) c.corners_m.push_back(corners[3 * j + k]);
    }
    normalize_chart(c);
    return c;
  };

  struct Grown { std::vector<std::pair<uint32_t, Chart>> charts; size_t overlap_splits = 0; };
  std::vector<Grown> grown(n_comp);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n_comp), [&](const tbb::blocked_range<uint32_t>& r) {
    for (uint32_t comp = r.begin(); comp != r.end(); ++comp) {
      uint32_t seed_id = 0;
      for (uint32_t k = by_comp.offsets[comp]; k < by_comp.offsets[comp + 1]; ++k) {
        const uint32_t seed = by_comp.members[k];
        if (assigned[seed]) continue;
        grown[comp].charts.emplace_back(seed, grow(seed, seed_id, &grown[comp].overlap_splits));
      }
    }
  });
  std::vector<std::pair<uint32_t, uint32_t>> order;  // (seed, component), one per chart
  for (uint32_t comp = 0; comp < n_comp; ++comp) {
    for (const auto& sc : grown[comp].charts) order.push_back({sc.first, comp});
    if (stats) stats->overlap_splits += grown[comp].overlap_splits;
  }
  std::sort(order.begin(), order.end());
  std::vector<size_t> next(n_comp, 0);
  charts.reserve(charts.size() + order.size());
  for (const auto& o : order) charts.push_back(std::move(grown[o.second].charts[next[o.second]++].second));
}

std::vector<Chart> build_charts(const Scene& scene, const Surface& surface, const ChartSettings& settings,
                                ChartStats* stats) {
  std::vector<uint32_t> with_uv1, without_uv1;
  for (uint32_t i = 0; i < surface.triangles.size(); ++i) {
    const Primitive& pr = scene.primitives[surface.triangles[i].prim];
    (settings.use_uv1 && !pr.uv1.empty() ? with_uv1 : without_uv1).push_back(i);
  }
  std::vector<Chart> charts;
  build_uv1_charts(scene, surface, with_uv1, charts);
  size_t n_uv1 = charts.size();
  build_grown_charts(scene, surface, without_uv1, settings, stats, charts);
  size_t n_front = charts.size();
  // The back side of double-sided materials: the same layout, its own texels.
  for (size_t i = 0; i < n_front; ++i) {
    Chart back;
    back.side = 1;
    back.from_uv1 = charts[i].from_uv1;
    const Chart& f = charts[i];
    for (size_t j = 0; j < f.triangles.size(); ++j) {
      const SurfaceTriangle& t = surface.triangles[f.triangles[j]];
      if (!scene.materials[scene.primitives[t.prim].material].double_sided) continue;
      back.triangles.push_back(f.triangles[j]);
      for (int k = 0; k < 3; ++k) back.corners_m.push_back(f.corners_m[3 * j + k]);
      glm::dvec3 p[3];
      triangle_positions(scene, t, p);
      back.area_m2 += triangle_area(p);
    }
    if (back.triangles.empty()) continue;
    normalize_chart(back);
    charts.push_back(std::move(back));
  }
  if (stats) {
    stats->from_uv1 = n_uv1;
    stats->generated = n_front - n_uv1;
    stats->back = charts.size() - n_front;
  }
  return charts;
}

}  // namespace lumitex
