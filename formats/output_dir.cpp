#include "formats/output_dir.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>
#include <system_error>
#include <sys/stat.h>
#include <unistd.h>

namespace lumitex {

namespace fs = std::filesystem;

namespace {
std::mutex pending_mutex;
std::vector<std::pair<std::string, std::string>> pending;  // (temporary folder, created output folder or "")

void forget(const std::string& tmp) {
  std::lock_guard<std::mutex> l(pending_mutex);
  for (size_t i = 0; i < pending.size(); ++i)
    if (pending[i].first == tmp) { pending.erase(pending.begin() + i); return; }
}
}  // namespace

Status closed(std::ofstream& f, const std::string& path) {
  if (f.is_open()) {
    if (f) errno = 0;  // a failure from here on is the flush's or the close's
    f.close();
  }
  if (f) return Status();
  const int e = errno;
  return Status::error(path + ": cannot write" + (e ? std::string(": ") + std::strerror(e) : std::string()));
}

void remove_pending_outputs() {
  std::lock_guard<std::mutex> l(pending_mutex);
  std::error_code ec;
  for (const auto& p : pending) {
    fs::remove_all(p.first, ec);
    if (!p.second.empty() && fs::is_empty(p.second, ec)) fs::remove(p.second, ec);
  }
  pending.clear();
}

StatusOr<OutputDir> OutputDir::open(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return Status::error(dir + ": exists and is not a folder");
  bool existed = fs::exists(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) return Status::error(dir + ": cannot create the output folder: " + ec.message());
  OutputDir d;
  d.dir_ = dir;
  d.created_ = !existed;
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string tmp = (fs::path(dir) / (".lumitex-tmp-" + std::to_string(::getpid()) + "-" + std::to_string(attempt))).string();
    if (fs::create_directory(tmp, ec)) {
      d.tmp_ = tmp;
      std::lock_guard<std::mutex> l(pending_mutex);
      pending.emplace_back(tmp, d.created_ ? dir : std::string());
      return d;
    }
  }
  return Status::error(dir + ": cannot create a temporary folder for the outputs: " + ec.message());
}

OutputDir::OutputDir(OutputDir&& o) noexcept
    : dir_(std::move(o.dir_)), tmp_(std::move(o.tmp_)), names_(std::move(o.names_)), committed_(o.committed_),
      created_(o.created_) {
  o.tmp_.clear();
}

OutputDir::~OutputDir() {
  if (tmp_.empty()) return;
  forget(tmp_);
  std::error_code ec;
  fs::remove_all(tmp_, ec);
  // A failed run leaves no trace: not even the folder it created.
  if (!committed_ && created_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
}

std::string OutputDir::path_for(const std::string& name) {
  names_.push_back(name);
  return (fs::path(tmp_) / name).string();
}

std::string OutputDir::tmp_path(const std::string& name) const { return (fs::path(tmp_) / name).string(); }

std::string OutputDir::final_names(const std::string& message) const {
  const std::string from = (fs::path(tmp_) / "").string(), to = (fs::path(dir_) / "").string();
  std::string out = message;
  for (size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + to.size())) out.replace(at, from.size(), to);
  return out;
}

Status OutputDir::commit(const std::vector<std::string>& inputs) {
  std::error_code ec;
  // Each file is asked for its identity once: a scene with 10,000 textures and
  // 70 outputs made 0.7-2.8 M stat calls here (0.4-3 s) when every pair was
  // compared.
  std::set<std::pair<dev_t, ino_t>> input_ids;
  struct stat st;
  for (const std::string& in : inputs)
    if (::stat(in.c_str(), &st) == 0) input_ids.emplace(st.st_dev, st.st_ino);
  for (const std::string& n : names_) {
    fs::path target = fs::path(dir_) / n;
    if (::stat(target.c_str(), &st) == 0 && input_ids.count({st.st_dev, st.st_ino}))
      return Status::error(target.string() + " would overwrite an input file; choose another output folder");
  }
  for (const std::string& n : names_) {
    fs::rename(fs::path(tmp_) / n, fs::path(dir_) / n, ec);
    if (ec) return Status::error((fs::path(dir_) / n).string() + ": cannot move into place: " + ec.message());
  }
  committed_ = true;
  return Status();
}

}  // namespace lumitex
