// The command line: usage errors exit 2 with a message naming the option;
// input errors exit 1 and leave no output; --help documents every option.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cli/malloc_policy.h"
#include "cli/options.h"
#include "tests/test_util.h"

using namespace lumitex;
namespace fs = std::filesystem;

namespace {

StatusOr<CliOptions> parse(std::vector<const char*> args) {
  args.insert(args.begin(), "lumitex");
  return parse_command_line(int(args.size()), args.data());
}

void expect_usage_error(std::vector<const char*> args, const char* part) {
  StatusOr<CliOptions> r = parse(args);
  ASSERT_FALSE(r.ok()) << part;
  EXPECT_NE(r.status().message().find(part), std::string::npos) << r.status().message();
}

}  // namespace

TEST(Cli, ParsesOptions) {
  StatusOr<CliOptions> r = parse({"export", "in.gltf", "-o", "out", "--atlas-size", "1024", "--gutter=3", "--tonemap", "aces",
                                  "--exposure", "0.5", "--threads", "2", "--quiet", "--mip-levels", "2"});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value().input, "in.gltf");
  EXPECT_EQ(r.value().settings.pack.atlas_size, 1024);
  EXPECT_EQ(r.value().settings.pack.gutter, 3);
  EXPECT_EQ(r.value().settings.pack.mip_levels, 2);
  EXPECT_EQ(r.value().settings.tone.op, ToneOperator::Aces);
  EXPECT_DOUBLE_EQ(r.value().settings.tone.exposure, 0.5);
  EXPECT_EQ(r.value().settings.threads, 2);
  EXPECT_TRUE(r.value().quiet);
}

TEST(Cli, UsageErrors) {
  expect_usage_error({"export", "in.gltf", "-o", "out", "--bogus"}, "unknown option --bogus");
  expect_usage_error({"export", "in.gltf"}, "-o DIR");
  expect_usage_error({"export", "-o", "out"}, "exactly one input");
  expect_usage_error({"convert", "in.gltf", "-o", "out"}, "unknown command 'convert'");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--atlas-size", "big"}, "--atlas-size takes a number");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--atlas-size", "100000"}, "--atlas-size");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--tonemap", "filmic"}, "--tonemap takes");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--gutter"}, "--gutter needs a value");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--mip-levels", "15"}, "--mip-levels");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--texture-oversampling", "0.5"},
                     "--texture-oversampling takes a number in [1, 4]");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--atlas-size", "64", "--gutter", "30"}, "leave no room");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--quiet=yes"}, "takes no value");
  // Options that contradict each other.
  expect_usage_error({"export", "in.gltf", "-o", "out", "--false-color-table", "t.txt"}, "needs --false-color");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--false-color", "luminance", "--tonemap", "ward"}, "replaces tone mapping");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--tonemap", "ward", "--white", "100"}, "--white applies");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--exposure", "2"}, "--exposure applies");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--tonemap", "linear", "--exposure", "2", "--key", "0.2"}, "give one");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--texels-per-metre", "500", "--max-texels-per-metre", "100"}, "above");
}

TEST(Cli, HelpDocumentsEveryOptionAndExitCodes) {
  std::string h = help_text();
  for (const char* opt : {"--atlas-size", "--gutter", "--mip-levels", "--texels-per-metre", "--max-texels-per-metre", "--tonemap", "--key",
                          "--white", "--exposure", "--false-color", "--false-color-table", "--threads", "--quiet"})
    EXPECT_NE(h.find(opt), std::string::npos) << opt;
  EXPECT_NE(h.find("exit codes"), std::string::npos);
  test::RunResult r = test::run_cli("--help");
  EXPECT_EQ(r.exit_code, 0);
}

TEST(Cli, ExitCodesAndNoPartialOutput) {
  std::string dir = test::temp_dir("cli_exit");
  test::RunResult usage = test::run_cli("export --nope");
  EXPECT_EQ(usage.exit_code, kExitUsage);
  EXPECT_NE(usage.err.find("unknown option"), std::string::npos) << usage.err;

  // A scene whose illuminance is negative: exit 1, the message, no output folder.
  test::GltfDoc d;
  test::add_quad(d, "q", -1.0f);
  std::string in = d.save(dir + "/bad.gltf");
  std::string out = dir + "/out";
  test::RunResult bad = test::run_cli("export " + in + " -o " + out);
  EXPECT_EQ(bad.exit_code, kExitInput);
  EXPECT_NE(bad.err.find("_ILLUMINANCE_FRONT of vertex 0"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(out));

  // An existing folder keeps exactly what it had.
  fs::create_directories(out);
  std::ofstream(out + "/keep.txt") << "mine";
  bad = test::run_cli("export " + in + " -o " + out);
  EXPECT_EQ(bad.exit_code, kExitInput);
  std::vector<std::string> left;
  for (auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"keep.txt"});

  // An output folder that cannot be made: exit 3.
  test::GltfDoc good;
  test::add_quad(good, "q", 100.0f);
  std::string gin = good.save(dir + "/good.gltf");
  std::ofstream(dir + "/afile") << "x";
  test::RunResult cant = test::run_cli("export " + gin + " -o " + dir + "/afile/out --quiet");
  EXPECT_EQ(cant.exit_code, kExitOutput) << cant.err;
}

TEST(Cli, WriterOptionsAndTheirContradictions) {
  StatusOr<CliOptions> r = parse({"export", "in.gltf", "-o", "out", "--formats", "gltf", "--gltf-separate", "--no-draco",
                                  "--image-format", "webp", "--image-quality", "80", "--baseline", "vertex-color"});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r.value().write_vrml);
  EXPECT_TRUE(r.value().write_gltf);
  EXPECT_TRUE(r.value().gltf_separate);
  EXPECT_FALSE(r.value().draco);
  EXPECT_EQ(r.value().image_quality, 80);
  EXPECT_TRUE(r.value().baseline);
  expect_usage_error({"export", "in.gltf", "-o", "out", "--formats", "obj"}, "--formats takes");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--formats", "gltf", "--gzip"}, "--gzip applies to VRML");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--formats", "vrml", "--no-draco"}, "apply to glTF");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--no-draco", "--draco-speed", "3"}, "contradicts --no-draco");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--image-format", "webp"}, "VRML97 browsers read PNG and JPEG");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--image-quality", "50"}, "PNG is lossless");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--image-format", "jpeg", "--png-level", "3"}, "--png-level applies");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--baseline", "vertex-color", "--false-color", "luminance"}, "--baseline");
  expect_usage_error({"export", "in.gltf", "-o", "out", "--baseline", "textures"}, "--baseline takes");
}

namespace {

// How many times a program started during one export: LD_SHOW_AUXV makes the
// loader print the auxiliary vector (AT_EXECFN among it) at every start.
int program_starts(const std::string& env, const std::string& out) {
  std::string log = out + "/auxv.txt";
  std::string cmd = "env -u GLIBC_TUNABLES " + env + " LD_SHOW_AUXV=1 " + std::string(LUMITEX_BINARY) + " export " +
                    test::source_path("examples/spot_room/scene.gltf") + " -o " + out + "/o --quiet --formats gltf >" + log +
                    " 2>&1";
  int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << cmd << "\n" << test::slurp(log);
  std::string text = test::slurp(log);
  int n = 0;
  for (size_t at = text.find("AT_EXECFN:"); at != std::string::npos; at = text.find("AT_EXECFN:", at + 1)) ++n;
  return n;
}

}  // namespace

// cli/main.cpp runs lumitex once more with glibc.malloc.hugetlb=1 in
// GLIBC_TUNABLES (malloc on transparent huge pages), unless LUMITEX_HUGE_PAGES=0
// or the environment already names that tunable; the outputs are the same bytes.
TEST(Cli, RunsItselfOnceMoreWithHugePagesForMalloc) {
  std::string on = test::temp_dir("huge_pages_on"), off = test::temp_dir("huge_pages_off"),
              own = test::temp_dir("huge_pages_own");
  int starts_off = program_starts("LUMITEX_HUGE_PAGES=0", off);
  ASSERT_GE(starts_off, 1);
  EXPECT_EQ(program_starts("", on), starts_off + 1);
  EXPECT_EQ(program_starts("GLIBC_TUNABLES=glibc.malloc.hugetlb=0", own), starts_off);
  std::string a = test::slurp(on + "/o/scene.glb"), b = test::slurp(off + "/o/scene.glb");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

// Built into the plain suite only: under the sanitizers malloc is
// AddressSanitizer's, which has no mallopt settings to test.
#ifndef LUMITEX_SANITIZED
namespace {

// Page faults taken writing a fresh block of `mib` MiB, just after a block of
// that size was allocated, written and freed: the process's exit code (at most 255).
[[noreturn]] void exit_with_faults_on_a_second_block(size_t mib) {
  const size_t bytes = mib << 20;
  auto write_pages = [&](void* p) {
    for (size_t i = 0; i < bytes; i += 4096) static_cast<volatile char*>(p)[i] = 1;
  };
  void* a = std::malloc(bytes);
  write_pages(a);
  std::free(a);
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  void* b = std::malloc(bytes);
  write_pages(b);
  getrusage(RUSAGE_SELF, &after);
  std::free(b);
  const long faults = after.ru_minflt - before.ru_minflt;
  std::fprintf(stderr, "faults: %ld\n", faults);
  std::_Exit(int(std::min(faults, 255L)));
}

}  // namespace

// cli/main.cpp keeps freed memory in the process (cli/malloc_policy.h): a block
// freed and allocated again takes no page faults, a 24 MiB one or a 96 MiB one.
// Without the policy glibc maps a block this large on its own and unmaps it when
// freed, so the second one faults in every page again (at least 12 faults even
// on 2 MiB pages); so it does when the environment names the threshold, or
// mmap_max (which then keeps the default threshold). Each case runs in a
// freshly started process.
TEST(Cli, KeepsFreedMemoryForTheNextAllocation) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (size_t mib : {24, 96}) {
    SCOPED_TRACE(std::to_string(mib) + " MiB");
    EXPECT_EXIT(exit_with_faults_on_a_second_block(mib), [](int st) { return WIFEXITED(st) && WEXITSTATUS(st) >= 12; },
                "faults");
    EXPECT_EXIT(
        {
          if (!keep_freed_memory_for_reuse()) std::_Exit(254);
          exit_with_faults_on_a_second_block(mib);
        },
        [](int st) { return WIFEXITED(st) && WEXITSTATUS(st) <= 2; }, "faults");
    // What the user set stands (glibc read it at start; here the defaults).
    for (const char* own : {"glibc.malloc.mmap_threshold=131072", "glibc.malloc.mmap_max=65536"})
      EXPECT_EXIT(
          {
            setenv("GLIBC_TUNABLES", own, 1);
            keep_freed_memory_for_reuse();
            exit_with_faults_on_a_second_block(mib);
          },
          [](int st) { return WIFEXITED(st) && WEXITSTATUS(st) >= 12; }, "faults");
  }
}
#endif  // LUMITEX_SANITIZED
