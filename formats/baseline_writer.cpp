#include "formats/baseline_writer.h"

#include <map>

#include "formats/glb_builder.h"
#include "formats/gltf_writer.h"
#include "formats/image_io.h"
#include "formats/writer_common.h"

namespace lumitex {

using nlohmann::ordered_json;

Status write_vertex_color_baseline(const Scene& scene, const BakedScene& baked, const std::string& path, BaselineStats* stats) {
  GltfBuilder g;
  g.use_extension("KHR_materials_unlit", false);
  const OutputFrame frame = output_frame(baked);
  const ToneMapper& tm = baked.mapping.tone;
  BaselineStats st;
  // The ordinary textures, re-encoded as sRGB PNG, with their wrap modes.
  std::map<int, int> texture_index;
  auto wrap = [](Wrap w) { return w == Wrap::ClampToEdge ? 33071 : w == Wrap::MirroredRepeat ? 33648 : 10497; };
  auto texture = [&](int t) -> StatusOr<int> {
    auto it = texture_index.find(t);
    if (it != texture_index.end()) return it->second;
    const TextureLevel& lv = scene.textures[t].levels[0];
    std::vector<uint8_t> rgb(size_t(lv.width) * lv.height * 3);
    for (size_t i = 0; i < lv.texels.size(); ++i)
      for (int c = 0; c < 3; ++c)
        rgb[3 * i + c] = uint8_t(std::lround(255.0f * SrgbEncoder::srgb_from_linear(lv.texels[i][c])));
    StatusOr<std::vector<uint8_t>> png = encode_png_rgb(lv.width, lv.height, rgb.data());
    if (!png.ok()) return png.status();
    int view = g.add_view(png.value().data(), png.value().size());
    int img = g.add("images", {{"bufferView", view}, {"mimeType", "image/png"}, {"name", scene.textures[t].name}});
    int smp = g.add("samplers", {{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", wrap(scene.textures[t].wrap_s)},
                                 {"wrapT", wrap(scene.textures[t].wrap_t)}});
    int tex = g.add("textures", {{"source", img}, {"sampler", smp}});
    texture_index[t] = tex;
    return tex;
  };
  std::map<int, int> material_index;  // by base-colour texture (-1: none)
  auto material = [&](int t) -> StatusOr<int> {
    auto it = material_index.find(t);
    if (it != material_index.end()) return it->second;
    ordered_json pbr = {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}};
    if (t >= 0) {
      StatusOr<int> tex = texture(t);
      if (!tex.ok()) return tex.status();
      pbr["baseColorTexture"] = {{"index", tex.value()}};
    }
    int m = g.add("materials", {{"name", t >= 0 ? "textured x vertex colour" : "vertex colour"}, {"pbrMetallicRoughness", pbr},
                                {"extensions", {{"KHR_materials_unlit", ordered_json::object()}}}});
    material_index[t] = m;
    return m;
  };

  std::map<int, ordered_json> prims_by_node;
  for (const Primitive& p : scene.primitives) {
    const Material& m = scene.materials[p.material];
    const float kd = m.kd_from_ktd ? 1.0f - m.ktd : m.kd;
    StatusOr<int> mat = material(m.color_texture);
    if (!mat.ok()) return mat.status();
    for (int side = 0; side < (m.double_sided ? 2 : 1); ++side) {
      std::vector<float> pos, uv, col;
      for (size_t v = 0; v < p.positions_m.size(); ++v) {
        glm::dvec3 q = p.positions_m[v] - frame.origin;
        pos.insert(pos.end(), {float(q.x), float(q.y), float(q.z)});
        if (m.color_texture >= 0) uv.insert(uv.end(), {p.uv0[v].x, p.uv0[v].y});
        // The vertex's luminance without the texture, tone-mapped and clipped:
        // the viewer multiplies the texture into it.
        glm::vec3 seen = side ? p.illuminance_back_lux[v] : p.illuminance_front_lux[v];
        glm::vec3 through = side ? p.illuminance_front_lux[v] : p.illuminance_back_lux[v];
        glm::vec3 L = m.color * (kd * seen + m.ktd * through) * float(1.0 / M_PI) + m.self_lum_nits;
        glm::vec3 d = glm::clamp(tm.map(L), glm::vec3(0.0f), glm::vec3(1.0f));
        col.insert(col.end(), {d.r, d.g, d.b});
      }
      std::vector<uint32_t> idx = p.indices;
      if (side)
        for (size_t t = 0; t + 2 < idx.size(); t += 3) std::swap(idx[t + 1], idx[t + 2]);
      ordered_json attrs = {{"POSITION", g.add_floats(pos, 3, true)}, {"COLOR_0", g.add_floats(col, 3, false)}};
      if (!uv.empty()) attrs["TEXCOORD_0"] = g.add_floats(uv, 2, false);
      prims_by_node[p.node].push_back({{"attributes", attrs}, {"indices", g.add_indices(idx)}, {"material", mat.value()}, {"mode", 4}});
      st.triangles += idx.size() / 3;
      st.vertices += p.positions_m.size();
    }
  }
  append_scene(scene, frame, prims_by_node, "lumitex vertex-colour baseline", g);
  if (stats) *stats = st;
  return g.write_glb(path);
}

}  // namespace lumitex
