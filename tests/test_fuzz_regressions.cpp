// Every input the fuzzers ever crashed on (tests/fuzz/regressions/) and the seed
// corpus (tests/fuzz/seeds/) go through the reader and the bake as the fuzz_export
// target does: they must end in a result or a clear error, never a crash (the
// sanitizer build in scripts/test.sh makes memory errors fail too).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "formats/png_codec.h"
#include "formats/vrml_reader.h"
#include "tests/fuzz/fuzz_common.h"
#include "tests/test_util.h"

using namespace lumitex;
namespace fs = std::filesystem;

namespace {

std::vector<std::vector<uint8_t>> kept(const std::vector<const char*>& folders, std::vector<std::string>* names) {
  std::vector<std::vector<uint8_t>> out;
  for (const char* folder : folders) {
    if (!fs::is_directory(test::source_path(folder))) continue;
    std::vector<fs::path> paths;
    for (const auto& e : fs::directory_iterator(test::source_path(folder)))
      if (e.is_regular_file() && e.path().filename().string()[0] != '.') paths.push_back(e.path());
    std::sort(paths.begin(), paths.end());
    for (const fs::path& p : paths) {
      std::ifstream f(p, std::ios::binary);
      out.emplace_back((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      names->push_back(p.filename().string());
    }
  }
  return out;
}

}  // namespace

TEST(FuzzRegressions, EveryKeptDracoInputEndsCleanly) {
  // fuzz_draco's inputs: the bytes a Draco decoder is handed, wrapped as that target wraps them.
  std::vector<std::string> names;
  std::vector<std::vector<uint8_t>> inputs = kept({"tests/fuzz/regressions_draco", "tests/fuzz/seeds_draco"}, &names);
  size_t read = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    std::vector<uint8_t> glb = fuzz::draco_glb(inputs[i].data(), inputs[i].size());
    ReadOptions opt;
    opt.max_memory_bytes = uint64_t(256) << 20;
    StatusOr<Scene> s = read_gltf_memory(glb.data(), glb.size(), names[i], test::temp_dir("fuzz_reg_draco"), opt);
    if (!s.ok()) {
      EXPECT_FALSE(s.status().message().empty()) << names[i];
      continue;
    }
    ++read;
    EXPECT_GT(s.value().triangle_count(), 0u) << names[i];
  }
  EXPECT_GE(inputs.size(), 8u);  // at least the seeds
  EXPECT_GE(read, 4u);           // the seeds whose counts fit the header decode
}

TEST(FuzzRegressions, EveryKeptVrmlInputEndsCleanly) {
  std::vector<std::string> names;
  std::vector<std::vector<uint8_t>> inputs = kept({"tests/fuzz/regressions_vrml", "tests/fuzz/seeds_vrml"}, &names);
  size_t parsed = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    StatusOr<VrmlFile> f = parse_vrml(std::string(inputs[i].begin(), inputs[i].end()), names[i]);
    if (f.ok()) ++parsed;
    else EXPECT_FALSE(f.status().message().empty()) << names[i];
  }
  EXPECT_GE(parsed, 2u);  // the seeds are lumitex's own files
}

TEST(FuzzRegressions, EveryKeptPngInputEndsCleanly) {
  std::vector<std::string> names;
  std::vector<std::vector<uint8_t>> inputs = kept({"tests/fuzz/regressions_png", "tests/fuzz/seeds_png"}, &names);
  size_t decoded = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    PngPixels px;
    const std::string e = decode_png(inputs[i].data(), inputs[i].size(), nullptr, &px);
    if (e.empty()) {
      ++decoded;
      EXPECT_EQ(px.sixteen_bit ? px.rgba16.size() : px.rgba8.size(), size_t(px.width) * px.height * 4) << names[i];
    }
  }
  EXPECT_GE(decoded, 7u);  // the seeds: every colour type, 4 to 16 bits
}

TEST(FuzzRegressions, EveryKeptInputEndsCleanly) {
  size_t n = 0;
  for (const char* folder : {"tests/fuzz/regressions", "tests/fuzz/seeds"}) {
    for (const auto& e : fs::directory_iterator(test::source_path(folder))) {
      if (!e.is_regular_file() || e.path().filename().string()[0] == '.') continue;
      std::ifstream f(e.path(), std::ios::binary);
      std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      ReadOptions opt;
      opt.max_memory_bytes = uint64_t(256) << 20;
      StatusOr<Scene> s = read_gltf_memory(bytes.data(), bytes.size(), e.path().filename().string(), test::temp_dir("fuzz_reg"), opt);
      ++n;
      if (!s.ok()) {
        EXPECT_FALSE(s.status().message().empty()) << e.path();
        continue;
      }
      ExportSettings st;
      st.pack.atlas_size = 64;
      st.pack.gutter = 1;
      st.density.max_texels_per_metre = 64;
      StatusOr<BakedScene> b = bake_scene(s.value(), st, nullptr);
      if (b.ok()) {
        EXPECT_FALSE(b.value().atlas_sizes.empty()) << e.path();
      } else {
        EXPECT_FALSE(b.status().message().empty()) << e.path();
      }
    }
  }
  EXPECT_GE(n, 2u);  // at least the seeds
}
