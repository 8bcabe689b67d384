// Helpers shared by the end-to-end CLI tests: run the built `gyrosyn` (GYROSYN_EXECUTABLE) and
// capture its exit code and output; fresh per-process scratch folders.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace gyrosyn::cli_test {

struct RunResult {
  int code = -1;
  std::string output;  // stdout + stderr
};

/// Runs `gyrosyn ARGS` (with `env` assignments prefixed, e.g. "OMP_NUM_THREADS=1") through the
/// shell; `tag` names the temporary log file.
inline RunResult RunGyrosyn(const std::string& tag, const std::string& args,
                            const std::string& env = "") {
  namespace fs = std::filesystem;
  const fs::path log =
      fs::temp_directory_path() / ("gyrosyn_" + tag + "_" + std::to_string(::getpid()) + ".log");
  const std::string cmd =
      env + " '" + std::string(GYROSYN_EXECUTABLE) + "' " + args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::ostringstream s;
  s << in.rdbuf();
  r.output = s.str();
  fs::remove(log);
  return r;
}

/// An empty folder TMP/gyrosyn_TAG_PID_NAME (removed first if it exists).
inline std::filesystem::path TempDir(const std::string& tag, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() /
                       ("gyrosyn_" + tag + "_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// A fresh folder TMP/gyrosyn_TAG_PID_N (N counts per process), removed with the object.
class ScopedTempDir {
 public:
  explicit ScopedTempDir(const std::string& tag) {
    namespace fs = std::filesystem;
    static std::atomic<int> counter{0};
    path_ = (fs::temp_directory_path() / ("gyrosyn_" + tag + "_" + std::to_string(::getpid()) +
                                          "_" + std::to_string(counter++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScopedTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace gyrosyn::cli_test
