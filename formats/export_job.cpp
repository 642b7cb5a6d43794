#include "formats/export_job.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <tbb/parallel_invoke.h>

#include "formats/baseline_writer.h"
#include "formats/false_color_table.h"
#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "formats/lightmap_scene_writer.h"
#include "formats/output_dir.h"
#include "formats/report_json.h"

namespace lumitex {

namespace {

std::string atlas_name(const std::string& stem, int index, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d", index);
  return stem + "_atlas_" + buf + "." + ext;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ExportOutcome run_export(const ExportJob& job) {
  ExportOutcome out;
  auto fail = [&](JobFailure f, Status s) { out.failure = f; out.status = std::move(s); return out; };
  auto log = [&](const std::string& s) { if (job.log) job.log(s); };
  ExportSettings settings = job.settings;

  if (!job.false_color_table_path.empty()) {
    StatusOr<FalseColorTable> t = read_false_color_table(job.false_color_table_path);
    if (!t.ok()) return fail(JobFailure::Input, t.status());
    settings.false_color_table = t.take();
  }

  const auto t_start = std::chrono::steady_clock::now();
  auto t_read = t_start;
  log("reading " + job.input);
  ReadOptions read = job.read;
  // The atlases never sample a texture level finer than the densest chart can
  // reach; the baseline and the lightmap scene re-encode the source textures.
  const bool source_textures_after_bake = job.baseline || job.lightmap_scene;
  if (!source_textures_after_bake) read.max_texels_per_metre = settings.density.max_texels_per_metre;
  StatusOr<Scene> scene_or = read_gltf(job.input, read);
  if (!scene_or.ok()) return fail(JobFailure::Input, scene_or.status());
  Scene& scene = scene_or.value();
  double read_s = seconds_since(t_read);
  log("read " + std::to_string(scene.triangle_count()) + " triangles, " + std::to_string(scene.textures.size()) +
      " textures in " + std::to_string(read_s) + " s");

  StatusOr<OutputDir> dir_or = OutputDir::open(job.output_dir);
  if (!dir_or.ok()) return fail(JobFailure::Output, dir_or.status());
  OutputDir& dir = dir_or.value();
  const std::string stem = std::filesystem::path(job.input).stem().string();

  // Atlases are encoded as soon as each is baked, on the thread that baked it.
  std::mutex names_mutex;
  std::vector<std::pair<int, std::string>> paths;
  double encode_cpu_s = 0;
  bool atlas_write_failed = false;  // an output failure (exit 3), not the input's
  PngOptions png;
  png.compression_level = job.png_level;
  ImageWriteOptions image = job.image;
  image.png = png;
  settings.progress = [&](const std::string& stage, double f) {
    if (stage == "bake" && f > 0) {
      std::lock_guard<std::mutex> l(names_mutex);
      char buf[64];
      std::snprintf(buf, sizeof buf, "bake %3.0f%%", 100 * f);
      log(buf);
    } else if (f == 0) {
      std::lock_guard<std::mutex> l(names_mutex);
      log(stage);
    }
  };
  AtlasSink sink = [&](const AtlasImage& img) -> Status {
    std::string name = atlas_name(stem, img.index, image_extension(image.format));
    std::string path;
    {
      std::lock_guard<std::mutex> l(names_mutex);
      path = dir.path_for(name);
      paths.emplace_back(img.index, name);
    }
    auto t0 = std::chrono::steady_clock::now();
    Status s = write_image_rgb(path, img.size, img.size, img.rgb, image);
    std::lock_guard<std::mutex> l(names_mutex);
    encode_cpu_s += seconds_since(t0);
    if (!s.ok()) atlas_write_failed = true;
    return s;
  };

  // Without those two, each source texture is freed once its last chart is baked.
  StatusOr<BakedScene> baked_or = source_textures_after_bake ? bake_scene(scene, settings, sink)
                                                             : bake_scene_freeing_textures(scene, settings, sink);
  if (!baked_or.ok())
    return fail(atlas_write_failed ? JobFailure::Output : JobFailure::Input, Status::error(dir.final_names(baked_or.status().message())));
  BakedScene& baked = baked_or.value();
  baked.report.timings_s.insert(baked.report.timings_s.begin(), {"read", read_s});
  baked.report.timings_s.emplace_back("png_encode_cpu_within_bake", encode_cpu_s);

  ReportFiles files;
  files.atlases.resize(baked.atlas_sizes.size());
  for (const auto& p : paths) files.atlases[p.first] = p.second;
  files.png_compression_level = job.png_level;
  files.image_format = image_extension(image.format);
  std::vector<AtlasFile> atlas_files(baked.atlas_sizes.size());
  for (const auto& p : paths) atlas_files[p.first] = {p.second, dir.tmp_path(p.second), image_mime(image.format)};
  if (baked.mapping.false_color) {
    RgbImage legend = render_legend(baked.mapping.table, baked.false_color);
    files.legend = stem + "_legend.png";
    Status s = write_png_rgb(dir.path_for(files.legend), legend.width, legend.height, legend.pixels.data(), png);
    if (!s.ok()) return fail(JobFailure::Output, Status::error(dir.final_names(s.message())));
  }
  // The scene files are independent of each other: written concurrently.
  std::string vrml_path, gltf_path, bin_path, baseline_path, lightmap_path;
  const std::string bin = stem + ".bin";
  if (job.write_vrml) {
    files.vrml = stem + (job.vrml.gzip ? ".wrz" : ".wrl");
    vrml_path = dir.path_for(files.vrml);
  }
  if (job.write_gltf) {
    files.gltf = stem + (job.gltf.separate ? ".gltf" : ".glb");
    files.draco = job.gltf.draco;
    gltf_path = dir.path_for(files.gltf);
    if (job.gltf.separate) bin_path = dir.path_for(bin);
  }
  if (job.baseline) {
    files.baseline = stem + ".vertexcolor.glb";
    baseline_path = dir.path_for(files.baseline);
  }
  if (job.lightmap_scene) {
    files.lightmap_scene = stem + ".lightmap.glb";
    lightmap_path = dir.path_for(files.lightmap_scene);
  }
  log("writing the scene files");
  Status s_vrml, s_gltf, s_base, s_lightmap;
  double t_vrml = 0, t_gltf = 0, t_base = 0, t_lightmap = 0;
  auto run = [&](double* t, Status* s, auto&& write) {
    auto t0 = std::chrono::steady_clock::now();
    *s = write();
    *t = seconds_since(t0);
  };
  tbb::parallel_invoke(
      [&] { if (job.write_vrml) run(&t_vrml, &s_vrml, [&] { return write_vrml_output(scene, baked, atlas_files, vrml_path, job.vrml, &files.vrml_stats); }); },
      [&] { if (job.write_gltf) run(&t_gltf, &s_gltf, [&] { return write_gltf_output(scene, baked, atlas_files, gltf_path, bin_path, bin, job.gltf, &files.gltf_stats); }); },
      [&] { if (job.baseline) run(&t_base, &s_base, [&] { return write_vertex_color_baseline(scene, baked, baseline_path, &files.baseline_stats); }); },
      [&] { if (job.lightmap_scene) run(&t_lightmap, &s_lightmap, [&] { return write_lightmap_scene(scene, baked, settings.pack.gutter, lightmap_path); }); });
  for (const Status* s : {&s_vrml, &s_gltf, &s_base, &s_lightmap})
    if (!s->ok()) return fail(JobFailure::Output, Status::error(dir.final_names(s->message())));
  if (job.write_vrml) baked.report.timings_s.emplace_back("write_vrml_concurrent", t_vrml);
  if (job.write_gltf) baked.report.timings_s.emplace_back("write_gltf_concurrent", t_gltf);
  if (job.baseline) baked.report.timings_s.emplace_back("write_baseline_concurrent", t_base);
  if (job.lightmap_scene) baked.report.timings_s.emplace_back("write_lightmap_scene_concurrent", t_lightmap);
  for (const std::string& n : dir.names())
    files.bytes.emplace_back(n, std::filesystem::file_size(dir.tmp_path(n)));
  std::string report_name = stem + ".report.json";
  baked.report.timings_s.emplace_back("total_wall", seconds_since(t_start));
  {
    std::ofstream f(dir.path_for(report_name), std::ios::binary);
    f << report_to_json(baked, settings, files);
    Status w = closed(f, job.output_dir + "/" + report_name);
    if (!w.ok()) return fail(JobFailure::Output, w);
  }
  Status c = dir.commit(scene.input_files);
  if (!c.ok()) return fail(JobFailure::Output, c);
  out.written = dir.names();
  out.warnings = baked.report.warnings;
  return out;
}

}  // namespace lumitex
