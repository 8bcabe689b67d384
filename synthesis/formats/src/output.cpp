#include "gyrosyn/formats/output.h"

#include <fcntl.h>
#include <matio.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gyrosyn::synthesis {
namespace fs = std::filesystem;

namespace {

std::string TempPathFor(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

// An existing target must be a regular file (or a symlink to one): renaming over a device node
// such as /dev/full would replace the device with a regular file.
void CheckTarget(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    throw std::invalid_argument(path + ": cannot write there: " +
                                (fs::is_directory(st) ? std::string("it is a directory")
                                                      : std::string("not a regular file (a device, "
                                                                    "pipe or socket)")));
  }
}

// Flushes a written file to the disk, so that a rename never commits data still in the cache.
bool SyncFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

// The FileSet open on this thread, if any: its files are renamed into place together.
thread_local FileSet* active_set = nullptr;

// Syncs tmp, renames it over path (or leaves that to the open FileSet); removes tmp and throws
// on failure.
void CommitTemp(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  if (!SyncFile(tmp)) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot flush '" + tmp + "' to disk: " + std::strerror(errno));
  }
  if (active_set != nullptr) {
    active_set->Defer(tmp, path);
    return;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot move '" + tmp + "' to '" + path + "': " + ec.message());
  }
}

void EnsureParent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) EnsureDirectory(parent.string());
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

FileSet::FileSet() : outer_(active_set) { active_set = this; }

FileSet::~FileSet() {
  if (active_set == this) active_set = outer_;
  std::error_code ec;
  for (const auto& [tmp, path] : pending_) fs::remove(tmp, ec);
}

void FileSet::Defer(const std::string& tmp, const std::string& path) {
  for (auto& entry : pending_) {
    if (entry.second == path) {  // written twice: the later content wins
      std::error_code ec;
      fs::remove(entry.first, ec);
      entry.first = tmp;
      return;
    }
  }
  pending_.emplace_back(tmp, path);
}

std::string FileSet::ReadPath(const std::string& path) const {
  for (const auto& [tmp, final_path] : pending_) {
    if (final_path == path) return tmp;
  }
  return path;
}

std::string FileSet::RewritePaths(std::string script) const {
  for (const auto& [tmp, path] : pending_) {
    for (const char q : {'\'', '"'}) {
      const std::string from = std::string(1, q) + path + q, to = std::string(1, q) + tmp + q;
      for (size_t at = script.find(from); at != std::string::npos; at = script.find(from, at)) {
        script.replace(at, from.size(), to);
        at += to.size();
      }
    }
  }
  return script;
}

std::vector<std::string> FileSet::Commit() {
  if (active_set == this) active_set = outer_;
  std::vector<std::string> written;
  std::error_code ec;
  for (size_t k = 0; k < pending_.size(); ++k) {
    const auto& [tmp, path] = pending_[k];
    fs::rename(tmp, path, ec);
    if (ec) {
      const std::string message = "cannot move '" + tmp + "' to '" + path + "': " + ec.message();
      pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(k));
      throw std::runtime_error(message);
    }
    written.push_back(path);
  }
  pending_.clear();
  // The renames themselves reach the disk with the folders' metadata.
  for (const std::string& path : written) {
    const fs::path parent = fs::path(path).parent_path();
    const int fd =
        ::open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
  }
  return written;
}

void RemoveStaleTemporaries(const std::string& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || !it->is_regular_file(ec)) continue;
    // "<name>.tmp.<pid>" or "<name>.tmp.<pid>.<ext>" (the plot renderer's temporaries).
    const std::string rest = name.substr(at + 5);
    const std::string digits = rest.substr(0, rest.find('.'));
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::strtol(digits.c_str(), nullptr, 10);
    if (pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;  // still running
    fs::remove(it->path(), ec);
  }
}

void EnsureDirectory(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw std::runtime_error("cannot create output directory '" + dir + "'" +
                             (ec ? ": " + ec.message() : std::string()));
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  CheckTarget(path);
  EnsureParent(path);
  const std::string tmp = TempPathFor(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("write to '" + tmp + "' failed (disk full?)");
    }
    out.close();
    if (out.fail()) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("closing '" + tmp + "' failed (disk full?)");
    }
  }
  CommitTemp(tmp, path);
}

void WriteJsonAtomic(const std::string& path, const nlohmann::json& value) {
  WriteFileAtomic(path, value.dump(2) + "\n");
}

nlohmann::json MatrixToJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json VectorToJson(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_array()) throw std::invalid_argument(what + ": expected a list of rows");
  const Eigen::Index rows = static_cast<Eigen::Index>(j.size());
  if (rows == 0) return Eigen::MatrixXd(0, 0);
  if (!j[0].is_array()) throw std::invalid_argument(what + ": row 1 is not a list");
  const Eigen::Index cols = static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const auto& row = j[static_cast<size_t>(r)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols) {
      throw std::invalid_argument(what + ": row " + std::to_string(r + 1) + " has " +
                                  (row.is_array() ? std::to_string(row.size()) : "no") +
                                  " entries, expected " + std::to_string(cols));
    }
    for (Eigen::Index c = 0; c < cols; ++c) {
      const auto& v = row[static_cast<size_t>(c)];
      if (!v.is_number()) {
        throw std::invalid_argument(what + ": entry (" + std::to_string(r + 1) + ", " +
                                    std::to_string(c + 1) + ") is not a number");
      }
      m(r, c) = v.get<double>();
      if (!std::isfinite(m(r, c))) {
        throw std::invalid_argument(what + ": entry (" + std::to_string(r + 1) + ", " +
                                    std::to_string(c + 1) + ") is not finite");
      }
    }
  }
  return m;
}

void WriteMatFile(const std::string& path, const std::map<std::string, Eigen::MatrixXd>& vars) {
  CheckTarget(path);
  EnsureParent(path);
  const std::string tmp = TempPathFor(path);
  mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) throw std::runtime_error("cannot create MAT file '" + tmp + "'");
  bool ok = true;
  std::string failed;
  for (const auto& [name, value] : vars) {
    size_t dims[2] = {static_cast<size_t>(value.rows()), static_cast<size_t>(value.cols())};
    Eigen::MatrixXd column_major = value;  // Eigen's default storage is column-major, as MATLAB's
    matvar_t* var =
        Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, column_major.data(), 0);
    if (var == nullptr || Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) {
      ok = false;
      failed = name;
    }
    if (var != nullptr) Mat_VarFree(var);
    if (!ok) break;
  }
  // Mat_Close writes the buffered rest: its failure (disk full) leaves a truncated file.
  if (Mat_Close(mat) != 0 && ok) {
    ok = false;
    failed = "(closing the file)";
  }
  if (!ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write variable '" + failed + "' to MAT file '" + path + "'");
  }
  CommitTemp(tmp, path);
}

void WriteCsvAtomic(const std::string& path, const std::vector<std::string>& header,
                    const std::vector<std::vector<double>>& rows) {
  std::ostringstream out;
  for (size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  out << "\n";
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << FormatDouble(row[i]);
    out << "\n";
  }
  WriteFileAtomic(path, out.str());
}

// A gnuplot child started on a script: its PNG, script and log under temporary names.
struct PlotBatch::Pending {
  pid_t pid = -1;
  std::string png_path, tmp_png, tmp_script, tmp_log;
};

namespace {

using PendingPlot = PlotBatch::Pending;

thread_local PlotBatch* active_batch = nullptr;

// Writes the script and forks gnuplot on it; false (with *error) if it cannot start.
bool StartGnuplot(const std::string& png_path, const std::string& script, int width, int height,
                  PendingPlot* plot, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  try {
    CheckTarget(png_path);
    EnsureParent(png_path);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  plot->png_path = png_path;
  plot->tmp_png = TempPathFor(png_path) + ".png";
  plot->tmp_script = TempPathFor(png_path) + ".gp";
  plot->tmp_log = TempPathFor(png_path) + ".log";
  {
    std::ofstream out(plot->tmp_script);
    if (!out) return fail("cannot write gnuplot script '" + plot->tmp_script + "'");
    out << "set terminal pngcairo size " << width << "," << height << " enhanced font 'Sans,10'\n"
        << "set output '" << plot->tmp_png << "'\n"
        << (active_set != nullptr ? active_set->RewritePaths(script) : script)
        << "\nunset output\n";
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    std::error_code ec;
    fs::remove(plot->tmp_script, ec);
    return fail("fork failed");
  }
  if (pid == 0) {
    // Child: gnuplot's messages go to a log that is shown only when something breaks.
    std::FILE* log = std::fopen(plot->tmp_log.c_str(), "w");
    if (log) {
      ::dup2(fileno(log), STDOUT_FILENO);
      ::dup2(fileno(log), STDERR_FILENO);
    }
    ::execlp("gnuplot", "gnuplot", plot->tmp_script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  plot->pid = pid;
  return true;
}

// Waits for the child, removes the script and log, and commits the PNG (renamed into place, or
// handed to the open FileSet; with `commit` false it is removed); false (with *error) when
// gnuplot failed.
bool FinishGnuplot(PendingPlot* plot, std::string* error, bool commit = true) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  int status = 0;
  while (::waitpid(plot->pid, &status, 0) < 0 && errno == EINTR) {
  }
  plot->pid = -1;
  std::error_code ec;
  fs::remove(plot->tmp_script, ec);
  if (!commit) {
    fs::remove(plot->tmp_log, ec);
    fs::remove(plot->tmp_png, ec);
    return false;
  }
  std::string messages;
  {
    std::ifstream in(plot->tmp_log);
    std::string line, last;
    while (std::getline(in, line)) {
      if (!line.empty() && line.find_first_not_of(" ^") != std::string::npos) last = line;
    }
    messages = last;
  }
  fs::remove(plot->tmp_log, ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(plot->tmp_png)) {
    fs::remove(plot->tmp_png, ec);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return fail("gnuplot not found on PATH");
    return fail("gnuplot failed on the plot script for '" + plot->png_path + "'" +
                (messages.empty() ? std::string() : ": " + messages));
  }
  try {
    CommitTemp(plot->tmp_png, plot->png_path);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return true;
}

}  // namespace

PlotBatch::PlotBatch() : outer_(active_batch) { active_batch = this; }

PlotBatch::~PlotBatch() {
  if (active_batch == this) active_batch = outer_;
  for (Pending& plot : pending_) {
    if (plot.pid < 0) continue;
    // Not finished (an exception on the way): the child is reaped and nothing of it stays.
    std::string ignored;
    FinishGnuplot(&plot, &ignored, /*commit=*/false);
  }
}

std::vector<std::pair<std::string, std::string>> PlotBatch::Finish() {
  if (active_batch == this) active_batch = outer_;
  std::vector<std::pair<std::string, std::string>> failed = std::move(failed_);
  failed_.clear();
  for (Pending& plot : pending_) {
    std::string error;
    if (!FinishGnuplot(&plot, &error)) failed.emplace_back(plot.png_path, error);
  }
  pending_.clear();
  return failed;
}

bool RenderGnuplotPng(const std::string& png_path, const std::string& script, std::string* error,
                      int width, int height) {
  PendingPlot plot;
  if (active_batch != nullptr) {
    std::string why;
    if (!StartGnuplot(png_path, script, width, height, &plot, &why)) {
      active_batch->failed_.emplace_back(png_path, why);
    } else {
      active_batch->pending_.push_back(plot);
    }
    return true;
  }
  if (!StartGnuplot(png_path, script, width, height, &plot, error)) return false;
  return FinishGnuplot(&plot, error);
}

}  // namespace gyrosyn::synthesis
