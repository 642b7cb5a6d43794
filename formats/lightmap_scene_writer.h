// The input's surfaces laid out on lumitex's atlases, for baking the same atlases
// in another tool (`--lightmap-scene`; scripts/blender/bake_peer.py bakes it
// with Cycles). A self-contained .glb: one primitive per output primitive and
// input material, per corner (not indexed) POSITION, TEXCOORD_0 (the input's
// uv where the material has textures, else zero), TEXCOORD_1 (the atlas uv, as the glTF
// output writes it), _ILLUMINANCE_SEEN (lux on the side shown) and
// _ILLUMINANCE_THROUGH (lux on the other side, which diffuse transmission
// brings through). Each primitive's extras name its atlas and side; each
// material's extras carry the paper's parameters (kd, ktd, SelfLum and which
// texture multiplies each), so L = color*(kd*E_seen + ktd*E_through)/pi +
// SelfLum can be rebuilt exactly; textures are embedded as 8-bit PNG (sRGB
// colour, linear alpha). The asset's extras give the atlas sizes and gutter.
#pragma once
#include <string>

#include "exporter/pipeline.h"
#include "exporter/status.h"

namespace lumitex {

Status write_lightmap_scene(const Scene& scene, const BakedScene& baked, int gutter, const std::string& path);

}  // namespace lumitex
