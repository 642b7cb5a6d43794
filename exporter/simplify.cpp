#include "exporter/simplify.h"

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <unordered_map>

#include <meshoptimizer.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "exporter/groups.h"
#include "exporter/pipeline.h"

namespace lumitex {

namespace {

struct Region {
  glm::dvec3 normal{0.0}, point{0.0};
  // Affine uv of a TEXCOORD_1 chart: uv = uv0 + s * du1 + t * du2 for p - p0 = s * e1 + t * e2.
  bool check_uv = false;
  glm::dvec3 e1{0.0}, e2{0.0};
  glm::dvec2 uv0{0.0}, du1{0.0}, du2{0.0};
  double g11 = 0, g12 = 0, g22 = 0, det = 0;
  glm::dvec2 uv_at(const glm::dvec3& p) const {
    glm::dvec3 d = p - point;
    double a = glm::dot(d, e1), b = glm::dot(d, e2);
    double s = (g22 * a - g12 * b) / det, t = (g11 * b - g12 * a) / det;
    return uv0 + s * du1 + t * du2;
  }
};

struct Tri {
  uint32_t w[3];   // welded vertex ids
  uint32_t li[3];  // the primitive's vertex at each corner (the region's copy of that position)
  uint32_t region;
  bool alive = true;
};

// The thinnest triangle a collapse may leave: 2 * area / longest edge^2.
constexpr double kMinQuality = 1e-3;

class PlanarSimplifier {
public:
  PlanarSimplifier(const std::vector<OutputPrimitive>& in, const std::vector<Chart>& charts,
                   const std::vector<int>& atlas_sizes, double planar_tol)
      : in_(in), charts_(charts), sizes_(atlas_sizes), tol_(planar_tol) {}

  std::vector<OutputPrimitive> run(SimplifyStats* st) {
    gather();
    // Each welded vertex's corners (3 t + k), ascending: the regions grow
    // through them, and each component's triangle lists start from them.
    corners_at_ = group_by(3 * tris_.size(), n_welded_, [this](size_t c) { return tris_[c / 3].w[c % 3]; });
    grow_regions();
    st->regions = regions_.size();
    // Connected pieces of the welded mesh share no vertex and no triangle, so
    // each is simplified on its own, in parallel; within one the order is fixed,
    // so the result does not depend on threads.
    std::vector<uint32_t> parent(n_welded_);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (const Tri& t : tris_)
      for (int k = 1; k < 3; ++k) {
        uint32_t a = find(t.w[0]), b = find(t.w[k]);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    std::vector<uint32_t> comp_of(n_welded_);
    uint32_t n_comp = 0;
    std::vector<uint32_t> id_of_root(n_welded_, UINT32_MAX);
    for (uint32_t v = 0; v < n_welded_; ++v) {
      uint32_t r = find(v);
      if (id_of_root[r] == UINT32_MAX) id_of_root[r] = n_comp++;
      comp_of[v] = id_of_root[r];
    }
    const Groups by_comp = group_by_label(comp_of, n_comp);  // vertices ascending in each
    slot_ = std::move(comp_of);  // each component's task writes its own vertices' slots
    std::vector<double> deviation(n_comp, 0.0);
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(uint32_t(0), n_comp, [&](uint32_t c) {
      Scratch& s = scratch.local();  // a component's task never waits, so never nests another
      // The component's triangle lists, in this thread's memory: only its
      // own vertices' lists live at once, not every vertex's. A vertex's list
      // is at its place in the component (slot_).
      const uint32_t first = by_comp.offsets[c], n = by_comp.offsets[c + 1] - first;
      if (s.inc.size() < n) s.inc.resize(n);
      for (uint32_t k = 0; k < n; ++k) {
        const uint32_t v = by_comp.members[first + k];
        slot_[v] = k;
        std::vector<uint32_t>& list = s.inc[k];
        list.clear();
        for (uint32_t i = corners_at_.offsets[v]; i < corners_at_.offsets[v + 1]; ++i)
          list.push_back(corners_at_.members[i] / 3);
      }
      for (int pass = 0; pass < 12; ++pass) {
        size_t done = 0;
        for (uint32_t k = by_comp.offsets[c]; k < by_comp.offsets[c + 1]; ++k)
          done += try_collapse(by_comp.members[k], &deviation[c], s);
        if (done == 0) break;
      }
    });
    for (double d : deviation) st->planar_deviation_m = std::max(st->planar_deviation_m, d);
    return rebuild();
  }

private:
  void gather() {
    std::vector<std::array<double, 3>> keys;
    size_t n_positions = 0;
    for (const OutputPrimitive& p : in_) n_positions += p.positions_m.size();
    keys.reserve(n_positions);
    for (const OutputPrimitive& p : in_) {
      base_.push_back(uint32_t(keys.size()));
      for (const glm::dvec3& q : p.positions_m) keys.push_back({q.x, q.y, q.z});
    }
    welded_of_ = weld(std::move(keys), &n_welded_);
    position_.resize(n_welded_);
    for (uint32_t p = 0; p < in_.size(); ++p)
      for (size_t i = 0; i < in_[p].positions_m.size(); ++i) position_[welded_of_[base_[p] + i]] = in_[p].positions_m[i];
    double largest = 0;
    for (const glm::dvec3& q : position_) largest = std::max({largest, std::fabs(q.x), std::fabs(q.y), std::fabs(q.z)});
    min_height_ = 64.0 * double(FLT_EPSILON) * largest;
    size_t n_tris = 0;
    for (const OutputPrimitive& p : in_) n_tris += p.indices.size() / 3;
    tris_.reserve(n_tris);
    first_tri_.assign(in_.size() + 1, 0);
    for (uint32_t p = 0; p < in_.size(); ++p) {
      first_tri_[p + 1] = first_tri_[p] + uint32_t(in_[p].indices.size() / 3);
      for (size_t t = 0; t + 2 < in_[p].indices.size(); t += 3) {
        Tri tr;
        for (int k = 0; k < 3; ++k) {
          tr.li[k] = in_[p].indices[t + k];
          tr.w[k] = welded_of_[base_[p] + tr.li[k]];
        }
        tr.region = 0;
        tris_.push_back(tr);
      }
    }
  }

  glm::dvec3 normal_of(const uint32_t w[3]) const {
    return glm::cross(position_[w[1]] - position_[w[0]], position_[w[2]] - position_[w[0]]);
  }

  // Connected triangles of one primitive and one chart in one plane with one affine uv.
  void grow_regions() {
    // A region is every triangle reachable from its seed through triangles
    // that join it, so the order of the neighbours does not matter: they are
    // found through the corners at each edge's first end, as they come (a
    // neighbour met twice is already done the second time).
    const std::vector<uint32_t>& off = corners_at_.offsets;
    const std::vector<uint32_t>& at = corners_at_.members;
    // A region never leaves its primitive, whose triangles are one range of
    // tris_, so the primitives grow in parallel, each with its seeds in order;
    // the regions are then numbered primitive after primitive, as one serial
    // loop over the seeds would number them. `done` is shared: a primitive
    // reads and writes only its own entries.
    std::vector<uint8_t> done(tris_.size(), 0);
    const std::vector<uint32_t>& first_tri = first_tri_;
    std::vector<std::vector<Region>> grown(in_.size());
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(in_.size())), [&](const tbb::blocked_range<uint32_t>& range) {
      std::vector<uint32_t> queue;
      for (uint32_t prim = range.begin(); prim != range.end(); ++prim) {
        const OutputPrimitive& op = in_[prim];
        const double texels = double(sizes_[op.atlas]);
        for (uint32_t seed = first_tri[prim]; seed < first_tri[prim + 1]; ++seed) {
          if (done[seed]) continue;
          const uint32_t rid = uint32_t(grown[prim].size());  // within the primitive, for now
          Region r;
          glm::dvec3 n = normal_of(tris_[seed].w);
          r.normal = glm::length(n) > 0 ? glm::normalize(n) : glm::dvec3(0.0);
          r.point = position_[tris_[seed].w[0]];
          const uint32_t chart = op.chart[seed - first_tri[prim]];
          if (charts_[chart].from_uv1) {
            r.check_uv = true;
            const uint32_t* li = &op.indices[3 * size_t(seed - first_tri[prim])];
            r.e1 = op.positions_m[li[1]] - op.positions_m[li[0]];
            r.e2 = op.positions_m[li[2]] - op.positions_m[li[0]];
            r.point = op.positions_m[li[0]];
            r.uv0 = glm::dvec2(op.uv[li[0]]);
            r.du1 = glm::dvec2(op.uv[li[1]]) - r.uv0;
            r.du2 = glm::dvec2(op.uv[li[2]]) - r.uv0;
            r.g11 = glm::dot(r.e1, r.e1); r.g12 = glm::dot(r.e1, r.e2); r.g22 = glm::dot(r.e2, r.e2);
            r.det = r.g11 * r.g22 - r.g12 * r.g12;
          }
          grown[prim].push_back(r);
          done[seed] = 1;
          tris_[seed].region = rid;
          queue.assign(1, seed);
          const bool usable = glm::length(n) > 0 && (!r.check_uv || r.det > 0);
          for (size_t qi = 0; usable && qi < queue.size(); ++qi) {
            const uint32_t t = queue[qi];
            for (int e = 0; e < 3; ++e) {
              const uint32_t a = tris_[t].w[e], b = tris_[t].w[(e + 1) % 3];
              if (a == b) continue;  // joins nothing
              for (uint32_t i = off[a]; i < off[a + 1]; ++i) {
                const uint32_t o = at[i] / 3;
                if (o < first_tri[prim] || o >= first_tri[prim + 1] || done[o] || op.chart[o - first_tri[prim]] != chart)
                  continue;
                const uint32_t* ow = tris_[o].w;
                if (!(ow[0] == b || ow[1] == b || ow[2] == b)) continue;
                if (!joins(r, o, op, o - first_tri[prim], texels)) continue;
                done[o] = 1;
                tris_[o].region = rid;
                queue.push_back(o);
              }
            }
          }
        }
      }
    });
    for (uint32_t p = 0; p < in_.size(); ++p) {
      const uint32_t base = uint32_t(regions_.size());
      for (uint32_t t = first_tri[p]; t < first_tri[p + 1]; ++t) tris_[t].region += base;
      regions_.insert(regions_.end(), grown[p].begin(), grown[p].end());
    }
  }

  // Whether triangle t, number `local` of primitive op, joins region r.
  bool joins(const Region& r, uint32_t t, const OutputPrimitive& op, uint32_t local, double texels) const {
    glm::dvec3 n = normal_of(tris_[t].w);
    double len = glm::length(n);
    if (!(len > 0) || glm::dot(n, r.normal) < std::cos(1.0 * M_PI / 180.0) * len) return false;
    for (int k = 0; k < 3; ++k)
      if (std::fabs(glm::dot(position_[tris_[t].w[k]] - r.point, r.normal)) > tol_) return false;
    if (r.check_uv) {
      const uint32_t* li = &op.indices[3 * size_t(local)];
      for (int k = 0; k < 3; ++k) {
        glm::dvec2 d = (r.uv_at(op.positions_m[li[k]]) - glm::dvec2(op.uv[li[k]])) * texels;
        if (std::max(std::fabs(d.x), std::fabs(d.y)) > 1.0 / 16.0) return false;
      }
    }
    return true;
  }

  // The fan of v in one region: whether it is closed (interior) or one open
  // chain, and the chain's ends.
  struct Fan {
    uint32_t region;
    std::vector<uint32_t> tris;
    bool interior = false;
    uint32_t first = 0, last = 0;  // open fan: the neighbours on the region's border
  };
  // The fans of one vertex; their triangle lists keep their memory from one
  // vertex to the next.
  struct Fans {
    std::vector<Fan> all;
    size_t n = 0;
    const Fan* begin() const { return all.data(); }
    const Fan* end() const { return all.data() + n; }
    size_t size() const { return n; }
    const Fan& operator[](size_t i) const { return all[i]; }
    Fan& operator[](size_t i) { return all[i]; }
    Fan& back() { return all[n - 1]; }
    void clear() { n = 0; }
    void push(uint32_t region) {
      if (n == all.size()) all.emplace_back();
      Fan& f = all[n++];
      f.region = region;
      f.tris.clear();
      f.interior = false;
      f.first = f.last = 0;
    }
  };
  // What a collapse attempt works in, kept by each thread from vertex to
  // vertex: fresh vectors at every vertex put malloc and free at a quarter of
  // the stage.
  struct Scratch {
    std::vector<std::vector<uint32_t>> inc;  // the component's vertices' triangles, by slot_ (dead ones dropped lazily)
    Fans fans;
    std::vector<std::pair<uint32_t, uint32_t>> np;
    std::vector<uint32_t> sorted, candidates, nb, both, thirds, nu, nv, common;
    std::vector<std::pair<double, uint32_t>> ranked;
  };

  bool make_fan(uint32_t v, Fan& f, std::vector<std::pair<uint32_t, uint32_t>>& np) const {
    // next/prev neighbour of v in each triangle (counter-clockwise corners).
    np.clear();
    for (uint32_t t : f.tris) {
      const Tri& tr = tris_[t];
      int k = tr.w[0] == v ? 0 : tr.w[1] == v ? 1 : 2;
      uint32_t a = tr.w[(k + 1) % 3], b = tr.w[(k + 2) % 3];
      if (a == v || b == v || a == b) return false;
      np.emplace_back(a, b);
    }
    const size_t n = np.size();
    auto index_with_next = [&](uint32_t x) -> int {
      int found = -1;
      for (size_t i = 0; i < n; ++i)
        if (np[i].first == x) {
          if (found >= 0) return -2;  // two triangles on one side of an edge
          found = int(i);
        }
      return found;
    };
    int start = -1;
    size_t next_only = 0, prev_only = 0;
    for (size_t i = 0; i < n; ++i) {
      if (index_with_next(np[i].first) == -2) return false;
      bool as_prev = false, as_next = false;
      for (size_t j = 0; j < n; ++j) {
        as_prev |= np[j].second == np[i].first;
        as_next |= np[j].first == np[i].second;
      }
      if (!as_prev) { ++next_only; start = int(i); f.first = np[i].first; }
      if (!as_next) { ++prev_only; f.last = np[i].second; }
    }
    if (next_only != prev_only || next_only > 1) return false;
    f.interior = next_only == 0;
    if (f.interior) start = 0;
    // Walk the fan: every triangle exactly once, as one cycle or one chain.
    size_t steps = 0;
    int cur = start;
    while (cur >= 0 && steps <= n) {
      ++steps;
      uint32_t b = np[size_t(cur)].second;
      if (!f.interior && b == f.last) break;
      cur = index_with_next(b);
      if (cur == start) break;
    }
    return steps == n && (f.interior || f.first != f.last);
  }

  void neighbours_in(uint32_t u, const std::vector<uint32_t>& at_u, uint32_t region, std::vector<uint32_t>& out) const {
    out.clear();
    for (uint32_t t : at_u) {
      const Tri& tr = tris_[t];
      if (!tr.alive || tr.region != region) continue;
      for (uint32_t w : tr.w)
        if (w != u) out.push_back(w);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  // Smallest quality (2 * area / longest edge^2) of the triangles left if v moves
  // to u, or -1 if the move turns, collapses or folds a triangle.
  double collapse_quality(uint32_t v, uint32_t u, const Fans& fans) const {
    double q = 1e300;
    for (const Fan& f : fans) {
      const Region& r = regions_[f.region];
      size_t shared = 0;
      for (uint32_t t : f.tris) {
        const Tri& tr = tris_[t];
        if (tr.w[0] == u || tr.w[1] == u || tr.w[2] == u) {
          ++shared;
          continue;
        }
        uint32_t w[3];
        for (int k = 0; k < 3; ++k) w[k] = tr.w[k] == v ? u : tr.w[k];
        glm::dvec3 n = normal_of(w);
        double a2 = glm::dot(n, r.normal);
        double longest = 0;
        for (int k = 0; k < 3; ++k) {
          glm::dvec3 e = position_[w[(k + 1) % 3]] - position_[w[k]];
          longest = std::max(longest, glm::dot(e, e));
        }
        double quality = longest > 0 ? a2 / longest : -1;
        // Thin triangles are refused: writers store float32 (and Draco a grid
        // as fine as the thinnest triangle), where a sliver turns degenerate.
        if (!(quality > kMinQuality) || !(a2 > min_height_ * std::sqrt(longest))) return -1;
        q = std::min(q, quality);
      }
      if (shared != (f.interior ? 2u : 1u)) return -1;
    }
    return q;
  }

  // Link condition in every region: u and v share no neighbour but the third
  // corners of the triangles they share (else the collapse would fold the mesh).
  bool link_ok(uint32_t v, uint32_t u, const Fans& fans, Scratch& s) const {
    std::vector<uint32_t>& thirds = s.thirds;
    std::vector<uint32_t>& nu = s.nu;
    std::vector<uint32_t>& nv = s.nv;
    std::vector<uint32_t>& common = s.common;
    for (const Fan& f : fans) {
      thirds.clear();
      for (uint32_t t : f.tris) {
        const Tri& tr = tris_[t];
        if (tr.w[0] == u || tr.w[1] == u || tr.w[2] == u)
          for (uint32_t w : tr.w)
            if (w != u && w != v) thirds.push_back(w);
      }
      // Link condition: u and v share no neighbour but the triangles they share.
      neighbours_in(u, s.inc[slot_[u]], f.region, nu);
      nv.clear();
      for (uint32_t t : f.tris)
        for (uint32_t w : tris_[t].w)
          if (w != v) nv.push_back(w);
      std::sort(nv.begin(), nv.end());
      nv.erase(std::unique(nv.begin(), nv.end()), nv.end());
      common.clear();
      std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
      std::sort(thirds.begin(), thirds.end());
      if (common != thirds) return false;
    }
    return true;
  }

  bool try_collapse(uint32_t v, double* deviation, Scratch& s) {
    std::vector<uint32_t>& incident = s.inc[slot_[v]];
    incident.erase(std::remove_if(incident.begin(), incident.end(), [&](uint32_t t) { return !tris_[t].alive; }),
                   incident.end());
    if (incident.empty()) return false;
    std::vector<uint32_t>& sorted = s.sorted;
    sorted.assign(incident.begin(), incident.end());
    std::sort(sorted.begin(), sorted.end(), [&](uint32_t a, uint32_t b) {
      return tris_[a].region < tris_[b].region || (tris_[a].region == tris_[b].region && a < b);
    });
    Fans& fans = s.fans;
    fans.clear();
    for (uint32_t t : sorted) {
      if (fans.size() == 0 || fans.back().region != tris_[t].region) fans.push(tris_[t].region);
      fans.back().tris.push_back(t);
    }
    for (size_t i = 0; i < fans.size(); ++i)
      if (!make_fan(v, fans[i], s.np)) return false;
    std::vector<uint32_t>& candidates = s.candidates;
    candidates.clear();
    const glm::dvec3& pv = position_[v];
    size_t interior = 0;
    for (const Fan& f : fans) interior += f.interior;
    if (interior == fans.size()) {
      // Inside every region it belongs to (both sides of a double-sided surface
      // share positions): u must be a neighbour in all of them.
      for (size_t i = 0; i < fans.size(); ++i) {
        std::vector<uint32_t>& nb = s.nb;
        nb.clear();
        for (uint32_t t : fans[i].tris)
          for (uint32_t w : tris_[t].w)
            if (w != v) nb.push_back(w);
        std::sort(nb.begin(), nb.end());
        nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
        if (i == 0) { std::swap(candidates, nb); continue; }
        std::vector<uint32_t>& both = s.both;
        both.clear();
        std::set_intersection(candidates.begin(), candidates.end(), nb.begin(), nb.end(), std::back_inserter(both));
        std::swap(candidates, both);
      }
      if (candidates.empty()) return false;
    } else {
      if (interior) return false;  // inside one region, on another's border
      uint32_t a = fans[0].first, b = fans[0].last;
      for (const Fan& f : fans)
        if (!((f.first == a && f.last == b) || (f.first == b && f.last == a))) return false;
      // v on the straight segment from a to b.
      glm::dvec3 da = position_[a] - pv, db = position_[b] - pv;
      double la = glm::length(da), lb = glm::length(db);
      if (!(la > 0 && lb > 0) || glm::dot(da, db) >= 0) return false;
      glm::dvec3 ab = position_[b] - position_[a];
      double dist = glm::length(glm::cross(pv - position_[a], ab)) / glm::length(ab);
      if (dist > tol_) return false;
      candidates.assign({a, b});
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    // The candidate leaving the best triangles whose collapse does not fold.
    std::vector<std::pair<double, uint32_t>>& ranked = s.ranked;
    ranked.clear();
    for (uint32_t u : candidates) {
      double q = collapse_quality(v, u, fans);
      if (q > 0) ranked.emplace_back(-q, u);
    }
    std::sort(ranked.begin(), ranked.end());
    uint32_t best = UINT32_MAX;
    for (const auto& c : ranked)
      if (link_ok(v, c.second, fans, s)) { best = c.second; break; }
    if (best == UINT32_MAX) return false;
    for (const Fan& f : fans) {
      const Region& r = regions_[f.region];
      *deviation = std::max(*deviation, std::fabs(glm::dot(pv - r.point, r.normal)));
      // The region's own vertex at u: from a triangle that has both u and v.
      uint32_t u_local = UINT32_MAX;
      for (uint32_t t : f.tris)
        for (int k = 0; k < 3; ++k)
          if (tris_[t].w[k] == best) u_local = tris_[t].li[k];
      for (uint32_t t : f.tris) {
        Tri& tr = tris_[t];
        if (tr.w[0] == best || tr.w[1] == best || tr.w[2] == best) { tr.alive = false; continue; }
        for (int k = 0; k < 3; ++k)
          if (tr.w[k] == v) { tr.w[k] = best; tr.li[k] = u_local; }
        s.inc[slot_[best]].push_back(t);
      }
    }
    std::vector<uint32_t>& at_u = s.inc[slot_[best]];
    if (at_u.size() > 32)
      at_u.erase(std::remove_if(at_u.begin(), at_u.end(), [&](uint32_t t) { return !tris_[t].alive; }), at_u.end());
    incident.clear();
    return true;
  }

  std::vector<OutputPrimitive> rebuild() const {
    std::vector<OutputPrimitive> out(in_.size());
    std::vector<uint32_t> renumber;
    for (uint32_t p = 0; p < in_.size(); ++p) {
      const OutputPrimitive& op = in_[p];
      OutputPrimitive& o = out[p];
      o.node = op.node;
      o.atlas = op.atlas;
      o.side = op.side;
      renumber.assign(op.positions_m.size(), UINT32_MAX);
      for (uint32_t t = first_tri_[p]; t < first_tri_[p + 1]; ++t) {
        if (!tris_[t].alive) continue;
        for (int k = 0; k < 3; ++k) {
          const uint32_t li = tris_[t].li[k];
          uint32_t& n = renumber[li];
          if (n == UINT32_MAX) {
            n = uint32_t(o.positions_m.size());
            o.positions_m.push_back(op.positions_m[li]);
            o.uv.push_back(op.uv[li]);
          }
          o.indices.push_back(n);
        }
        o.chart.push_back(op.chart[t - first_tri_[p]]);
      }
    }
    return out;
  }

  const std::vector<OutputPrimitive>& in_;
  const std::vector<Chart>& charts_;
  const std::vector<int>& sizes_;
  const double tol_;
  double min_height_ = 0;  // 64 float32 steps at the largest coordinate
  std::vector<uint32_t> base_, welded_of_;
  uint32_t n_welded_ = 0;
  std::vector<glm::dvec3> position_;
  std::vector<Tri> tris_;
  std::vector<uint32_t> first_tri_;  // primitive p's triangles: tris_[first_tri_[p] .. first_tri_[p + 1])
  std::vector<Region> regions_;
  Groups corners_at_;          // each welded vertex's corners, 3 t + k
  std::vector<uint32_t> slot_;  // each welded vertex's place in its component
};

// meshoptimizer on each (primitive, generated chart) group, border locked.
void simplify_curved(std::vector<OutputPrimitive>& prims, const std::vector<Chart>& charts, double tolerance_m,
                     double max_auto_m, SimplifyStats* st) {
  struct Group { uint32_t prim, chart; std::vector<uint32_t> tris; };
  std::vector<Group> groups;
  for (uint32_t p = 0; p < prims.size(); ++p) {
    std::map<uint32_t, std::vector<uint32_t>> by_chart;
    for (uint32_t t = 0; t < prims[p].chart.size(); ++t) by_chart[prims[p].chart[t]].push_back(t);
    for (auto& kv : by_chart)
      if (!charts[kv.first].from_uv1 && kv.second.size() > 2) groups.push_back({p, kv.first, std::move(kv.second)});
  }
  std::vector<std::vector<uint32_t>> result(groups.size());  // new corner indices (primitive's), empty: unchanged
  std::vector<double> error(groups.size(), 0.0);
  tbb::parallel_for(size_t(0), groups.size(), [&](size_t g) {
    const Group& gr = groups[g];
    const OutputPrimitive& op = prims[gr.prim];
    std::unordered_map<uint32_t, uint32_t> to_local;
    std::vector<uint32_t> back, idx;
    for (uint32_t t : gr.tris)
      for (int k = 0; k < 3; ++k) {
        uint32_t v = op.indices[3 * t + k];
        auto ins = to_local.emplace(v, uint32_t(back.size()));
        if (ins.second) back.push_back(v);
        idx.push_back(ins.first->second);
      }
    glm::dvec3 centre(0.0);
    for (uint32_t v : back) centre += op.positions_m[v];
    centre /= double(back.size());
    std::vector<float> pos;
    for (uint32_t v : back) {
      glm::dvec3 q = op.positions_m[v] - centre;
      pos.insert(pos.end(), {float(q.x), float(q.y), float(q.z)});
    }
    const Chart& c = charts[gr.chart];
    double tol = tolerance_m > 0 ? tolerance_m : std::min(max_auto_m, 0.5 / std::max(c.texels_per_metre, 1e-9));
    float scale = meshopt_simplifyScale(pos.data(), back.size(), 3 * sizeof(float));
    if (!(scale > 0)) return;
    // meshoptimizer keeps triangles from turning over but may leave some with
    // no area (three corners on one line), which float32 and Draco then drop,
    // opening a T-junction: such a result is retried at half the tolerance, and
    // after three tries the group stays as it was.
    auto thin = [&](const std::vector<uint32_t>& tri_idx) {
      for (size_t i = 0; i < tri_idx.size(); i += 3) {
        const glm::dvec3& a = op.positions_m[back[tri_idx[i]]];
        const glm::dvec3& b = op.positions_m[back[tri_idx[i + 1]]];
        const glm::dvec3& c = op.positions_m[back[tri_idx[i + 2]]];
        double longest = std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
        if (!(glm::length(glm::cross(b - a, c - a)) > kMinQuality * longest)) return true;
      }
      return false;
    };
    for (int attempt = 0; attempt < 3; ++attempt, tol *= 0.5) {
      std::vector<uint32_t> dst(idx.size());
      float err = 0;
      size_t n = meshopt_simplify(dst.data(), idx.data(), idx.size(), pos.data(), back.size(), 3 * sizeof(float), 0,
                                  float(tol / scale), meshopt_SimplifyLockBorder, &err);
      if (n >= idx.size()) return;
      dst.resize(n);
      if (thin(dst)) continue;
      for (uint32_t& i : dst) i = back[i];
      result[g] = std::move(dst);
      error[g] = double(err) * scale;
      return;
    }
  });
  for (size_t g = 0; g < groups.size(); ++g)
    if (!result[g].empty()) {
      ++st->curved_groups;
      st->curved_deviation_m = std::max(st->curved_deviation_m, error[g]);
    }
  // Rebuild the primitives whose groups changed, in triangle order of groups.
  std::vector<std::vector<size_t>> changed(prims.size());
  for (size_t g = 0; g < groups.size(); ++g)
    if (!result[g].empty()) changed[groups[g].prim].push_back(g);
  for (uint32_t p = 0; p < prims.size(); ++p) {
    if (changed[p].empty()) continue;
    OutputPrimitive& op = prims[p];
    std::vector<uint8_t> replaced(op.chart.size(), 0);
    for (size_t g : changed[p])
      for (uint32_t t : groups[g].tris) replaced[t] = 1;
    std::vector<uint32_t> idx, chart;
    for (uint32_t t = 0; t < op.chart.size(); ++t)
      if (!replaced[t]) {
        idx.insert(idx.end(), op.indices.begin() + 3 * t, op.indices.begin() + 3 * t + 3);
        chart.push_back(op.chart[t]);
      }
    for (size_t g : changed[p]) {
      idx.insert(idx.end(), result[g].begin(), result[g].end());
      chart.insert(chart.end(), result[g].size() / 3, groups[g].chart);
    }
    // Drop vertices no triangle uses any more.
    std::vector<int64_t> remap(op.positions_m.size(), -1);
    OutputPrimitive o;
    o.node = op.node; o.atlas = op.atlas; o.side = op.side;
    for (uint32_t& i : idx) {
      if (remap[i] < 0) {
        remap[i] = int64_t(o.positions_m.size());
        o.positions_m.push_back(op.positions_m[i]);
        o.uv.push_back(op.uv[i]);
      }
      i = uint32_t(remap[i]);
    }
    o.indices = std::move(idx);
    o.chart = std::move(chart);
    op = std::move(o);
  }
}

size_t count_triangles(const std::vector<OutputPrimitive>& p) {
  size_t n = 0;
  for (const OutputPrimitive& o : p) n += o.indices.size() / 3;
  return n;
}

}  // namespace

std::vector<OutputPrimitive> simplify_meshes(const std::vector<OutputPrimitive>& in, const std::vector<Chart>& charts,
                                             const std::vector<int>& atlas_sizes, const SimplifySettings& settings,
                                             SimplifyStats* stats) {
  SimplifyStats st;
  st.triangles_in = count_triangles(in);
  for (const OutputPrimitive& p : in) st.vertices_in += p.positions_m.size();
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const OutputPrimitive& p : in)
    for (const glm::dvec3& q : p.positions_m) { lo = glm::min(lo, q); hi = glm::max(hi, q); }
  const double extent = lo.x <= hi.x ? std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, 1e-9}) : 1.0;
  const double planar_tol = settings.planar_tolerance_m > 0 ? settings.planar_tolerance_m : extent / 1048576.0;
  st.tolerance_m = settings.tolerance_m;
  auto t0 = std::chrono::steady_clock::now();
  PlanarSimplifier planar(in, charts, atlas_sizes, planar_tol);
  std::vector<OutputPrimitive> out = planar.run(&st);
  auto t1 = std::chrono::steady_clock::now();
  st.triangles_planar = count_triangles(out);
  // Curved charts: the given tolerance, or half a texel of each chart, at most extent / 1000.
  simplify_curved(out, charts, settings.tolerance_m, extent / 1000.0, &st);
  auto t2 = std::chrono::steady_clock::now();
  st.triangles_out = count_triangles(out);
  for (const OutputPrimitive& p : out) st.vertices_out += p.positions_m.size();
  st.seconds_planar = std::chrono::duration<double>(t1 - t0).count();
  st.seconds_curved = std::chrono::duration<double>(t2 - t1).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace lumitex
