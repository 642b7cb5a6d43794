// Every input the fuzzers ever crashed on (tests/fuzz/regressions/) and the seed
// corpus (tests/fuzz/seeds/) go through the reader and the bake as the fuzz_export
// target does: they must end in a result or a clear error, never a crash (the
// sanitizer build in scripts/test.sh makes memory errors fail too).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "exporter/pipeline.h"
#include "formats/gltf_reader.h"
#include "tests/test_util.h"

using namespace lumitex;
namespace fs = std::filesystem;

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
