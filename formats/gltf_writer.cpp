#include "formats/gltf_writer.h"

#include "formats/uri.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <glm/gtc/quaternion.hpp>
#include <tbb/parallel_for.h>

#include "formats/draco_codec.h"
#include "formats/glb_builder.h"

namespace lumitex {

using nlohmann::ordered_json;

void append_cameras(const Scene& scene, const OutputFrame& frame, GltfBuilder& g, nlohmann::ordered_json& roots) {
  for (const Camera& c : scene.cameras) {
    ordered_json cam = {{"name", c.name}};
    if (c.perspective) {
      ordered_json p = {{"yfov", c.yfov_rad}, {"znear", c.znear > 0 ? c.znear : 0.01}};
      if (c.aspect > 0) p["aspectRatio"] = c.aspect;
      // Always a finite far plane: the input's, or one past the whole scene.
      // (view3dscene 4.2 draws nothing with glTF's infinite projection.)
      double far = c.zfar;
      if (!(far > p["znear"].get<double>()))
        far = std::max(2.0 * (glm::length(glm::dvec3(c.world[3]) - frame.origin) + frame.extent_m), 1000.0 * p["znear"].get<double>());
      p["zfar"] = far;
      cam["type"] = "perspective";
      cam["perspective"] = p;
    } else {
      cam["type"] = "orthographic";
      cam["orthographic"] = {{"xmag", c.xmag}, {"ymag", c.ymag}, {"znear", std::max(0.0, c.znear)},
                             {"zfar", c.zfar > c.znear ? c.zfar : c.znear + 1000.0}};
    }
    int ci = g.add("cameras", cam);
    glm::dvec3 t;
    glm::dquat r;
    camera_pose(c, &t, &r);
    roots.push_back(g.add("nodes", {{"name", c.name}, {"camera", ci}, {"translation", {t.x, t.y, t.z}},
                                    {"rotation", {r.x, r.y, r.z, r.w}}}));
  }
}

void append_scene(const Scene& scene, const OutputFrame& frame, const std::map<int, nlohmann::ordered_json>& prims_by_node,
                  const std::string& name, GltfBuilder& g) {
  ordered_json roots = ordered_json::array();
  for (const auto& kv : prims_by_node) {
    int mesh = g.add("meshes", {{"name", scene.nodes[kv.first].name}, {"primitives", kv.second}});
    roots.push_back(g.add("nodes", {{"name", scene.nodes[kv.first].name}, {"mesh", mesh},
                                    {"translation", {frame.origin.x, frame.origin.y, frame.origin.z}}}));
  }
  append_cameras(scene, frame, g, roots);
  g.json()["scene"] = 0;
  g.json()["scenes"] = ordered_json::array({{{"name", name}, {"nodes", roots}}});
}

Status write_gltf_output(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                         const std::string& path, const std::string& bin_path, const std::string& bin_name,
                         const GltfWriteOptions& opt, GltfWriteStats* stats) {
  GltfBuilder g;
  const OutputFrame frame = output_frame(baked);
  double pos_tol = position_tolerance_m(frame);
  // Draco's texture coordinates to 1/32 texel: at the writers' common 1/8 texel
  // the steep rims of a spot moved enough to cost spot_room a p99 of 2.2 levels
  // (1.5 at 1/32, 1.44 unquantised) for 0.1 % of the file's bytes.
  const double uv_tol = uv_tolerance(baked) / 4.0;
  int max_atlas = 1;
  for (int s : baked.atlas_sizes) max_atlas = std::max(max_atlas, s);
  GltfWriteStats st;
  st.position_tolerance_m = pos_tol;
  st.uv_tolerance_texels = uv_tol * max_atlas;

  // Textures: one image, texture and unlit material per atlas.
  g.use_extension("KHR_materials_unlit", false);
  int sampler = g.add("samplers", {{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}});
  bool webp = false;
  for (size_t a = 0; a < atlases.size(); ++a) {
    ordered_json image;
    if (opt.separate) {
      image["uri"] = uri_encode(atlases[a].name);
    } else {
      // The atlas files are copied into the .glb as it is written, not read here.
      std::error_code ec;
      const uintmax_t bytes = std::filesystem::file_size(atlases[a].path, ec);
      if (ec) return Status::error(atlases[a].path + ": cannot be read back: " + ec.message());
      image["bufferView"] = g.add_file_view(atlases[a].path, size_t(bytes));
      image["mimeType"] = atlases[a].mime;
    }
    image["name"] = atlases[a].name;
    int img = g.add("images", image);
    ordered_json tex = {{"sampler", sampler}};
    if (atlases[a].mime == "image/webp") {
      tex["extensions"] = {{"EXT_texture_webp", {{"source", img}}}};
      webp = true;
    } else {
      tex["source"] = img;
    }
    int t = g.add("textures", tex);
    g.add("materials", {{"name", "atlas_" + std::to_string(a)},
                        {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", t}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}},
                        {"extensions", {{"KHR_materials_unlit", ordered_json::object()}}}});
  }
  if (webp) g.use_extension("EXT_texture_webp", true);

  // One quantisation grid for all primitives: the bounding box of every output
  // position (relative to the frame's origin), and [0,1] for atlas uv.
  glm::vec3 plo(1e30f), phi(-1e30f);
  float ulo = 0.0f, uhi = 1.0f;
  for (const OutputPrimitive& p : baked.output_meshes()) {
    for (const glm::dvec3& q : p.positions_m) {
      glm::vec3 r(q - frame.origin);
      plo = glm::min(plo, r); phi = glm::max(phi, r);
    }
    for (const glm::vec2& u : p.uv) { ulo = std::min({ulo, u.x, u.y}); uhi = std::max({uhi, u.x, u.y}); }
  }
  double pos_range = plo.x <= phi.x ? double(std::max({phi.x - plo.x, phi.y - plo.y, phi.z - plo.z})) : 1.0;
  double uv_range = double(uhi - ulo);
  DracoSettings ds;
  // Draco's error is per axis; the tolerance is a distance, so sqrt(3) tighter.
  ds.position_bits = quantization_bits(pos_range, pos_tol / std::sqrt(3.0));
  ds.uv_bits = quantization_bits(uv_range, uv_tol);
  ds.speed = opt.draco_speed;
  // The grid's cube, a little larger than the box so rounding keeps every value inside.
  ds.position_origin = plo;
  ds.position_range = float(pos_range * (1.0 + 1e-6)) + 1e-30f;
  ds.uv_origin = glm::vec2(ulo);
  ds.uv_range = float(uv_range);
  // Bits given by the user (trade-off sweeps): the check below then allows the
  // quantisation they imply.
  if (opt.position_bits > 0) {
    ds.position_bits = opt.position_bits;
    pos_tol = std::max(pos_tol, std::sqrt(3.0) * pos_range / double(int64_t(1) << opt.position_bits));
  }
  if (opt.uv_bits > 0) ds.uv_bits = opt.uv_bits;
  if (opt.draco) {
    g.use_extension("KHR_draco_mesh_compression", true);
    st.position_bits = ds.position_bits;
    st.uv_bits = ds.uv_bits;
  }

  // Meshes: one per source node, one primitive per (atlas, side).
  std::vector<const OutputPrimitive*> outputs;
  for (const OutputPrimitive& p : baked.output_meshes()) outputs.push_back(&p);
  auto mesh_of = [&](const OutputPrimitive& p) {
    TexturedMesh m;
    m.positions.reserve(p.positions_m.size());
    for (const glm::dvec3& q : p.positions_m) m.positions.emplace_back(q - frame.origin);
    m.uv = p.uv;
    m.indices = p.indices;
    return m;
  };
  // Each primitive encoded and decoded back in parallel (thousands of them at
  // the paper's scale; on one thread the writer took 0.18-0.23 s of the 2 M
  // export, 0.34 s of the paper scene's); the file is then written
  // in their order, and the first failure in that order is the one told. Of
  // the decoded mesh only what the file says of it is kept.
  struct Encoded {
    Status failed;
    DecodeError error;
    std::vector<uint8_t> bytes;
    int position_id = -1, uv_id = -1;
    size_t positions = 0, uvs = 0, indices = 0;
    std::vector<float> lo = std::vector<float>(3, 1e30f), hi = std::vector<float>(3, -1e30f);
  };
  std::vector<Encoded> encoded(opt.draco ? outputs.size() : 0);
  tbb::parallel_for(size_t(0), encoded.size(), [&](size_t i) {
    const TexturedMesh m = mesh_of(*outputs[i]);
    StatusOr<DracoEncoded> enc = draco_encode(m, ds);
    Encoded& e = encoded[i];
    if (!enc.ok()) {
      e.failed = enc.status();
      return;
    }
    const TexturedMesh& d = enc.value().decoded;
    e.error = compare_meshes(m, d, pos_tol);
    for (const glm::vec3& q : d.positions)
      for (int k = 0; k < 3; ++k) { e.lo[k] = std::min(e.lo[k], q[k]); e.hi[k] = std::max(e.hi[k], q[k]); }
    e.positions = d.positions.size();
    e.uvs = d.uv.size();
    e.indices = d.indices.size();
    e.position_id = enc.value().position_id;
    e.uv_id = enc.value().uv_id;
    e.bytes = std::move(enc.take().bytes);
  });
  std::map<int, ordered_json> prims_by_node;
  for (size_t i = 0; i < outputs.size(); ++i) {
    const OutputPrimitive& p = *outputs[i];
    ordered_json prim;
    if (opt.draco) {
      const Encoded& e = encoded[i];
      if (!e.failed.ok()) return Status::error(path + ": " + e.failed.message());
      const DecodeError& err = e.error;
      if (!err.matched)
        return Status::error(path + ": Draco changed the mesh's triangles (decoding did not match" +
                             (err.flipped ? ", " + std::to_string(err.flipped) + " turned over" : std::string()) + ") at " +
                             std::to_string(ds.position_bits) + " position bits" +
                             (opt.position_bits > 0 ? ": give --draco-bits more, or leave them automatic" : "; --no-draco writes plain accessors"));
      st.worst_position_error_m = std::max(st.worst_position_error_m, err.position);
      st.worst_uv_error_texels = std::max(st.worst_uv_error_texels, err.uv * baked.atlas_sizes[p.atlas]);
      int view = g.add_view(e.bytes.data(), e.bytes.size());
      int pa = g.add_empty_accessor(5126, "VEC3", e.positions);
      g.json()["accessors"][pa]["min"] = e.lo;
      g.json()["accessors"][pa]["max"] = e.hi;
      int ta = g.add_empty_accessor(5126, "VEC2", e.uvs);
      int ia = g.add_empty_accessor(5125, "SCALAR", e.indices);
      prim = {{"attributes", {{"POSITION", pa}, {"TEXCOORD_0", ta}}}, {"indices", ia}, {"material", p.atlas}, {"mode", 4},
              {"extensions", {{"KHR_draco_mesh_compression", {{"bufferView", view},
                {"attributes", {{"POSITION", e.position_id}, {"TEXCOORD_0", e.uv_id}}}}}}}};
    } else {
      const TexturedMesh m = mesh_of(p);
      std::vector<float> pos, uv;
      for (const glm::vec3& q : m.positions) pos.insert(pos.end(), {q.x, q.y, q.z});
      for (const glm::vec2& q : m.uv) uv.insert(uv.end(), {q.x, q.y});
      int pa = g.add_floats(pos, 3, true), ta = g.add_floats(uv, 2, false), ia = g.add_indices(m.indices);
      prim = {{"attributes", {{"POSITION", pa}, {"TEXCOORD_0", ta}}}, {"indices", ia}, {"material", p.atlas}, {"mode", 4}};
    }
    st.triangles += p.indices.size() / 3;
    st.vertices += p.positions_m.size();
    prims_by_node[p.node].push_back(prim);
  }
  append_scene(scene, frame, prims_by_node, "lumitex", g);
  g.json()["asset"]["extras"] = {{"lumitex", {{"input", scene.source}, {"tone_mapping", to_string(baked.mapping.tone.op)},
                                              {"false_color", to_string(baked.false_color)}, {"units", "metres"}}}};
  if (stats) *stats = st;
  return opt.separate ? g.write_gltf(path, bin_path, bin_name) : g.write_glb(path);
}

}  // namespace lumitex
