// Outputs are written into a temporary folder inside the output folder and moved
// into place only when the whole export succeeded; a failed run leaves the
// output folder as it was.
#pragma once
#include <fstream>
#include <string>
#include <vector>

#include "exporter/status.h"

namespace lumitex {

// Closes a file written through `f` and says whether every byte reached it: a
// full disk (ENOSPC) or a file-size limit (EFBIG, with SIGXFSZ ignored) often
// shows only when the last buffer is flushed. The error names `path` and why.
Status closed(std::ofstream& f, const std::string& path);

// Removes the temporary folders of every OutputDir not yet committed (and output
// folders they created, if empty): what an interrupted run calls before exiting.
void remove_pending_outputs();

class OutputDir {
public:
  // Creates `dir` if needed and a fresh temporary folder inside it.
  static StatusOr<OutputDir> open(const std::string& dir);
  OutputDir(OutputDir&& o) noexcept;
  OutputDir& operator=(OutputDir&&) = delete;
  ~OutputDir();  // removes the temporary folder if commit() did not run

  // Path in the temporary folder for an output named `name`; remembered for commit().
  std::string path_for(const std::string& name);
  // Moves every file into the output folder, unless one of them would replace
  // one of `inputs` (then nothing moves).
  Status commit(const std::vector<std::string>& inputs);
  const std::string& dir() const { return dir_; }
  // Where an output named `name` is until commit() (path_for() must have named it).
  std::string tmp_path(const std::string& name) const;
  const std::vector<std::string>& names() const { return names_; }
  // `message` with paths in the temporary folder named as the outputs they
  // would have become (a user never sees the temporary folder).
  std::string final_names(const std::string& message) const;

private:
  OutputDir() = default;
  std::string dir_, tmp_;
  std::vector<std::string> names_;
  bool committed_ = false;
  bool created_ = false;  // the output folder did not exist before
};

}  // namespace lumitex
