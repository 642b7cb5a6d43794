#include "formats/vrml_writer.h"

#include "formats/uri.h"

#include "formats/output_dir.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include <glm/gtc/quaternion.hpp>
#include <zlib.h>

namespace lumitex {

namespace {

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

// Appends k / 10^decimals in the shortest fixed notation ("-0" as "0").
void append_scaled(std::string& out, int64_t k, int decimals) {
  if (k < 0) out += '-';
  uint64_t a = k < 0 ? uint64_t(-k) : uint64_t(k);
  uint64_t p = 1;
  for (int i = 0; i < decimals; ++i) p *= 10;
  out += std::to_string(a / p);
  uint64_t frac = a % p;
  if (frac == 0) {
    if (k < 0 && a / p == 0) out.erase(out.size() - 2, 1);  // "-0" -> "0"
    return;
  }
  char digits[24];
  int n = decimals;
  while (frac % 10 == 0) { frac /= 10; --n; }
  for (int i = n - 1; i >= 0; --i) { digits[i] = char('0' + frac % 10); frac /= 10; }
  out += '.';
  out.append(digits, n);
}

int decimals_for(double quantum) { return std::clamp(int(std::ceil(-std::log10(quantum))), 0, 12); }

}  // namespace

std::string vrml_text(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                      VrmlWriteStats* stats) {
  const OutputFrame frame = output_frame(baked);
  VrmlWriteStats st;
  // Decimal places from the tolerances: positions to extent / 2^17, texture
  // coordinates to 1/8 texel of the largest atlas; a further digit keeps the
  // rounding itself well inside them.
  st.position_decimals = decimals_for(position_tolerance_m(frame)) + 1;
  st.uv_decimals = decimals_for(uv_tolerance(baked)) + 1;
  std::ostringstream o;
  const ToneMapper& t = baked.mapping.tone;
  o << "#VRML V2.0 utf8\n# written by lumitex 0.1.0\n\n";
  o << "WorldInfo {\n  title " << quoted(scene.source) << "\n  info [\n";
  o << "    " << quoted("generator: lumitex 0.1.0") << "\n";
  o << "    " << quoted("input: " + scene.source) << "\n";
  std::ostringstream tm;
  if (baked.mapping.false_color) {
    tm << "false colour of " << to_string(baked.false_color) << " (" << (baked.false_color == FalseColorQuantity::Illuminance ? "lux" : "nits")
       << "), " << baked.mapping.table.lower.size() << " bands";
  } else {
    tm << "tone mapping: " << to_string(t.op) << ", log-average " << t.log_average_nits << " nits";
    if (t.op == ToneOperator::Reinhard) tm << ", key " << t.key << ", white " << t.white_nits << " nits";
    if (t.op == ToneOperator::Ward) tm << ", display " << t.display_max_nits << " nits, scale factor " << t.ward_sf;
    if (t.op == ToneOperator::Linear || t.op == ToneOperator::Aces) tm << ", exposure " << t.scale << " per nit";
  }
  o << "    " << quoted(tm.str()) << "\n";
  o << "    " << quoted("textures hold display values (sRGB); no lighting: show them as they are") << "\n";
  o << "    " << quoted("units: metres") << "\n  ]\n}\n\n";
  o << "NavigationInfo { headlight FALSE type [ \"EXAMINE\" \"ANY\" ] }\n\n";

  // Viewpoints: the scene's cameras, or one that frames the scene.
  bool any_view = false;
  for (const Camera& c : scene.cameras) {
    if (!c.perspective) continue;
    glm::dvec3 p;
    glm::dquat r;
    camera_pose(c, &p, &r);
    double angle = 2.0 * std::acos(std::clamp(r.w, -1.0, 1.0));
    glm::dvec3 axis(r.x, r.y, r.z);
    double len = glm::length(axis);
    axis = len > 1e-12 ? axis / len : glm::dvec3(0, 0, 1);
    if (len <= 1e-12) angle = 0;
    // VRML's fieldOfView is the smaller of the two angles: glTF's yfov when the
    // view is wider than high.
    double fov = c.yfov_rad;
    if (c.aspect > 0 && c.aspect < 1) fov = 2.0 * std::atan(std::tan(c.yfov_rad / 2) * c.aspect);
    o << "Viewpoint {\n  description " << quoted(c.name) << "\n  position " << format_fixed(p.x, 6) << " "
      << format_fixed(p.y, 6) << " " << format_fixed(p.z, 6) << "\n  orientation " << format_fixed(axis.x, 6) << " "
      << format_fixed(axis.y, 6) << " " << format_fixed(axis.z, 6) << " " << format_fixed(angle, 6)
      << "\n  fieldOfView " << format_fixed(fov, 6) << "\n}\n\n";
    any_view = true;
  }
  if (!any_view) {
    double fov = 0.785398;
    double dist = 0.5 * frame.extent_m * 1.2 / std::tan(fov / 2) + 0.5 * frame.extent_m;
    glm::dvec3 p = frame.origin + glm::dvec3(0, 0, dist);
    o << "Viewpoint {\n  description \"overview\"\n  position " << format_fixed(p.x, 6) << " " << format_fixed(p.y, 6) << " "
      << format_fixed(p.z, 6) << "\n  fieldOfView " << format_fixed(fov, 6) << "\n}\n\n";
  }

  // Geometry relative to the frame's origin, one Shape per (atlas, side).
  const int pd = st.position_decimals, ud = st.uv_decimals;
  o << "Transform {\n  translation " << format_fixed(frame.origin.x, pd) << " " << format_fixed(frame.origin.y, pd) << " "
    << format_fixed(frame.origin.z, pd) << "\n  children [\n";
  std::map<std::pair<int, int>, std::vector<const OutputPrimitive*>> groups;
  for (const OutputPrimitive& p : baked.output_meshes()) groups[{p.atlas, p.side}].push_back(&p);
  const double pscale = std::pow(10.0, pd), uscale = std::pow(10.0, ud);
  std::string body;
  for (const auto& kv : groups) {
    const int atlas = kv.first.first, side = kv.first.second;
    // Positions shared across charts (seams) are written once, keyed by their
    // rounded value; texture coordinates per output vertex.
    struct Key {
      int64_t x, y, z;
      bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
      size_t operator()(const Key& k) const { return size_t((k.x * 73856093) ^ (k.y * 19349663) ^ (k.z * 83492791)); }
    };
    std::unordered_map<Key, int, KeyHash> coord_ids;
    std::string coords, texcoords, coord_index, tex_index;
    int n_coords = 0, n_tex = 0;
    for (const OutputPrimitive* p : kv.second) {
      std::vector<int> cid(p->positions_m.size()), tid(p->positions_m.size());
      for (size_t v = 0; v < p->positions_m.size(); ++v) {
        glm::dvec3 q = p->positions_m[v] - frame.origin;
        Key k{std::llround(q.x * pscale), std::llround(q.y * pscale), std::llround(q.z * pscale)};
        auto ins = coord_ids.emplace(k, n_coords);
        if (ins.second) {
          ++n_coords;
          coords += "          ";
          append_scaled(coords, k.x, pd); coords += ' ';
          append_scaled(coords, k.y, pd); coords += ' ';
          append_scaled(coords, k.z, pd); coords += ",\n";
        }
        cid[v] = ins.first->second;
        tid[v] = n_tex++;
        // VRML's t runs up from the image's bottom: t = 1 - v.
        texcoords += "          ";
        append_scaled(texcoords, std::llround(double(p->uv[v].x) * uscale), ud);
        texcoords += ' ';
        append_scaled(texcoords, std::llround((1.0 - double(p->uv[v].y)) * uscale), ud);
        texcoords += ",\n";
      }
      for (size_t i = 0; i < p->indices.size(); i += 3) {
        coord_index += "          ";
        tex_index += "          ";
        for (int c = 0; c < 3; ++c) {
          coord_index += std::to_string(cid[p->indices[i + c]]); coord_index += ' ';
          tex_index += std::to_string(tid[p->indices[i + c]]); tex_index += ' ';
        }
        coord_index += "-1,\n";
        tex_index += "-1,\n";
      }
      st.triangles += p->indices.size() / 3;
    }
    st.coordinates += n_coords;
    st.texture_coordinates += n_tex;
    body += "    # atlas " + std::to_string(atlas) + ", " + (side ? "back" : "front") + " sides\n";
    body += "    Shape {\n      appearance Appearance {\n        texture ImageTexture { url " + quoted(uri_encode(atlases[atlas].name)) +
            " repeatS FALSE repeatT FALSE }\n      }\n";
    body += "      geometry IndexedFaceSet {\n        solid TRUE\n        ccw TRUE\n        coord Coordinate { point [\n";
    body += coords;
    body += "        ] }\n        texCoord TextureCoordinate { point [\n";
    body += texcoords;
    body += "        ] }\n        coordIndex [\n";
    body += coord_index;
    body += "        ]\n        texCoordIndex [\n";
    body += tex_index;
    body += "        ]\n      }\n    }\n";
  }
  o << body;
  o << "  ]\n}\n";
  if (stats) *stats = st;
  return o.str();
}

Status write_vrml_output(const Scene& scene, const BakedScene& baked, const std::vector<AtlasFile>& atlases,
                         const std::string& path, const VrmlWriteOptions& opt, VrmlWriteStats* stats) {
  std::string text = vrml_text(scene, baked, atlases, stats);
  if (!opt.gzip) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    return closed(f, path);
  }
  // gzip with zlib's gz* functions: their header carries no time stamp, so the
  // bytes do not change between runs.
  errno = 0;
  gzFile gz = gzopen(path.c_str(), "wb6");
  if (!gz) return Status::error(path + ": cannot write: " + std::strerror(errno ? errno : EIO));
  errno = 0;
  int n = gzwrite(gz, text.data(), unsigned(text.size()));
  int done = gzclose(gz);
  if (n != int(text.size()) || done != Z_OK)
    return Status::error(path + ": cannot write: " + std::strerror(errno ? errno : EIO));
  return Status();
}

}  // namespace lumitex
