#include "exporter/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tsl/robin_map.h>

#include "exporter/texture_release.h"

namespace lumitex {

namespace {

class StageClock {
public:
  explicit StageClock(Report& r) : report_(r), t0_(std::chrono::steady_clock::now()) {}
  void lap(const char* stage) {
    auto t = std::chrono::steady_clock::now();
    report_.timings_s.emplace_back(stage, std::chrono::duration<double>(t - t0_).count());
    t0_ = t;
  }

private:
  Report& report_;
  std::chrono::steady_clock::time_point t0_;
};

DensitySummary summarize(std::vector<double> v) {
  DensitySummary d;
  if (v.empty()) return d;
  std::sort(v.begin(), v.end());
  d.min = v.front();
  d.max = v.back();
  d.median = v[v.size() / 2];
  return d;
}

}  // namespace

std::vector<OutputPrimitive> build_output_primitives(const Scene& scene, const Surface& surface,
                                                     const std::vector<Chart>& charts,
                                                     const std::vector<int>& atlas_sizes) {
  // A chart's triangles form one piece per node they belong to (in the order
  // its triangles first reach that node). An output primitive, keyed by (node,
  // atlas, side), is its pieces in chart order. Two passes over the charts, in
  // parallel: the first sizes the pieces, the second writes each where it
  // goes in arrays allocated once. The result is what one serial pass over the
  // charts would append.
  struct Piece {
    int node = 0;
    uint32_t vertices = 0, triangles = 0;
    uint32_t output = 0, first_vertex = 0, first_triangle = 0;  // where it goes (set between the passes)
  };
  std::vector<std::vector<Piece>> pieces(charts.size());
  // Calls visit(t, k, n, added, q, primitive, vertex) for corner q of each
  // triangle t of chart ci, in order: the corner is in piece k (made on first
  // use), and its vertex is number n of that piece, new there if `added`.
  auto for_each_corner = [&](size_t ci, auto&& visit) {
    const Chart& c = charts[ci];
    std::vector<Piece>& ps = pieces[ci];
    std::vector<uint32_t> counts(ps.size(), 0);
    // (primitive << 32 | vertex) to its number in its piece: an open-addressing
    // map (Debian's robin-map-dev), one allocation per chart; a node-based hash
    // map spent most of its time in malloc and free.
    tsl::robin_map<uint64_t, uint32_t> seen(3 * c.triangles.size());
    for (size_t t = 0; t < c.triangles.size(); ++t) {
      const SurfaceTriangle& st = surface.triangles[c.triangles[t]];
      const Primitive& pr = scene.primitives[st.prim];
      size_t k = 0;
      while (k < ps.size() && ps[k].node != pr.node) ++k;
      if (k == ps.size()) {
        ps.push_back(Piece{pr.node});
        counts.push_back(0);
      }
      for (int q = 0; q < 3; ++q) {
        const uint32_t v = pr.indices[3 * st.index + q];
        const auto [it, added] = seen.try_emplace((uint64_t(st.prim) << 32) | v, counts[k]);
        counts[k] += added;
        visit(t, k, it->second, added, q, pr, v);
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, charts.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t ci = r.begin(); ci != r.end(); ++ci)
      for_each_corner(ci, [&](size_t, size_t k, uint32_t, bool added, int q, const Primitive&, uint32_t) {
        pieces[ci][k].vertices += added;
        pieces[ci][k].triangles += q == 0;
      });
  });
  // Output primitives in key order; each piece's place in its primitive.
  std::map<std::tuple<int, int, int>, uint32_t> index_of;
  for (size_t ci = 0; ci < charts.size(); ++ci)
    for (const Piece& pc : pieces[ci]) index_of.emplace(std::make_tuple(pc.node, charts[ci].atlas, charts[ci].side), 0);
  std::vector<OutputPrimitive> out(index_of.size());
  {
    uint32_t o = 0;
    for (auto& kv : index_of) {
      std::tie(out[o].node, out[o].atlas, out[o].side) = kv.first;
      kv.second = o++;
    }
  }
  std::vector<std::pair<uint32_t, uint32_t>> size_of(out.size(), {0, 0});  // vertices, triangles
  for (size_t ci = 0; ci < charts.size(); ++ci)
    for (Piece& pc : pieces[ci]) {
      pc.output = index_of[{pc.node, charts[ci].atlas, charts[ci].side}];
      pc.first_vertex = size_of[pc.output].first;
      pc.first_triangle = size_of[pc.output].second;
      size_of[pc.output].first += pc.vertices;
      size_of[pc.output].second += pc.triangles;
    }
  tbb::parallel_for(size_t(0), out.size(), [&](size_t o) {
    OutputPrimitive& op = out[o];
    op.positions_m.resize(size_of[o].first);
    op.uv.resize(size_of[o].first);
    op.indices.resize(3 * size_t(size_of[o].second));
    op.source.resize(size_of[o].second);
    op.chart.resize(size_of[o].second);
  });
  tbb::parallel_for(tbb::blocked_range<size_t>(0, charts.size()), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<uint32_t> written;  // triangles of each piece so far
    for (size_t ci = r.begin(); ci != r.end(); ++ci) {
      const Chart& c = charts[ci];
      const std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
      const double inv = 1.0 / (double(atlas_sizes[c.atlas]) * double(kSubpixel));
      written.assign(pieces[ci].size(), 0);
      // Inside a chart a source vertex has one chart position, so vertices the
      // source shares stay shared; across charts (seams) they are duplicated.
      for_each_corner(ci, [&](size_t t, size_t k, uint32_t n, bool added, int q, const Primitive& pr, uint32_t v) {
        const Piece& pc = pieces[ci][k];
        OutputPrimitive& op = out[pc.output];
        const uint32_t vertex = pc.first_vertex + n;
        if (added) {
          op.positions_m[vertex] = pr.positions_m[v];
          op.uv[vertex] = glm::vec2(float(double(fixed[t].x[q] + int64_t(c.x) * kSubpixel) * inv),
                                    float(double(fixed[t].y[q] + int64_t(c.y) * kSubpixel) * inv));
        }
        const size_t tri = size_t(pc.first_triangle) + written[k];
        // The back side is seen from the other direction: reverse the winding.
        op.indices[3 * tri + (c.side == 0 || q == 0 ? q : 3 - q)] = vertex;
        if (q == 2) {
          op.source[tri] = surface.triangles[c.triangles[t]];
          op.chart[tri] = uint32_t(ci);
          ++written[k];
        }
      });
    }
  });
  return out;
}

namespace {

// bake_scene; `release` is the scene's textures when they are freed as their
// charts are baked (bake_scene_freeing_textures), else nullptr.
StatusOr<BakedScene> bake(const Scene& scene, std::vector<Texture>* release, const ExportSettings& settings,
                          const AtlasSink& sink) {
  LUMITEX_RETURN_IF_ERROR(validate_scene(scene));
  std::unique_ptr<tbb::global_control> limit;
  if (settings.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, settings.threads);
  auto progress = [&](const std::string& stage, double f) { if (settings.progress) settings.progress(stage, f); };

  BakedScene out;
  Report& rep = out.report;
  rep.input = scene.source;
  rep.warnings = scene.warnings;
  rep.input_primitives = scene.primitives.size();
  rep.input_triangles = scene.triangle_count();
  for (const Primitive& p : scene.primitives)
    rep.primitives_with_noise += !p.illuminance_front_sigma_lux.empty() || !p.illuminance_back_sigma_lux.empty();
  StageClock clock(rep);

  // 1. What the scene looks like: statistics for the display mapping, computed
  //    once, before anything depends on texel densities.
  progress("statistics", 0.0);
  out.surface = collect_surface(scene);
  const Surface& surface = out.surface;
  rep.degenerate_in_space = surface.degenerate.size();
  if (surface.triangles.empty()) return Status::error(scene.source + ": the scene has no triangle with area");
  out.stats = compute_scene_stats(scene, surface, settings.stats_samples, settings.density.max_texels_per_metre);
  clock.lap("statistics");

  // 2. The display mapping. The density rule measures detail in display units, so
  //    it must be known before charts get their sizes.
  out.false_color = settings.false_color;
  DisplayMapping& mapping = out.mapping;
  mapping.tone = make_tone_mapper(settings.tone, out.stats);
  mapping.false_color = settings.false_color != FalseColorQuantity::None;
  mapping.chart_colors = settings.chart_colors;
  if (mapping.false_color)
    mapping.table = settings.false_color_table.empty() ? default_false_color_table(out.stats, settings.false_color)
                                                       : settings.false_color_table;
  const bool illum = settings.false_color == FalseColorQuantity::Illuminance;
  DisplayScalar display;
  if (mapping.false_color) {
    // Detail in false colour is where bands change: position on the table's log scale.
    double lo = std::max(mapping.table.lower.size() > 1 ? mapping.table.lower[1] : 1e-3, 1e-12);
    double hi = std::max(mapping.table.lower.back(), lo * 10);
    double span = std::log10(hi / lo) * double(mapping.table.lower.size()) / std::max<size_t>(1, mapping.table.lower.size() - 1);
    display = [lo, span](double y) { return std::log10(std::max(y, lo * 1e-3) / lo) / span; };
  } else {
    const ToneMapper tone = mapping.tone;
    display = [tone](double y) { return double(SrgbEncoder::srgb_from_linear(float(std::min(1.0, tone.map_y(y))))); };
  }

  // 3. Charts.
  progress("charts", 0.0);
  ChartStats cstats;
  std::vector<Chart> charts = build_charts(scene, surface, settings.charts, &cstats);
  rep.charts_from_uv1 = cstats.from_uv1;
  rep.charts_generated = cstats.generated;
  rep.charts_back = cstats.back;
  rep.chart_overlap_splits = cstats.overlap_splits;
  clock.lap("charts");

  // 4. Texel densities (may split charts too large for an atlas).
  progress("density", 0.0);
  DensitySettings ds = settings.density;
  ds.atlas_size = settings.pack.atlas_size;
  ds.rect_overhead = max_rect_overhead(settings.pack);
  DensityStats dstats;
  choose_densities(scene, surface, ds, illum, display, charts, &dstats);
  rep.charts = charts.size();
  rep.charts_split_to_fit = dstats.split_to_fit;
  rep.charts_split_for_detail = dstats.split_for_detail;
  rep.charts_collapsed = dstats.collapsed;
  rep.clamped_to_maximum = dstats.clamped_to_maximum;
  rep.clamped_to_atlas = dstats.clamped_to_atlas;
  {
    std::vector<double> chosen, wanted;
    for (const Chart& c : charts) { chosen.push_back(c.texels_per_metre); wanted.push_back(c.wanted_texels_per_metre); }
    rep.density = summarize(chosen);
    rep.wanted_density = summarize(wanted);
  }
  if (dstats.clamped_to_maximum)
  {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%zu chart(s) wanted more than --max-texels-per-metre %g (up to %.0f texels/m); their density was clamped",
                  size_t(dstats.clamped_to_maximum), ds.max_texels_per_metre, rep.wanted_density.max);
    rep.warnings.push_back(buf);
  }
  if (dstats.clamped_to_atlas)
    rep.warnings.push_back(std::to_string(dstats.clamped_to_atlas) + " single triangle(s) larger than an atlas at the wanted density; lowered to fit");
  clock.lap("density");

  // 5. Packing.
  progress("packing", 0.0);
  PackResult pack = pack_charts(charts, settings.pack);
  out.atlas_sizes = pack.atlas_sizes;
  rep.atlas_sizes = pack.atlas_sizes;
  rep.atlas_utilisation = pack.utilisation;
  rep.utilisation = pack.total_utilisation;
  rep.charts_by_mip_level = pack.charts_by_mip_level;
  clock.lap("packing");

  // 6. Bake, map, fill gutters and hand each atlas to the sink as soon as it is
  //    done. Atlases in parallel, and the charts of an atlas in parallel; each
  //    chart writes only its own rectangle, so the bytes do not depend on threads.
  const size_t n_atlases = pack.atlas_sizes.size();
  std::vector<std::vector<uint32_t>> by_atlas(n_atlases);
  for (uint32_t i = 0; i < charts.size(); ++i) by_atlas[charts[i].atlas].push_back(i);
  std::atomic<uint64_t> owned{0}, edge{0}, degenerate_uv{0}, overlapping{0}, clipped{0};
  std::atomic<size_t> atlases_done{0};
  std::mutex error_mutex;
  Status first_error;
  const BakeQuantity quantity = illum ? BakeQuantity::Illuminance : BakeQuantity::Luminance;
  progress("bake", 0.0);
  // Each thread's chart buffers, reused chart after chart: a fresh pair per
  // chart cost an allocation, its page faults and a clear of 12 bytes a texel.
  // Charts above kKeptChartTexels give theirs back (after their counts are
  // added), so the threads hold at most 3.4 MB each.
  tbb::enumerable_thread_specific<ChartTexels> scratch;
  TextureRelease textures_left(scene, surface, charts, release);
  tbb::parallel_for(size_t(0), n_atlases, [&](size_t a) {
    {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error.ok()) return;
    }
    const int size = pack.atlas_sizes[a];
    std::vector<uint8_t> rgb(size_t(size) * size * 3, 0);
    std::vector<uint8_t> baked;
    if (settings.keep_coverage) baked.assign(size_t(size) * size, 0);
    tbb::parallel_for(size_t(0), by_atlas[a].size(), [&](size_t k) {
      const Chart& c = charts[by_atlas[a][k]];
      ChartTexels& tx = scratch.local();  // one per thread: a chart's task never waits, so never nests another
      bake_chart_values(scene, surface, c, quantity, &tx);
      textures_left.chart_baked(by_atlas[a][k]);
      if (!baked.empty())  // each chart writes only its own rectangle
        for (int y = 0; y < tx.height; ++y)
          for (int x = 0; x < tx.width; ++x)
            if (tx.state[size_t(y) * tx.width + x] != kEmpty) baked[size_t(c.y + y) * size + size_t(c.x + x)] = 1;
      clipped += map_chart_to_atlas(tx, c, mapping, rgb.data(), size);
      owned += tx.owned;
      edge += tx.edge;
      degenerate_uv += tx.degenerate_uv;
      overlapping += tx.overlapping;
      give_back_if_large(tx);  // a rare large chart's buffers go back
    });
    AtlasImage img;
    img.index = int(a);
    img.size = size;
    img.rgb = rgb.data();
    img.baked = baked.empty() ? nullptr : baked.data();
    Status st = sink ? sink(img) : Status();
    if (!st.ok()) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (first_error.ok()) first_error = st;
    }
    progress("bake", double(++atlases_done) / double(n_atlases));
  });
  if (!first_error.ok()) return first_error;
  rep.texels_owned = owned;
  rep.texels_edge = edge;
  rep.degenerate_in_uv = degenerate_uv;
  rep.texels_overlapping = overlapping;
  rep.clipped_share = rep.texels_baked() ? double(clipped) / double(rep.texels_baked()) : 0.0;
  if (overlapping)
    rep.warnings.push_back(std::to_string(uint64_t(overlapping)) +
                           " texel centre(s) claimed by two triangles of one chart (overlapping TEXCOORD_1?); the first kept");
  clock.lap("bake");

  // 7. Output meshes with atlas texture coordinates.
  progress("meshes", 0.0);
  out.primitives = build_output_primitives(scene, surface, charts, out.atlas_sizes);
  clock.lap("meshes");

  // 8. Simplification: the texels are baked, so fewer triangles can show them.
  if (settings.simplify.enabled) {
    progress("simplify", 0.0);
    out.simplified = simplify_meshes(out.primitives, charts, out.atlas_sizes, settings.simplify, &rep.simplify);
    out.is_simplified = rep.simplified = true;
    clock.lap("simplify");
  }
  for (const OutputPrimitive& p : out.output_meshes()) {
    rep.output_triangles += p.indices.size() / 3;
    rep.output_vertices += p.positions_m.size();
  }
  out.charts = std::move(charts);
  return out;
}

}  // namespace

StatusOr<BakedScene> bake_scene(const Scene& scene, const ExportSettings& settings, const AtlasSink& sink) {
  return bake(scene, nullptr, settings, sink);
}

StatusOr<BakedScene> bake_scene_freeing_textures(Scene& scene, const ExportSettings& settings, const AtlasSink& sink) {
  return bake(scene, &scene.textures, settings, sink);
}

}  // namespace lumitex
