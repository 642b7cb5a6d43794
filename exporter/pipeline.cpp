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
#include <unordered_map>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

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
  // Primitives keyed by (node, atlas, side), in key order.
  std::map<std::tuple<int, int, int>, OutputPrimitive> by_key;
  for (const Chart& c : charts) {
    std::vector<FixedTriangle> fixed = chart_triangles_fixed(c);
    const double inv = 1.0 / (double(atlas_sizes[c.atlas]) * double(kSubpixel));
    // Inside a chart a source vertex has one chart position, so vertices the
    // source shares stay shared; across charts (seams) they are duplicated.
    std::unordered_map<uint64_t, uint32_t> local;
    for (size_t t = 0; t < c.triangles.size(); ++t) {
      const SurfaceTriangle& st = surface.triangles[c.triangles[t]];
      const Primitive& pr = scene.primitives[st.prim];
      OutputPrimitive& op = by_key[{pr.node, c.atlas, c.side}];
      op.node = pr.node;
      op.atlas = c.atlas;
      op.side = c.side;
      uint32_t idx[3];
      for (int k = 0; k < 3; ++k) {
        uint32_t v = pr.indices[3 * st.index + k];
        auto ins = local.emplace((uint64_t(st.prim) << 32) | v, uint32_t(op.positions_m.size()));
        idx[k] = ins.first->second;
        if (!ins.second) continue;
        op.positions_m.push_back(pr.positions_m[v]);
        op.uv.emplace_back(float(double(fixed[t].x[k] + int64_t(c.x) * kSubpixel) * inv),
                           float(double(fixed[t].y[k] + int64_t(c.y) * kSubpixel) * inv));
      }
      // The back side is seen from the other direction: reverse the winding.
      if (c.side == 0) op.indices.insert(op.indices.end(), {idx[0], idx[1], idx[2]});
      else op.indices.insert(op.indices.end(), {idx[0], idx[2], idx[1]});
      op.source.push_back(st);
      op.chart.push_back(uint32_t(&c - charts.data()));
    }
  }
  std::vector<OutputPrimitive> out;
  for (auto& kv : by_key) out.push_back(std::move(kv.second));
  return out;
}

StatusOr<BakedScene> bake_scene(const Scene& scene, const ExportSettings& settings, const AtlasSink& sink) {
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

}  // namespace lumitex
