#include "exporter/texture_release.h"

#include <algorithm>

#include <tbb/parallel_for.h>

namespace lumitex {

TextureRelease::TextureRelease(const Scene& scene, const Surface& surface, const std::vector<Chart>& charts,
                               std::vector<Texture>* textures)
    : textures_(textures) {
  if (!textures_ || textures_->empty()) return;
  // The textures each chart's materials sample (colour, ktd, SelfLum), once each.
  std::vector<std::vector<int>> per_chart(charts.size());
  tbb::parallel_for(size_t(0), charts.size(), [&](size_t c) {
    std::vector<int>& ids = per_chart[c];
    uint32_t last_prim = UINT32_MAX;
    for (uint32_t t : charts[c].triangles) {
      const uint32_t prim = surface.triangles[t].prim;
      if (prim == last_prim) continue;
      last_prim = prim;
      const Material& m = scene.materials[scene.primitives[prim].material];
      for (int id : {m.color_texture, m.ktd_texture, m.self_lum_texture})
        if (id >= 0 && std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    }
  });
  const size_t n = textures_->size();
  left_ = std::make_unique<std::atomic<uint32_t>[]>(n);
  for (size_t t = 0; t < n; ++t) left_[t].store(0, std::memory_order_relaxed);
  first_.resize(charts.size() + 1, 0);
  for (size_t c = 0; c < charts.size(); ++c) {
    first_[c + 1] = first_[c] + uint32_t(per_chart[c].size());
    for (int id : per_chart[c]) {
      ids_.push_back(id);
      left_[id].fetch_add(1, std::memory_order_relaxed);
    }
  }
  for (size_t t = 0; t < n; ++t)
    if (left_[t].load(std::memory_order_relaxed) == 0) free_texture(int(t));
}

void TextureRelease::chart_baked(uint32_t chart) {
  if (!left_) return;
  // The release order makes this chart's reads of the texture happen before the
  // free by whichever thread bakes its last chart.
  for (uint32_t i = first_[chart]; i < first_[chart + 1]; ++i)
    if (left_[ids_[i]].fetch_sub(1, std::memory_order_acq_rel) == 1) free_texture(ids_[i]);
}

void TextureRelease::free_texture(int t) {
  Texture& tex = (*textures_)[t];
  if (tex.levels.empty()) return;
  // width() and height() stay the source image's.
  if (tex.source_width == 0) {
    tex.source_width = tex.levels[0].width;
    tex.source_height = tex.levels[0].height;
  }
  std::vector<TextureLevel>().swap(tex.levels);
}

}  // namespace lumitex
