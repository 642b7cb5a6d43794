#include "exporter/pack.h"

#include <algorithm>
#include <numeric>

namespace lumitex {

namespace {

struct Skyline {
  struct Segment { int x, y, w; };
  int size;
  std::vector<Segment> segs;
  explicit Skyline(int s) : size(s), segs{{0, 0, s}} {}

  // Lowest y at which a w-wide rectangle starting at segment i rests, or -1.
  int fit(size_t i, int w) const {
    int x = segs[i].x;
    if (x + w > size) return -1;
    int y = 0, left = w;
    for (size_t j = i; left > 0; ++j) {
      y = std::max(y, segs[j].y);
      left -= segs[j].w;
    }
    return y;
  }

  struct Spot { int x = 0, y = 0; size_t seg = 0; bool ok = false; };
  Spot find(int w, int h) const {
    Spot best;
    int best_top = 0;
    for (size_t i = 0; i < segs.size(); ++i) {
      int y = fit(i, w);
      if (y < 0 || y + h > size) continue;
      int top = y + h;
      if (!best.ok || top < best_top || (top == best_top && segs[i].x < best.x)) {
        best = {segs[i].x, y, i, true};
        best_top = top;
      }
    }
    return best;
  }

  void place(const Spot& s, int w, int h) {
    Segment add{s.x, s.y + h, w};
    size_t i = s.seg;
    // Remove (or trim) the segments the new one covers.
    int end = s.x + w;
    size_t j = i;
    while (j < segs.size() && segs[j].x < end) {
      int seg_end = segs[j].x + segs[j].w;
      if (seg_end <= end) { ++j; continue; }
      segs[j].w = seg_end - end;
      segs[j].x = end;
      break;
    }
    segs.erase(segs.begin() + i, segs.begin() + j);
    segs.insert(segs.begin() + i, add);
    // Merge equal-height neighbours.
    for (size_t k = 0; k + 1 < segs.size();) {
      if (segs[k].y == segs[k + 1].y) { segs[k].w += segs[k + 1].w; segs.erase(segs.begin() + k + 1); }
      else ++k;
    }
  }
};

// The gutter a chart kept apart to `level` needs (pack.h).
int mip_gutter(int level, int gutter) { return level > 0 ? std::max(gutter, 1 << (level - 1)) : gutter; }

// Packs the given charts into atlases of `size`; returns the number of atlases,
// or -1 if `max_atlases` would be exceeded. `order` lists the charts by
// non-increasing alignment, so every skyline coordinate (a sum of rectangle
// sides that are multiples of the alignments placed so far) is a multiple of
// the current chart's alignment: placements are aligned without searching.
int pack_into(std::vector<Chart>& charts, const std::vector<uint32_t>& order, int size, int max_atlases) {
  std::vector<Skyline> atlases;
  for (uint32_t ci : order) {
    Chart& c = charts[ci];
    int w = round_up(c.width_px + 2 * c.gutter, c.align), h = round_up(c.height_px + 2 * c.gutter, c.align);
    bool placed = false;
    for (size_t a = 0; a < atlases.size() && !placed; ++a) {
      Skyline::Spot s0 = atlases[a].find(w, h);
      Skyline::Spot s1 = w != h ? atlases[a].find(h, w) : Skyline::Spot();
      bool use_rot = s1.ok && (!s0.ok || s1.y + w < s0.y + h || (s1.y + w == s0.y + h && s1.x < s0.x));
      if (!s0.ok && !use_rot) continue;
      if (use_rot) atlases[a].place(s1, h, w); else atlases[a].place(s0, w, h);
      const Skyline::Spot& s = use_rot ? s1 : s0;
      c.atlas = int(a); c.x = s.x; c.y = s.y; c.rotated = use_rot;
      placed = true;
    }
    if (placed) continue;
    if (max_atlases > 0 && int(atlases.size()) >= max_atlases) return -1;
    atlases.emplace_back(size);
    Skyline::Spot s0 = atlases.back().find(w, h);
    bool rot = !s0.ok;
    Skyline::Spot s = rot ? atlases.back().find(h, w) : s0;
    if (!s.ok) return -1;  // cannot happen: choose_densities made every chart fit
    if (rot) atlases.back().place(s, h, w); else atlases.back().place(s, w, h);
    c.atlas = int(atlases.size()) - 1; c.x = s.x; c.y = s.y; c.rotated = rot;
  }
  return int(atlases.size());
}

}  // namespace

int chart_mip_level(const Chart& c, const PackSettings& st) {
  int k = 0;
  const int side = std::min(c.width_px, c.height_px), longer = std::max(c.width_px, c.height_px);
  while (k < st.mip_levels && (side >> (k + 1)) >= kMipMinTexels &&
         round_up(longer + 2 * mip_gutter(k + 1, st.gutter), 2 << k) <= st.atlas_size)
    ++k;
  return k;
}

void set_chart_margins(Chart& c, const PackSettings& st) {
  const int k = chart_mip_level(c, st);
  c.gutter = mip_gutter(k, st.gutter);
  c.align = 1 << k;
}

int max_rect_overhead(const PackSettings& st) {
  int worst = 0;
  for (int k = 0; k <= std::clamp(st.mip_levels, 0, kMipLevelsAlwaysFit); ++k) worst = std::max(worst, 2 * mip_gutter(k, st.gutter) + (1 << k) - 1);
  return worst;
}

PackResult pack_charts(std::vector<Chart>& charts, const PackSettings& st) {
  for (Chart& c : charts) set_chart_margins(c, st);
  // Coarsest alignment first (pack_into relies on it), then largest first: by
  // longer side, then shorter side, then input order.
  std::vector<uint32_t> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    if (charts[a].align != charts[b].align) return charts[a].align > charts[b].align;
    int la = std::max(charts[a].width_px, charts[a].height_px), lb = std::max(charts[b].width_px, charts[b].height_px);
    if (la != lb) return la > lb;
    int sa = std::min(charts[a].width_px, charts[a].height_px), sb = std::min(charts[b].width_px, charts[b].height_px);
    return sa > sb;
  });
  int n = pack_into(charts, order, st.atlas_size, 0);
  PackResult r;
  r.atlas_sizes.assign(std::max(n, 0), st.atlas_size);
  if (n > 0 && st.shrink_last) {
    // Repack the last atlas's charts into smaller squares while they fit in one.
    int last = n - 1;
    std::vector<uint32_t> sub;
    for (uint32_t ci : order)
      if (charts[ci].atlas == last) sub.push_back(ci);
    std::vector<Chart> saved;
    for (uint32_t ci : sub) saved.push_back(charts[ci]);
    int size = st.atlas_size;
    for (int s = st.atlas_size / 2; s >= 4; s /= 2) {
      bool fits = true;
      for (uint32_t ci : sub)
        if (std::max(chart_rect_width(charts[ci]), chart_rect_height(charts[ci])) > s) { fits = false; break; }
      if (!fits || pack_into(charts, sub, s, 1) != 1) break;
      size = s;
      for (size_t k = 0; k < sub.size(); ++k) saved[k] = charts[sub[k]];
    }
    for (size_t k = 0; k < sub.size(); ++k) { charts[sub[k]] = saved[k]; charts[sub[k]].atlas = last; }
    r.atlas_sizes[last] = size;
  }
  r.utilisation.assign(r.atlas_sizes.size(), 0.0);
  double used = 0, total = 0;
  for (const Chart& c : charts)
    r.utilisation[c.atlas] += double(chart_rect_width(c)) * chart_rect_height(c);
  for (size_t a = 0; a < r.atlas_sizes.size(); ++a) {
    double area = double(r.atlas_sizes[a]) * r.atlas_sizes[a];
    used += r.utilisation[a];
    total += area;
    r.utilisation[a] /= area;
  }
  r.total_utilisation = total > 0 ? used / total : 0.0;
  for (const Chart& c : charts) {
    size_t k = 0;
    while ((1 << (k + 1)) <= c.align) ++k;
    if (r.charts_by_mip_level.size() <= k) r.charts_by_mip_level.resize(k + 1, 0);
    ++r.charts_by_mip_level[k];
  }
  return r;
}

}  // namespace lumitex
