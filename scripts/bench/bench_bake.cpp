// lumitex's benchmark tool (not a test):
//   lumitex_bench generate BOXES SUBDIV TEXTURED OUT_DIR
//       writes OUT_DIR/scene.gltf (+ scene.bin, texture): BOXES boxes of 2 m, each
//       face SUBDIV x SUBDIV quads, lit by a few point lights; TEXTURED 0 or 1.
//   lumitex_bench generate-paper BOXES TEXTURES OUT_DIR
//       the paper's kind of scene: TEXTURES distinct PNG and JPEG textures
//       (64-512 texels square) on disk, one per box face in turn; translucent
//       double-sided and emitting materials among them.
//   lumitex_bench kernel SCENE.gltf TEXELS_PER_METRE [THREADS]
//       runs the pipeline up to packing at a fixed density, then times the bake
//       kernel (rasterize + luminance) as the export runs it (each thread's
//       chart buffers reused), the same into buffers of every chart's own, and
//       the display mapping (tone map, sRGB, dither, gutters) over every chart,
//       and prints texels per second (LUMITEX_BENCH_REPS: repetitions, default 3).
//   lumitex_bench png LEVEL REPEATS ATLAS.png...
//   lumitex_bench png-decode REPEATS IMAGE.png...
//       lumitex's PNG reader against libspng on the same files, one thread
//       encodes atlases with lumitex's PNG writer at a libdeflate level and, in
//       the same run, their unfiltered rows with zlib level 6; time and bytes.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <zlib.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "formats/image_io.h"
#include "formats/png_codec.h"
#include "cli/malloc_policy.h"

using namespace lumitex;

// The generated scenes' geometry: face f (0..5) of the 2 m box at `o`, as a
// subdiv x subdiv grid appended to the arrays (vertex indices continue from the
// arrays' vertices), with the three point lights' illuminance at each vertex and
// uv repeating the texture twice across the face.
struct FaceArrays {
  std::vector<float> pos, lux, back, uv;  // back: a fifth of the front, for translucent faces
  std::vector<uint32_t> idx;
};

static void append_box_face(const glm::dvec3& o, int f, int subdiv, const glm::dvec3 lights[3], const double cd[3], FaceArrays* out) {
  int axis = f / 2;
  double sgn = f % 2 ? -1.0 : 1.0;
  glm::dvec3 n(0.0);
  n[axis] = sgn;
  glm::dvec3 du(0.0), dv(0.0);
  du[(axis + 1) % 3] = 2.0;
  dv[(axis + 2) % 3] = 2.0;
  if (sgn < 0) std::swap(du, dv);
  glm::dvec3 corner = o + glm::dvec3(1.0) + n - 0.5 * du - 0.5 * dv;
  uint32_t base = uint32_t(out->pos.size() / 3);
  for (int j = 0; j <= subdiv; ++j)
    for (int i = 0; i <= subdiv; ++i) {
      glm::dvec3 p = corner + du * (double(i) / subdiv) + dv * (double(j) / subdiv);
      double e = 5.0;
      for (int l = 0; l < 3; ++l) {
        glm::dvec3 d = lights[l] - p;
        double c = glm::dot(glm::normalize(d), n);
        if (c > 0) e += cd[l] * c / glm::dot(d, d);
      }
      out->pos.insert(out->pos.end(), {float(p.x), float(p.y), float(p.z)});
      out->lux.insert(out->lux.end(), {float(e), float(e * 0.95), float(e * 0.85)});
      out->back.insert(out->back.end(), {float(0.2 * e), float(0.2 * e), float(0.2 * e)});
      out->uv.insert(out->uv.end(), {float(2.0 * i / subdiv), float(2.0 * j / subdiv)});
    }
  for (int j = 0; j < subdiv; ++j)
    for (int i = 0; i < subdiv; ++i) {
      uint32_t a = base + j * (subdiv + 1) + i;
      out->idx.insert(out->idx.end(), {a, a + 1, a + subdiv + 2, a, a + subdiv + 2, a + subdiv + 1});
    }
}

// Appends bytes (4-byte aligned) to the generated scene's one buffer as a view.
static int append_view(std::vector<uint8_t>* bin, nlohmann::json* views, const void* d, size_t n) {
  while (bin->size() % 4) bin->push_back(0);
  views->push_back({{"buffer", 0}, {"byteOffset", bin->size()}, {"byteLength", n}});
  bin->insert(bin->end(), (const uint8_t*)d, (const uint8_t*)d + n);
  return int(views->size()) - 1;
}

static int generate(int boxes, int subdiv, bool textured, const std::string& out) {
  std::filesystem::create_directories(out);
  const int grid = int(std::ceil(std::sqrt(double(boxes))));
  const glm::dvec3 lights[3] = {{grid * 1.0, 12.0, grid * 1.0}, {grid * 3.0, 6.0, grid * 0.5}, {grid * 0.5, 4.0, grid * 3.0}};
  const double cd[3] = {2e6, 3e5, 2e5};
  nlohmann::json doc = {{"asset", {{"version", "2.0"}, {"generator", "lumitex_bench"}}}, {"scene", 0}};
  nlohmann::json nodes = nlohmann::json::array(), meshes = nlohmann::json::array(), accessors = nlohmann::json::array(),
                 views = nlohmann::json::array();
  std::vector<uint8_t> bin;
  auto view = [&](const void* d, size_t n) { return append_view(&bin, &views, d, n); };
  // One mesh per box, so charts, nodes and primitives scale like a real scene.
  for (int b = 0; b < boxes; ++b) {
    glm::dvec3 o(4.0 * (b % grid), 0.0, 4.0 * (b / grid));
    FaceArrays box;
    for (int f = 0; f < 6; ++f) append_box_face(o, f, subdiv, lights, cd, &box);
    const std::vector<float>& pos = box.pos;
    const std::vector<float>& lux = box.lux;
    const std::vector<float>& uv = box.uv;
    const std::vector<uint32_t>& idx = box.idx;
    nlohmann::json attrs;
    int vp = view(pos.data(), pos.size() * 4), ve = view(lux.data(), lux.size() * 4), vi = view(idx.data(), idx.size() * 4);
    size_t nv = pos.size() / 3;
    accessors.push_back({{"bufferView", vp}, {"componentType", 5126}, {"type", "VEC3"}, {"count", nv}});
    attrs["POSITION"] = accessors.size() - 1;
    accessors.push_back({{"bufferView", ve}, {"componentType", 5126}, {"type", "VEC3"}, {"count", nv}});
    attrs["_ILLUMINANCE_FRONT"] = accessors.size() - 1;
    if (textured) {
      int vu = view(uv.data(), uv.size() * 4);
      accessors.push_back({{"bufferView", vu}, {"componentType", 5126}, {"type", "VEC2"}, {"count", nv}});
      attrs["TEXCOORD_0"] = accessors.size() - 1;
    }
    accessors.push_back({{"bufferView", vi}, {"componentType", 5125}, {"type", "SCALAR"}, {"count", idx.size()}});
    meshes.push_back({{"name", "box" + std::to_string(b)},
                      {"primitives", {{{"attributes", attrs}, {"indices", accessors.size() - 1}, {"material", 0}}}}});
    nodes.push_back({{"name", "box" + std::to_string(b)}, {"mesh", b}});
  }
  nlohmann::json mat = {{"name", "concrete"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.7, 0.7, 0.7, 1}}, {"metallicFactor", 0}}}};
  if (textured) {
    // A 256 x 256 pattern, repeated twice per face.
    std::vector<uint8_t> px(256 * 256 * 3);
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x < 256; ++x)
        for (int c = 0; c < 3; ++c) px[(y * 256 + x) * 3 + c] = uint8_t(128 + 100 * std::sin(x * 0.1 + c) * std::cos(y * 0.07));
    PngOptions po;
    if (!write_png_rgb(out + "/pattern.png", 256, 256, px.data(), po).ok()) return 1;
    doc["images"] = {{{"uri", "pattern.png"}}};
    doc["textures"] = {{{"source", 0}}};
    mat["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  }
  std::vector<int> roots(boxes);
  for (int b = 0; b < boxes; ++b) roots[b] = b;
  doc["scenes"] = {{{"nodes", roots}}};
  doc["nodes"] = nodes;
  doc["meshes"] = meshes;
  doc["materials"] = {mat};
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["buffers"] = {{{"uri", "scene.bin"}, {"byteLength", bin.size()}}};
  std::ofstream(out + "/scene.bin", std::ios::binary).write((const char*)bin.data(), bin.size());
  std::ofstream(out + "/scene.gltf") << doc.dump();
  std::printf("generated %s: %d boxes, %zu triangles\n", out.c_str(), boxes, size_t(boxes) * 12 * subdiv * subdiv);
  return 0;
}

// The paper's kind of scene: BOXES boxes of 2 m (faces 8 x 8 quads, one
// primitive per face) whose faces use TEXTURES distinct source textures, on disk
// as a user's export would have them: 64, 128, 256 and 512 texels square in
// turn, PNG and JPEG in turn. Every tenth material is double-sided and
// translucent (ktd 0.3, with back-side illuminance), every fiftieth emits.
static int generate_paper(int boxes, int textures, const std::string& out) {
  std::filesystem::create_directories(out);
  const int subdiv = 8;
  const int grid = int(std::ceil(std::sqrt(double(boxes))));
  const glm::dvec3 lights[3] = {{grid * 1.0, 12.0, grid * 1.0}, {grid * 3.0, 6.0, grid * 0.5}, {grid * 0.5, 4.0, grid * 3.0}};
  const double cd[3] = {2e6, 3e5, 2e5};
  nlohmann::json doc = {{"asset", {{"version", "2.0"}, {"generator", "lumitex_bench generate-paper"}}}, {"scene", 0}};
  nlohmann::json nodes = nlohmann::json::array(), meshes = nlohmann::json::array(), accessors = nlohmann::json::array(),
                 views = nlohmann::json::array(), images = nlohmann::json::array(), texs = nlohmann::json::array(),
                 mats = nlohmann::json::array();
  std::vector<uint8_t> bin;
  auto view = [&](const void* d, size_t n) { return append_view(&bin, &views, d, n); };
  size_t texture_bytes = 0;
  for (int t = 0; t < textures; ++t) {
    const int size = 64 << (t % 4);
    const bool jpeg = t % 2 == 1;
    // Distinct content: a tint and stripe frequencies from the index.
    const uint32_t h = uint32_t(t) * 2654435761u;
    const float tint[3] = {0.5f + float(h & 255) / 512.0f, 0.5f + float((h >> 8) & 255) / 512.0f, 0.5f + float((h >> 16) & 255) / 512.0f};
    const double fx = 0.02 + 0.002 * (t % 37), fy = 0.015 + 0.003 * (t % 23);
    std::vector<uint8_t> px(size_t(size) * size * 3);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        double v = 0.55 + 0.35 * std::sin(x * fx * 512.0 / size) * std::cos(y * fy * 512.0 / size);
        for (int c = 0; c < 3; ++c) px[(size_t(y) * size + x) * 3 + c] = uint8_t(std::lround(255.0 * std::min(1.0, v * tint[c])));
      }
    char name[64];
    std::snprintf(name, sizeof name, "tex_%05d.%s", t, jpeg ? "jpg" : "png");
    ImageWriteOptions o;
    o.format = jpeg ? ImageFormat::Jpeg : ImageFormat::Png;
    Status st = write_image_rgb(out + "/" + name, size, size, px.data(), o);
    if (!st.ok()) { std::fprintf(stderr, "%s\n", st.message().c_str()); return 1; }
    texture_bytes += std::filesystem::file_size(out + "/" + name);
    images.push_back({{"uri", name}});
    texs.push_back({{"source", t}});
    nlohmann::json m = {{"name", "m" + std::to_string(t)},
                        {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1}}, {"metallicFactor", 0},
                                                  {"baseColorTexture", {{"index", t}}}}}};
    if (t % 10 == 3) {
      m["doubleSided"] = true;
      m["extensions"]["KHR_materials_diffuse_transmission"] = {{"diffuseTransmissionFactor", 0.3}};
    }
    if (t % 50 == 7) {
      m["emissiveFactor"] = {1.0, 0.9, 0.7};
      m["extensions"]["KHR_materials_emissive_strength"] = {{"emissiveStrength", 200.0}};
    }
    mats.push_back(m);
  }
  for (int b = 0; b < boxes; ++b) {
    glm::dvec3 o(4.0 * (b % grid), 0.0, 4.0 * (b / grid));
    nlohmann::json prims = nlohmann::json::array();
    for (int f = 0; f < 6; ++f) {
      const int material = (b * 6 + f) % textures;
      const bool translucent = material % 10 == 3;
      FaceArrays face;
      append_box_face(o, f, subdiv, lights, cd, &face);
      const std::vector<float>& pos = face.pos;
      const std::vector<float>& lux = face.lux;
      const std::vector<float>& uv = face.uv;
      const std::vector<uint32_t>& idx = face.idx;
      const std::vector<float>& back = face.back;
      const size_t nv = pos.size() / 3;
      nlohmann::json attrs;
      accessors.push_back({{"bufferView", view(pos.data(), pos.size() * 4)}, {"componentType", 5126}, {"type", "VEC3"}, {"count", nv}});
      attrs["POSITION"] = accessors.size() - 1;
      accessors.push_back({{"bufferView", view(lux.data(), lux.size() * 4)}, {"componentType", 5126}, {"type", "VEC3"}, {"count", nv}});
      attrs["_ILLUMINANCE_FRONT"] = accessors.size() - 1;
      if (translucent) {
        accessors.push_back({{"bufferView", view(back.data(), back.size() * 4)}, {"componentType", 5126}, {"type", "VEC3"}, {"count", nv}});
        attrs["_ILLUMINANCE_BACK"] = accessors.size() - 1;
      }
      accessors.push_back({{"bufferView", view(uv.data(), uv.size() * 4)}, {"componentType", 5126}, {"type", "VEC2"}, {"count", nv}});
      attrs["TEXCOORD_0"] = accessors.size() - 1;
      accessors.push_back({{"bufferView", view(idx.data(), idx.size() * 4)}, {"componentType", 5125}, {"type", "SCALAR"}, {"count", idx.size()}});
      prims.push_back({{"attributes", attrs}, {"indices", accessors.size() - 1}, {"material", material}});
    }
    meshes.push_back({{"name", "box" + std::to_string(b)}, {"primitives", prims}});
    nodes.push_back({{"name", "box" + std::to_string(b)}, {"mesh", b}});
  }
  std::vector<int> roots(boxes);
  for (int b = 0; b < boxes; ++b) roots[b] = b;
  doc["scenes"] = {{{"nodes", roots}}};
  doc["nodes"] = nodes;
  doc["meshes"] = meshes;
  doc["materials"] = mats;
  doc["images"] = images;
  doc["textures"] = texs;
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["buffers"] = {{{"uri", "scene.bin"}, {"byteLength", bin.size()}}};
  doc["extensionsUsed"] = {"KHR_materials_diffuse_transmission", "KHR_materials_emissive_strength"};
  std::ofstream(out + "/scene.bin", std::ios::binary).write((const char*)bin.data(), bin.size());
  std::ofstream(out + "/scene.gltf") << doc.dump();
  std::printf("generated %s: %d boxes, %zu triangles, %d textures (%.1f MB on disk)\n", out.c_str(), boxes,
              size_t(boxes) * 12 * subdiv * subdiv, textures, texture_bytes / 1e6);
  return 0;
}

static double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

static int kernel(const std::string& path, double tpm, int threads) {
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  StatusOr<Scene> sc = read_gltf(path);
  if (!sc.ok()) { std::fprintf(stderr, "%s\n", sc.status().message().c_str()); return 1; }
  const Scene& s = sc.value();
  Surface surf = collect_surface(s);
  SceneStats stats = compute_scene_stats(s, surf, 1 << 20);
  DisplayMapping mapping;
  mapping.tone = make_tone_mapper(ToneMapSettings(), stats);
  std::vector<Chart> charts = build_charts(s, surf, ChartSettings(), nullptr);
  DensitySettings ds;
  ds.min_texels_per_metre = ds.max_texels_per_metre = tpm;
  choose_densities(s, surf, ds, false, [](double) { return 0.0; }, charts, nullptr);
  PackSettings ps;
  PackResult pr = pack_charts(charts, ps);
  // The kernel alone: rasterize and evaluate the luminance of every texel, as
  // the export runs it (exporter/pipeline.cpp): each thread bakes chart after
  // chart into one ChartTexels it keeps, so a small chart's texels stay in its
  // cache, and gives a chart's buffers back above kKeptChartTexels. Best of
  // LUMITEX_BENCH_REPS (default 3) repetitions.
  const char* reps_env = std::getenv("LUMITEX_BENCH_REPS");  // more repetitions, for a profiler
  const int reps = reps_env ? std::max(1, std::atoi(reps_env)) : 3;
  tbb::enumerable_thread_specific<ChartTexels> scratch;
  double best_bake = 1e30;
  uint64_t baked = 0;
  for (int rep = 0; rep < reps; ++rep) {
    std::atomic<uint64_t> count{0};
    double t0 = now_s();
    tbb::parallel_for(size_t(0), charts.size(), [&](size_t i) {
      ChartTexels& tx = scratch.local();
      bake_chart_values(s, surf, charts[i], BakeQuantity::Luminance, &tx);
      count += tx.owned + tx.edge;
      give_back_if_large(tx);
    });
    best_bake = std::min(best_bake, now_s() - t0);
    baked = count;
  }
  // The same with every chart into buffers of its own, all kept (the kernel's
  // figure before 2026-12-18: its writes go to memory, not to a cache), which
  // the display mapping below reads.
  std::vector<ChartTexels> texels(charts.size());
  double best_separate = 1e30;
  for (int rep = 0; rep < reps; ++rep) {
    double t0 = now_s();
    tbb::parallel_for(size_t(0), charts.size(), [&](size_t i) {
      bake_chart_values(s, surf, charts[i], BakeQuantity::Luminance, &texels[i]);
    });
    best_separate = std::min(best_separate, now_s() - t0);
  }
  uint64_t separate = 0;
  for (const ChartTexels& t : texels) separate += t.owned + t.edge;
  if (separate != baked) {
    std::fprintf(stderr, "kernel: %llu texels baked into kept buffers, %llu into separate ones\n",
                 (unsigned long long)baked, (unsigned long long)separate);
    return 1;
  }
  // The display mapping and gutters, into atlas-sized buffers (best of as many
  // repetitions).
  std::vector<std::vector<uint8_t>> atlases(pr.atlas_sizes.size());
  for (size_t a = 0; a < atlases.size(); ++a) atlases[a].assign(size_t(pr.atlas_sizes[a]) * pr.atlas_sizes[a] * 3, 0);
  double map_s = 1e30;
  for (int rep = 0; rep < reps; ++rep) {
    double t1 = now_s();
    tbb::parallel_for(size_t(0), charts.size(), [&](size_t i) {
      map_chart_to_atlas(texels[i], charts[i], mapping, atlases[charts[i].atlas].data(),
                         pr.atlas_sizes[charts[i].atlas]);
    });
    map_s = std::min(map_s, now_s() - t1);
  }
  std::printf("{\"triangles\": %zu, \"charts\": %zu, \"atlases\": %zu, \"texels\": %llu, \"bake_s\": %.4f, "
              "\"bake_texels_per_s\": %.4g, \"bake_separate_buffers_texels_per_s\": %.4g, \"map_s\": %.4f, "
              "\"map_texels_per_s\": %.4g, \"threads\": %d}\n",
              s.triangle_count(), charts.size(), pr.atlas_sizes.size(), (unsigned long long)baked, best_bake,
              baked / best_bake, baked / best_separate, map_s, baked / map_s, threads);
  return 0;
}

// Encodes PNG atlases with lumitex's writer at libdeflate LEVEL, and, in the same
// run on the same unfiltered rows, zlib at level 6 (the yardstick: what libpng
// did before): best of REPEATS, one thread, seconds and bytes of each.
static int png(int level, int repeats, int argc, char** argv) {
  struct Image { int w, h; std::vector<uint8_t> rgb, rows; };
  std::vector<Image> images;
  for (int i = 0; i < argc; ++i) {
    StatusOr<RgbImage> img = read_image_rgb8(argv[i]);
    if (!img.ok()) { std::fprintf(stderr, "%s\n", img.status().message().c_str()); return 1; }
    Image im{img.value().width, img.value().height, img.value().pixels, {}};
    const size_t row = size_t(im.w) * 3;
    im.rows.resize(size_t(im.h) * (row + 1));
    for (int y = 0; y < im.h; ++y) std::memcpy(&im.rows[size_t(y) * (row + 1) + 1], &im.rgb[size_t(y) * row], row);
    images.push_back(std::move(im));
  }
  double ours_s = 1e30, zlib_s = 1e30;
  size_t ours_bytes = 0, zlib_bytes = 0, pixels = 0;
  for (int r = 0; r < repeats; ++r) {
    ours_bytes = zlib_bytes = pixels = 0;
    double t0 = now_s();
    for (const Image& im : images) {
      PngOptions o;
      o.compression_level = level;
      StatusOr<std::vector<uint8_t>> png = encode_png(im.w, im.h, 3, im.rgb.data(), o);
      if (!png.ok()) { std::fprintf(stderr, "%s\n", png.status().message().c_str()); return 1; }
      ours_bytes += png.value().size();
      pixels += size_t(im.w) * im.h;
    }
    ours_s = std::min(ours_s, now_s() - t0);
    t0 = now_s();
    for (const Image& im : images) {
      uLongf n = compressBound(im.rows.size());
      std::vector<uint8_t> z(n);
      if (compress2(z.data(), &n, im.rows.data(), im.rows.size(), 6) != Z_OK) return 1;
      zlib_bytes += n;
    }
    zlib_s = std::min(zlib_s, now_s() - t0);
  }
  std::printf("{\"level\": %d, \"images\": %zu, \"pixels\": %zu, \"png_s\": %.4f, \"png_bytes\": %zu, \"png_mpx_per_s\": %.1f, "
              "\"zlib6_s\": %.4f, \"zlib6_bytes\": %zu, \"zlib6_mpx_per_s\": %.1f, \"speed_ratio\": %.3f, \"bytes_ratio\": %.4f}\n",
              level, images.size(), pixels, ours_s, ours_bytes, pixels / ours_s / 1e6, zlib_s, zlib_bytes, pixels / zlib_s / 1e6,
              zlib_s / ours_s, double(ours_bytes) / double(zlib_bytes));
  return 0;
}

// PNG decoding, one thread, best of REPEATS: lumitex's reader (decode_png)
// against libspng's (decode_png_spng) on the same files, held in memory, each
// into pixels of its own as the export decodes them, under the export's
// malloc policy (freed memory reused).
static int png_decode(int repeats, int argc, char** argv) {
  keep_freed_memory_for_reuse();
  std::vector<std::vector<uint8_t>> files;
  for (int i = 0; i < argc; ++i) {
    std::ifstream f(argv[i], std::ios::binary);
    files.emplace_back((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }
  double ours_s = 1e30, spng_s = 1e30;
  size_t pixels = 0, bytes = 0;
  for (int r = 0; r < repeats; ++r) {
    pixels = bytes = 0;
    double t0 = now_s();
    for (const auto& f : files) {
      PngPixels px;
      const std::string e = decode_png(f.data(), f.size(), nullptr, &px);
      if (!e.empty()) { std::fprintf(stderr, "%s\n", e.c_str()); return 1; }
      pixels += size_t(px.width) * px.height;
      bytes += f.size();
    }
    ours_s = std::min(ours_s, now_s() - t0);
    t0 = now_s();
    for (const auto& f : files) {
      PngPixels px;
      const std::string e = decode_png_spng(f.data(), f.size(), nullptr, &px);
      if (!e.empty()) { std::fprintf(stderr, "%s\n", e.c_str()); return 1; }
    }
    spng_s = std::min(spng_s, now_s() - t0);
  }
  std::printf("{\"images\": %zu, \"file_bytes\": %zu, \"pixels\": %zu, \"lumitex_s\": %.4f, \"lumitex_mpx_per_s\": %.1f, "
              "\"libspng_s\": %.4f, \"libspng_mpx_per_s\": %.1f, \"speed_ratio\": %.3f}\n",
              files.size(), bytes, pixels, ours_s, pixels / ours_s / 1e6, spng_s, pixels / spng_s / 1e6, spng_s / ours_s);
  return 0;
}

int main(int argc, char** argv) {
  if (argc >= 4 && std::strcmp(argv[1], "png-decode") == 0) return png_decode(std::atoi(argv[2]), argc - 3, argv + 3);
  if (argc >= 5 && std::strcmp(argv[1], "png") == 0) return png(std::atoi(argv[2]), std::atoi(argv[3]), argc - 4, argv + 4);
  if (argc >= 5 && std::strcmp(argv[1], "generate-paper") == 0)
    return generate_paper(std::atoi(argv[2]), std::atoi(argv[3]), argv[4]);
  if (argc >= 6 && std::strcmp(argv[1], "generate") == 0)
    return generate(std::atoi(argv[2]), std::atoi(argv[3]), std::atoi(argv[4]) != 0, argv[5]);
  if (argc >= 4 && std::strcmp(argv[1], "kernel") == 0)
    return kernel(argv[2], std::atof(argv[3]), argc >= 5 ? std::atoi(argv[4]) : 0);
  std::fprintf(stderr, "usage: lumitex_bench generate BOXES SUBDIV TEXTURED OUT_DIR\n"
                       "       lumitex_bench generate-paper BOXES TEXTURES OUT_DIR\n"
                       "       lumitex_bench kernel SCENE.gltf TEXELS_PER_METRE [THREADS]\n"
                       "       lumitex_bench png LEVEL REPEATS ATLAS.png...\n"
                       "       lumitex_bench png-decode REPEATS IMAGE.png...\n");
  return 2;
}
