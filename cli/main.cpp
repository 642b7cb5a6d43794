// lumitex's command line: argv into settings, the job's status into an exit code.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>

#include <pthread.h>
#include <unistd.h>

#include "cli/malloc_policy.h"
#include "cli/options.h"
#include "formats/export_job.h"
#include "formats/output_dir.h"
#include "formats/measure_job.h"
#include "formats/tonemap_job.h"

namespace {

// SIGINT, SIGTERM and SIGHUP are blocked in every thread and taken by one thread
// with sigwait(), so the cleanup runs in an ordinary context: the outputs not yet
// moved into place are removed and the folder is left as it was.
void handle_interrupts() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);  // before any worker thread exists
  // A file-size limit (ulimit -f) makes write() fail with EFBIG instead of
  // killing the process: the writers then report it and nothing is left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  std::thread([set] {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) return;
    lumitex::remove_pending_outputs();
    const char msg[] = "lumitex: interrupted; nothing written\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(128 + sig);
  }).detach();
}

// An export touches gigabytes of fresh memory, and with 4 KiB pages the faults
// alone were a third of reading the paper-scale scene's 10,000 textures
// (docs/BENCHMARKS.md, "Huge pages"). glibc (2.35 on) backs malloc with
// transparent huge pages when the tunable glibc.malloc.hugetlb=1 is set, and it
// reads tunables only when a program starts. So lumitex runs itself again once,
// with the tunable added to GLIBC_TUNABLES, unless the environment already
// names it (the user's choice stands) or LUMITEX_HUGE_PAGES=0. Where the exec
// fails, the run goes on with ordinary pages. The outputs are the same bytes.
void use_huge_pages(char** argv) {
  const char* off = std::getenv("LUMITEX_HUGE_PAGES");
  if (off != nullptr && std::strcmp(off, "0") == 0) return;
  const char* old = std::getenv("GLIBC_TUNABLES");
  std::string tunables = old != nullptr ? old : "";
  if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;
  std::string with = tunables.empty() ? "glibc.malloc.hugetlb=1" : tunables + ":glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", with.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  if (old != nullptr) setenv("GLIBC_TUNABLES", old, 1);  // the exec failed: as it was
  else unsetenv("GLIBC_TUNABLES");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace lumitex;
  StatusOr<CliOptions> parsed = parse_command_line(argc, argv);
  if (!parsed.ok()) {
    std::cerr << "lumitex: " << parsed.status().message() << "\n";
    return kExitUsage;
  }
  const CliOptions& o = parsed.value();
  if (o.help) { std::cout << help_text(); return kExitOk; }
  if (o.version) { std::cout << "lumitex 0.1.0\n"; return kExitOk; }
  use_huge_pages(argv);  // before any thread exists
  keep_freed_memory_for_reuse();
  handle_interrupts();

  if (o.command == "tonemap") {
    TonemapJob tj;
    tj.input = o.input;
    tj.like_report = o.like_report;
    tj.output = o.output;
    tj.scale = o.tonemap_scale;
    if (!o.quiet) tj.log = [](const std::string& line) { std::cerr << "lumitex: wrote " << line << "\n"; };
    TonemapOutcome t = run_tonemap(tj);
    if (!t.status.ok()) {
      std::cerr << "lumitex: error: " << t.status.message() << "\n";
      return t.output_failure ? kExitOutput : kExitInput;
    }
    return kExitOk;
  }

  if (o.command == "measure") {
    MeasureJob mj;
    mj.input = o.input;
    mj.output_dir = o.output;
    mj.samples = size_t(o.measure_samples);
    mj.lights_json = o.lights_json;
    mj.json_out = o.json_out;
    mj.surface_tolerance_m = o.measure_surface_tolerance;
    mj.read.allow_outside_uris = o.allow_outside_uris;
    if (!o.quiet) mj.log = [](const std::string& line) { std::cerr << "lumitex: " << line << "\n"; };
    MeasureOutcome m = run_measure(mj);
    if (!m.status.ok()) {
      std::cerr << "lumitex: error: " << m.status.message() << "\n";
      return m.output_failure ? kExitOutput : kExitInput;
    }
    std::cout << m.table;
    return kExitOk;
  }

  ExportJob job;
  job.input = o.input;
  job.output_dir = o.output;
  job.settings = o.settings;
  job.false_color_table_path = o.false_color_table_path;
  if (o.png_level_given) job.png_level = o.png_level;
  job.image.format = o.image_format == "jpeg" ? ImageFormat::Jpeg : o.image_format == "webp" ? ImageFormat::Webp : ImageFormat::Png;
  if (o.image_quality > 0) job.image.quality = o.image_quality;
  job.write_vrml = o.write_vrml;
  job.write_gltf = o.write_gltf;
  job.vrml.gzip = o.gzip;
  job.gltf.separate = o.gltf_separate;
  job.gltf.draco = o.draco;
  job.gltf.draco_speed = o.draco_speed;
  job.gltf.position_bits = o.draco_position_bits;
  job.gltf.uv_bits = o.draco_uv_bits;
  job.baseline = o.baseline;
  job.lightmap_scene = o.lightmap_scene;
  job.read.allow_outside_uris = o.allow_outside_uris;
  job.read.max_memory_bytes = uint64_t(o.max_memory_gib * double(uint64_t(1) << 30));
  if (!o.quiet) job.log = [](const std::string& line) { std::cerr << "lumitex: " << line << "\n"; };
  ExportOutcome r = run_export(job);
  for (const std::string& w : r.warnings) std::cerr << "lumitex: warning: " << w << "\n";
  if (!r.status.ok()) {
    std::cerr << "lumitex: error: " << r.status.message() << "\n";
    return r.failure == JobFailure::Output ? kExitOutput : kExitInput;
  }
  if (!o.quiet)
    for (const std::string& f : r.written) std::cerr << "lumitex: wrote " << o.output << "/" << f << "\n";
  return kExitOk;
}
