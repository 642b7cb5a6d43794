#include "formats/lightmap_scene_writer.h"

#include <cmath>
#include <map>

#include "formats/glb_builder.h"
#include "formats/gltf_writer.h"
#include "formats/image_io.h"
#include "formats/writer_common.h"

namespace lumitex {

using nlohmann::ordered_json;

namespace {

int gl_wrap(Wrap w) { return w == Wrap::ClampToEdge ? 33071 : w == Wrap::MirroredRepeat ? 33648 : 10497; }

// The texture's full-resolution level as 8-bit PNG: colour through the sRGB
// curve, alpha (which the ktd texture carries) linear and kept only if used.
StatusOr<std::vector<uint8_t>> texture_png(const Texture& t, bool alpha) {
  const TextureLevel& lv = t.levels[0];
  const int nc = alpha ? 4 : 3;
  std::vector<uint8_t> px(lv.texels.size() * nc);
  for (size_t i = 0; i < lv.texels.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      px[nc * i + c] = uint8_t(std::lround(255.0f * SrgbEncoder::srgb_from_linear(std::clamp(lv.texels[i][c], 0.0f, 1.0f))));
    if (alpha) px[nc * i + 3] = uint8_t(std::lround(255.0f * std::clamp(lv.texels[i].a, 0.0f, 1.0f)));
  }
  return encode_png(lv.width, lv.height, nc, px.data());
}

}  // namespace

Status write_lightmap_scene(const Scene& scene, const BakedScene& baked, int gutter, const std::string& path) {
  GltfBuilder g;
  const OutputFrame frame = output_frame(baked);

  // Textures, once each; RGBA where some material reads its alpha as ktd.
  std::vector<bool> alpha_used(scene.textures.size(), false);
  for (const Material& m : scene.materials)
    if (m.ktd_texture >= 0) alpha_used[m.ktd_texture] = true;
  std::map<int, int> texture_index;
  auto texture = [&](int t) -> StatusOr<int> {
    auto it = texture_index.find(t);
    if (it != texture_index.end()) return it->second;
    StatusOr<std::vector<uint8_t>> png = texture_png(scene.textures[t], alpha_used[t]);
    if (!png.ok()) return png.status();
    int view = g.add_view(png.value().data(), png.value().size());
    int img = g.add("images", {{"bufferView", view}, {"mimeType", "image/png"}, {"name", scene.textures[t].name}});
    int smp = g.add("samplers", {{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", gl_wrap(scene.textures[t].wrap_s)},
                                 {"wrapT", gl_wrap(scene.textures[t].wrap_t)}});
    return texture_index[t] = g.add("textures", {{"source", img}, {"sampler", smp}});
  };
  std::map<int, int> material_index;
  auto material = [&](int mi) -> StatusOr<int> {
    auto it = material_index.find(mi);
    if (it != material_index.end()) return it->second;
    const Material& m = scene.materials[mi];
    ordered_json pbr = {{"baseColorFactor", {m.color.r, m.color.g, m.color.b, 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}};
    ordered_json params = {{"kd", m.kd}, {"ktd", m.ktd}, {"kd_from_ktd", m.kd_from_ktd},
                           {"self_luminance_nits", {m.self_lum_nits.r, m.self_lum_nits.g, m.self_lum_nits.b}}};
    const std::pair<const char*, int> slots[3] = {
        {"color_texture", m.color_texture}, {"ktd_texture", m.ktd_texture}, {"self_luminance_texture", m.self_lum_texture}};
    for (const auto& [key, t] : slots) {
      if (t < 0) { params[key] = nullptr; continue; }
      StatusOr<int> tex = texture(t);
      if (!tex.ok()) return tex.status();
      params[key] = tex.value();
      if (t == m.color_texture) pbr["baseColorTexture"] = {{"index", tex.value()}};
    }
    return material_index[mi] = g.add("materials", {{"name", m.name}, {"pbrMetallicRoughness", pbr},
                                                    {"extras", {{"lumitex", params}}}});
  };

  std::map<int, ordered_json> prims_by_node;
  for (const OutputPrimitive& op : baked.primitives) {
    // This output primitive's triangles, by input material, in their order.
    std::map<int, std::vector<size_t>> by_material;
    for (size_t t = 0; t < op.source.size(); ++t) by_material[scene.primitives[op.source[t].prim].material].push_back(t);
    for (const auto& [mi, tris] : by_material) {
      const Material& m = scene.materials[mi];
      StatusOr<int> mat = material(mi);
      if (!mat.ok()) return mat.status();
      std::vector<float> pos, uv0, uv1, seen, through;
      for (size_t t : tris) {
        const Primitive& p = scene.primitives[op.source[t].prim];
        for (int k = 0; k < 3; ++k) {
          const uint32_t o = op.indices[3 * t + k];
          // The output's corners keep the input's order on the front and are
          // reversed on the back; the input vertex is the one at the same place.
          const int ik = op.side ? (k == 0 ? 0 : 3 - k) : k;
          const uint32_t v = p.indices[3 * op.source[t].index + ik];
          const glm::dvec3 q = op.positions_m[o] - frame.origin;
          pos.insert(pos.end(), {float(q.x), float(q.y), float(q.z)});
          uv1.insert(uv1.end(), {op.uv[o].x, op.uv[o].y});
          // TEXCOORD_0 always (glTF's sets are numbered without gaps); zero where unused.
          const glm::vec2 u = m.textured() && !p.uv0.empty() ? p.uv0[v] : glm::vec2(0.0f);
          uv0.insert(uv0.end(), {u.x, u.y});
          const glm::vec3& s = op.side ? p.illuminance_back_lux[v] : p.illuminance_front_lux[v];
          const glm::vec3& b = op.side ? p.illuminance_front_lux[v] : p.illuminance_back_lux[v];
          seen.insert(seen.end(), {s.r, s.g, s.b});
          through.insert(through.end(), {b.r, b.g, b.b});
        }
      }
      ordered_json attrs = {{"POSITION", g.add_floats(pos, 3, true)}};
      attrs["TEXCOORD_0"] = g.add_floats(uv0, 2, false);
      attrs["TEXCOORD_1"] = g.add_floats(uv1, 2, false);
      attrs["_ILLUMINANCE_SEEN"] = g.add_floats(seen, 3, false);
      attrs["_ILLUMINANCE_THROUGH"] = g.add_floats(through, 3, false);
      prims_by_node[op.node].push_back({{"attributes", attrs}, {"material", mat.value()}, {"mode", 4},
                                        {"extras", {{"lumitex", {{"atlas", op.atlas}, {"side", op.side ? "back" : "front"}}}}}});
    }
  }
  append_scene(scene, frame, prims_by_node, "lumitex lightmap scene", g);
  g.json()["asset"]["extras"] = {{"lumitex_lightmap_scene", {{"input", scene.source}, {"atlas_sizes", baked.atlas_sizes},
                                                              {"gutter_texels", gutter}, {"lightmap_texcoord", 1},
                                                              {"units", "metres, lux, nits"}}}};
  return g.write_glb(path);
}

}  // namespace lumitex
