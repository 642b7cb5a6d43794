#include "formats/measure_job.h"

#include "formats/uri.h"

#include "formats/output_dir.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <nlohmann/json.hpp>

#include "formats/image_io.h"
#include "formats/report_json.h"
#include "formats/vrml_reader.h"

namespace lumitex {

namespace fs = std::filesystem;

StatusOr<AnalyticLights> read_lights_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::error(path + ": cannot open");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("lights") || !j["lights"].is_array())
    return Status::error(path + ": not a lights file (an object with a \"lights\" array)");
  AnalyticLights L;
  L.ambient_lux = j.value("ambient_lux", 0.0);
  for (const auto& l : j["lights"]) {
    AnalyticLight a;
    auto vec = [&](const char* key, glm::dvec3* out) -> bool {
      if (!l.contains(key) || !l[key].is_array() || l[key].size() != 3) return false;
      for (int k = 0; k < 3; ++k) {
        if (!l[key][k].is_number()) return false;
        (*out)[k] = l[key][k].get<double>();
      }
      return true;
    };
    if (!vec("position", &a.position) || !l.contains("intensity_cd") || !l["intensity_cd"].is_number())
      return Status::error(path + ": a light needs position [x, y, z] and intensity_cd");
    a.intensity_cd = l["intensity_cd"].get<double>();
    a.spot = l.value("type", "point") == "spot";
    if (a.spot) {
      if (!vec("direction", &a.direction) || !l.contains("inner_deg") || !l.contains("outer_deg"))
        return Status::error(path + ": a spot needs direction, inner_deg and outer_deg");
      a.cos_inner = std::cos(l["inner_deg"].get<double>() * M_PI / 180.0);
      a.cos_outer = std::cos(l["outer_deg"].get<double>() * M_PI / 180.0);
    }
    L.lights.push_back(a);
  }
  return L;
}

namespace {

// What a glTF file shows: each triangle with its texture coordinates, its
// colour factor (baseColorFactor x COLOR_0) and its base colour texture.
StatusOr<ShownScene> shown_from_gltf(const std::string& path, const std::string& name, const ReadOptions& base) {
  ReadOptions opt = base;
  opt.shown_output = true;
  StatusOr<Scene> read = read_gltf(path, opt);
  if (!read.ok()) return read.status();
  Scene& s = read.value();
  ShownScene out;
  out.name = name;
  for (const Primitive& p : s.primitives) {
    const Material& m = s.materials[p.material];
    for (size_t t = 0; t < p.triangle_count(); ++t) {
      ShownTriangle st;
      for (int k = 0; k < 3; ++k) {
        uint32_t v = p.indices[3 * t + k];
        st.p[k] = p.positions_m[v];
        if (!p.uv0.empty()) st.uv[k] = p.uv0[v];
        st.color[k] = m.color * (p.color0.empty() ? glm::vec3(1.0f) : p.color0[v]);
      }
      st.texture = m.color_texture;
      out.triangles.push_back(st);
    }
  }
  out.textures = std::move(s.textures);
  return out;
}

StatusOr<ShownScene> shown_from_vrml(const std::string& path) {
  StatusOr<VrmlFile> read = read_vrml(path);
  if (!read.ok()) return read.status();
  const VrmlFile& f = read.value();
  ShownScene out;
  out.name = "vrml";
  std::map<std::string, int> by_url;
  const std::string dir = fs::path(path).parent_path().string();
  for (const VrmlShape& sh : f.shapes) {
    int tex = -1;
    if (!sh.url.empty()) {
      auto it = by_url.find(sh.url);
      if (it != by_url.end()) {
        tex = it->second;
      } else {
        const std::string file = (fs::path(dir) / uri_decode(sh.url)).string();
        std::ifstream in(file, std::ios::binary);
        if (!in) return Status::error(path + ": texture " + sh.url + " cannot be opened");
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        StatusOr<TextureLevel> level = decode_image(file, bytes, true);
        if (!level.ok()) return level.status();
        Texture t;
        t.name = sh.url;
        t.levels.push_back(std::move(level.value()));
        t.wrap_s = sh.repeat_s ? Wrap::Repeat : Wrap::ClampToEdge;
        t.wrap_t = sh.repeat_t ? Wrap::Repeat : Wrap::ClampToEdge;
        tex = int(out.textures.size());
        out.textures.push_back(std::move(t));
        by_url[sh.url] = tex;
      }
    }
    // Faces are -1-terminated; lumitex writes triangles, larger faces are fanned.
    const bool has_tex_index = !sh.tex_index.empty();
    std::vector<int> face, tface;
    for (size_t i = 0; i <= sh.coord_index.size(); ++i) {
      int k = i < sh.coord_index.size() ? sh.coord_index[i] : -1;
      int tk = has_tex_index && i < sh.tex_index.size() ? sh.tex_index[i] : k;
      if (k >= 0) { face.push_back(k); tface.push_back(tk); continue; }
      for (size_t j = 2; j < face.size(); ++j) {
        ShownTriangle st;
        const size_t c[3] = {0, sh.ccw ? j - 1 : j, sh.ccw ? j : j - 1};
        for (int q = 0; q < 3; ++q) {
          st.p[q] = sh.coords[size_t(face[c[q]])] + f.translation;
          int ti = tface[c[q]];
          if (ti >= 0 && size_t(ti) < sh.texcoords.size())
            st.uv[q] = glm::vec2(float(sh.texcoords[size_t(ti)].x), float(1.0 - sh.texcoords[size_t(ti)].y));
        }
        st.texture = tex;
        out.triangles.push_back(st);
      }
      face.clear();
      tface.clear();
    }
  }
  return out;
}

std::string fmt(double v, int prec = 2) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

nlohmann::ordered_json stats_json(const ErrorStats& s) {
  return {{"points", s.points}, {"mean", s.mean}, {"p99", s.p99}, {"max", s.max},
          {"ciede2000_mean", s.de_mean}, {"ciede2000_p95", s.de_p95}};
}

}  // namespace

MeasureOutcome run_measure(const MeasureJob& job) {
  MeasureOutcome r;
  auto log = [&](const std::string& s) { if (job.log) job.log(s); };
  // The report names the stem and holds the display mapping.
  std::string report;
  std::error_code ec;
  for (auto& e : fs::directory_iterator(job.output_dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 12 && n.compare(n.size() - 12, 12, ".report.json") == 0) {
      if (!report.empty()) { r.status = Status::error(job.output_dir + ": more than one *.report.json; which export?"); return r; }
      report = e.path().string();
    }
  }
  if (ec) { r.status = Status::error(job.output_dir + ": cannot list (" + ec.message() + ")"); return r; }
  if (report.empty()) { r.status = Status::error(job.output_dir + ": no <stem>.report.json (is this a lumitex output folder?)"); return r; }
  const std::string stem = fs::path(report).filename().string().substr(0, fs::path(report).filename().string().size() - 12);
  StatusOr<DisplayMapping> mapping = display_mapping_from_report(report);
  if (!mapping.ok()) { r.status = mapping.status(); return r; }

  log("reading " + job.input);
  StatusOr<Scene> scene = read_gltf(job.input, job.read);
  if (!scene.ok()) { r.status = scene.status(); return r; }
  std::vector<ShownScene> shown;
  auto in_out = [&](const std::string& suffix) { return (fs::path(job.output_dir) / (stem + suffix)).string(); };
  for (const char* suffix : {".glb", ".gltf"}) {
    if (!fs::exists(in_out(suffix))) continue;
    log("reading " + in_out(suffix));
    StatusOr<ShownScene> s = shown_from_gltf(in_out(suffix), "gltf", job.read);
    if (!s.ok()) { r.status = s.status(); return r; }
    shown.push_back(std::move(s.value()));
    break;
  }
  for (const char* suffix : {".wrl", ".wrz"}) {
    if (!fs::exists(in_out(suffix))) continue;
    log("reading " + in_out(suffix));
    StatusOr<ShownScene> s = shown_from_vrml(in_out(suffix));
    if (!s.ok()) { r.status = s.status(); return r; }
    shown.push_back(std::move(s.value()));
    break;
  }
  if (fs::exists(in_out(".vertexcolor.glb"))) {
    log("reading " + in_out(".vertexcolor.glb"));
    StatusOr<ShownScene> s = shown_from_gltf(in_out(".vertexcolor.glb"), "vertex_color_baseline", job.read);
    if (!s.ok()) { r.status = s.status(); return r; }
    shown.push_back(std::move(s.value()));
  }
  if (shown.empty()) { r.status = Status::error(job.output_dir + ": no " + stem + ".glb/.gltf/.wrl/.wrz to measure"); return r; }
  AnalyticLights lights;
  MeasureSettings st;
  st.samples = job.samples;
  st.surface_tolerance_m = job.surface_tolerance_m;
  if (!job.lights_json.empty()) {
    StatusOr<AnalyticLights> l = read_lights_json(job.lights_json);
    if (!l.ok()) { r.status = l.status(); return r; }
    lights = l.value();
    st.analytic = &lights;
  }
  log("measuring at " + std::to_string(job.samples) + " points");
  r.result = measure_errors(scene.value(), mapping.value(), shown, st);
  const MeasureResult& m = r.result;

  std::ostringstream t;
  t << "points " << m.points << " over " << fmt(m.area_m2, 3) << " m2 of visible sides; bright spot (tone-mapped luminance > 0.9) "
    << m.spot_points << " points\n";
  t << "errors in 8-bit display levels (largest channel per point) and CIEDE2000, against the exact value from the illumination map:\n";
  t << std::left << std::setw(24) << "output" << std::right << std::setw(8) << "mean" << std::setw(8) << "p99" << std::setw(8)
    << "max" << std::setw(9) << "dE mean" << std::setw(8) << "dE p95" << "   | spot: " << std::setw(6) << "mean" << std::setw(8)
    << "p99" << std::setw(8) << "max" << std::setw(9) << "dE mean" << "\n";
  auto row = [&](const std::string& name, const ErrorStats& a, const ErrorStats& s) {
    t << std::left << std::setw(24) << name << std::right << std::setw(8) << fmt(a.mean) << std::setw(8) << fmt(a.p99)
      << std::setw(8) << fmt(a.max) << std::setw(9) << fmt(a.de_mean) << std::setw(8) << fmt(a.de_p95) << "   |       "
      << std::setw(6) << fmt(s.mean) << std::setw(8) << fmt(s.p99) << std::setw(8) << fmt(s.max) << std::setw(9)
      << fmt(s.de_mean) << "\n";
  };
  for (const OutputErrors& o : m.outputs) {
    row(o.name, o.all, o.spot);
    if (o.unmatched)
      t << "  (" << o.unmatched << " points have no surface of " << o.name << " facing their way within " << fmt(m.surface_tolerance_m * 1000.0, 3)
        << " mm: --surface-tolerance)\n";
  }
  if (m.analytic) {
    t << "against the analytic lights (" << job.lights_json << "):\n";
    row("illumination map itself", m.imap_vs_analytic, m.imap_vs_analytic_spot);
    for (const OutputErrors& o : m.outputs) row(o.name, o.all_analytic, o.spot_analytic);
  }
  r.table = t.str();

  nlohmann::ordered_json j;
  j["input"] = job.input;
  j["outputs_folder"] = job.output_dir;
  j["points"] = m.points;
  j["spot_points"] = m.spot_points;
  j["area_m2"] = m.area_m2;
  j["surface_tolerance_m"] = m.surface_tolerance_m;
  j["units"] = "8-bit display levels (largest channel per point); CIEDE2000";
  nlohmann::ordered_json outs = nlohmann::ordered_json::object();
  for (const OutputErrors& o : m.outputs) {
    nlohmann::ordered_json oj = {{"all", stats_json(o.all)}, {"spot", stats_json(o.spot)}, {"unmatched_points", o.unmatched}};
    if (m.analytic) oj["against_analytic"] = {{"all", stats_json(o.all_analytic)}, {"spot", stats_json(o.spot_analytic)}};
    outs[o.name] = oj;
  }
  j["outputs"] = outs;
  if (m.analytic)
    j["illumination_map_vs_analytic"] = {{"all", stats_json(m.imap_vs_analytic)}, {"spot", stats_json(m.imap_vs_analytic_spot)}};
  r.json = j.dump(2) + "\n";
  if (!job.json_out.empty()) {
    std::ofstream f(job.json_out);
    f << r.json;
    Status w = closed(f, job.json_out);
    if (!w.ok()) {
      std::remove(job.json_out.c_str());
      r.status = w;
      r.output_failure = true;
    }
  }
  return r;
}

}  // namespace lumitex
