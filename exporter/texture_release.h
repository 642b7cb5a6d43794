// Source textures freed as the bake goes (bake_scene_freeing_textures): each
// texture's levels are freed once the last chart that samples it has been
// baked, so the atlases still to bake and the simplification after them reuse
// that memory instead of faulting in fresh pages (docs/ENGINE.md, "Images").
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "exporter/charts.h"
#include "exporter/scene.h"

namespace lumitex {

class TextureRelease {
public:
  // `textures` is the scene's own vector (nullptr: nothing is freed). A texture
  // no chart samples is freed here.
  TextureRelease(const Scene& scene, const Surface& surface, const std::vector<Chart>& charts,
                 std::vector<Texture>* textures);
  // Chart `chart` is baked: the textures only it still needed are freed. Safe
  // to call from several threads, once per chart.
  void chart_baked(uint32_t chart);

private:
  void free_texture(int t);

  std::vector<Texture>* textures_ = nullptr;
  std::vector<uint32_t> first_;  // chart c's textures: ids_[first_[c]] .. ids_[first_[c + 1] - 1]
  std::vector<int> ids_;
  std::unique_ptr<std::atomic<uint32_t>[]> left_;  // per texture: charts that sample it, not yet baked
};

}  // namespace lumitex
