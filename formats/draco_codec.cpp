#include "formats/draco_codec.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

namespace lumitex {

int quantization_bits(double range, double tolerance) {
  if (!(range > 0) || !(tolerance > 0)) return 8;
  // Error <= range / (2 * (2^bits - 1)).
  double steps = range / (2.0 * tolerance);
  int bits = int(std::ceil(std::log2(steps + 1.0)));
  return std::clamp(bits, 4, 30);
}

StatusOr<DracoEncoded> draco_encode(const TexturedMesh& m, const DracoSettings& st) {
  draco::Mesh mesh;
  const size_t n = m.positions.size();
  mesh.set_num_points(uint32_t(n));
  draco::GeometryAttribute pos, tex;
  pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  tex.Init(draco::GeometryAttribute::TEX_COORD, nullptr, 2, draco::DT_FLOAT32, false, sizeof(float) * 2, 0);
  int pid = mesh.AddAttribute(pos, true, uint32_t(n));
  int tid = mesh.AddAttribute(tex, true, uint32_t(n));
  for (size_t i = 0; i < n; ++i) {
    mesh.attribute(pid)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &m.positions[i][0]);
    mesh.attribute(tid)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &m.uv[i][0]);
  }
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3)
    mesh.AddFace({draco::PointIndex(m.indices[t]), draco::PointIndex(m.indices[t + 1]), draco::PointIndex(m.indices[t + 2])});
  draco::Encoder enc;
  if (st.position_range > 0)
    enc.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, st.position_bits, 3, &st.position_origin[0],
                                         st.position_range);
  else
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, st.position_bits);
  if (st.uv_range > 0)
    enc.SetAttributeExplicitQuantization(draco::GeometryAttribute::TEX_COORD, st.uv_bits, 2, &st.uv_origin[0], st.uv_range);
  else
    enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, st.uv_bits);
  enc.SetSpeedOptions(st.speed, st.speed);
  draco::EncoderBuffer buf;
  draco::Status s = enc.EncodeMeshToBuffer(mesh, &buf);
  if (!s.ok()) return Status::error(std::string("Draco encoding failed: ") + s.error_msg());
  DracoEncoded out;
  out.bytes.assign(buf.data(), buf.data() + buf.size());
  out.position_id = int(mesh.attribute(pid)->unique_id());
  out.uv_id = int(mesh.attribute(tid)->unique_id());
  StatusOr<TexturedMesh> back = draco_decode(out.bytes.data(), out.bytes.size(), out.position_id, out.uv_id);
  if (!back.ok()) return back.status();
  out.decoded = back.take();
  return out;
}

StatusOr<TexturedMesh> draco_decode(const uint8_t* data, size_t size, int position_id, int uv_id) {
  draco::DecoderBuffer buf;
  buf.Init(reinterpret_cast<const char*>(data), size);
  draco::Decoder dec;
  auto res = dec.DecodeMeshFromBuffer(&buf);
  if (!res.ok()) return Status::error(std::string("Draco decoding failed: ") + res.status().error_msg());
  std::unique_ptr<draco::Mesh> mesh = std::move(res).value();
  const draco::PointAttribute* pa = mesh->GetAttributeByUniqueId(position_id);
  const draco::PointAttribute* ta = mesh->GetAttributeByUniqueId(uv_id);
  if (!pa || !ta) return Status::error("Draco data lacks the position or texture-coordinate attribute");
  TexturedMesh m;
  m.positions.resize(mesh->num_points());
  m.uv.resize(mesh->num_points());
  for (draco::PointIndex p(0); p < mesh->num_points(); ++p) {
    pa->GetMappedValue(p, &m.positions[p.value()][0]);
    ta->GetMappedValue(p, &m.uv[p.value()][0]);
  }
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f)
    for (int k = 0; k < 3; ++k) m.indices.push_back(mesh->face(f)[k].value());
  return m;
}

DecodeError compare_meshes(const TexturedMesh& a, const TexturedMesh& b, double tol) {
  DecodeError e;
  const size_t na = a.indices.size() / 3, nb = b.indices.size() / 3;
  if (na != nb) { e.matched = false; return e; }
  // Originals binned by centroid on a grid much coarser than the error.
  const double cell = std::max(tol * 8.0, 1e-9);
  auto key = [&](const glm::dvec3& c) {
    return (uint64_t(int64_t(std::floor(c.x / cell)) & 0x1FFFFF) << 42) | (uint64_t(int64_t(std::floor(c.y / cell)) & 0x1FFFFF) << 21) |
           uint64_t(int64_t(std::floor(c.z / cell)) & 0x1FFFFF);
  };
  auto centroid = [](const TexturedMesh& m, size_t t) {
    return (glm::dvec3(m.positions[m.indices[3 * t]]) + glm::dvec3(m.positions[m.indices[3 * t + 1]]) +
            glm::dvec3(m.positions[m.indices[3 * t + 2]])) / 3.0;
  };
  std::unordered_multimap<uint64_t, uint32_t> grid;
  grid.reserve(na);
  for (size_t t = 0; t < na; ++t) grid.emplace(key(centroid(a, t)), uint32_t(t));
  std::vector<uint8_t> used(na, 0);
  for (size_t t = 0; t < nb; ++t) {
    glm::dvec3 c = centroid(b, t);
    double best = 1e300;
    int64_t found = -1;
    int64_t cx = int64_t(std::floor(c.x / cell)), cy = int64_t(std::floor(c.y / cell)), cz = int64_t(std::floor(c.z / cell));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          glm::dvec3 q((cx + dx + 0.5) * cell, (cy + dy + 0.5) * cell, (cz + dz + 0.5) * cell);
          auto range = grid.equal_range(key(q));
          for (auto it = range.first; it != range.second; ++it) {
            if (used[it->second]) continue;
            // Among triangles with (nearly) the same centroid, the one whose uvs agree.
            double d = glm::length(centroid(a, it->second) - c);
            glm::dvec2 ua(0.0), ub(0.0);
            for (int k = 0; k < 3; ++k) { ua += glm::dvec2(a.uv[a.indices[3 * it->second + k]]); ub += glm::dvec2(b.uv[b.indices[3 * t + k]]); }
            d += glm::length(ua - ub) * 1e3;
            if (d < best) { best = d; found = it->second; }
          }
        }
    if (found < 0) { e.matched = false; continue; }
    used[found] = 1;
    // Corners: each decoded corner against the nearest original corner.
    for (int k = 0; k < 3; ++k) {
      glm::vec3 p = b.positions[b.indices[3 * t + k]];
      double bp = 1e300;
      int bk = 0;
      for (int j = 0; j < 3; ++j) {
        double d = glm::length(glm::dvec3(p) - glm::dvec3(a.positions[a.indices[3 * found + j]]));
        if (d < bp) { bp = d; bk = j; }
      }
      e.position = std::max(e.position, bp);
      glm::vec2 du = glm::abs(b.uv[b.indices[3 * t + k]] - a.uv[a.indices[3 * found + bk]]);
      e.uv = std::max(e.uv, double(std::max(du.x, du.y)));  // per axis: a texel is a square
    }
    // Winding: a single-sided triangle turned over would be culled by a viewer.
    auto normal = [](const TexturedMesh& m, size_t tri) {
      glm::dvec3 p0(m.positions[m.indices[3 * tri]]), p1(m.positions[m.indices[3 * tri + 1]]),
          p2(m.positions[m.indices[3 * tri + 2]]);
      return glm::cross(p1 - p0, p2 - p0);
    };
    if (glm::dot(normal(a, size_t(found)), normal(b, t)) < 0.0) ++e.flipped;
  }
  if (e.flipped) e.matched = false;
  return e;
}

}  // namespace lumitex
