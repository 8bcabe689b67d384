#include "gyrosyn/formats/output.h"

#include <matio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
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

// Renames tmp over path; removes tmp and throws on failure.
void CommitTemp(const std::string& tmp, const std::string& path) {
  std::error_code ec;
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
  Mat_Close(mat);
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

bool RenderGnuplotPng(const std::string& png_path, const std::string& script, std::string* error,
                      int width, int height) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  try {
    EnsureParent(png_path);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  const std::string tmp_png = TempPathFor(png_path) + ".png";
  const std::string tmp_script = TempPathFor(png_path) + ".gp";
  const std::string tmp_log = TempPathFor(png_path) + ".log";
  {
    std::ofstream out(tmp_script);
    if (!out) return fail("cannot write gnuplot script '" + tmp_script + "'");
    out << "set terminal pngcairo size " << width << "," << height << " enhanced font 'Sans,10'\n"
        << "set output '" << tmp_png << "'\n"
        << script << "\nunset output\n";
  }
  const pid_t pid = ::fork();
  if (pid < 0) return fail("fork failed");
  if (pid == 0) {
    // Child: gnuplot's messages go to a log that is shown only when something breaks.
    std::FILE* log = std::fopen(tmp_log.c_str(), "w");
    if (log) {
      ::dup2(fileno(log), STDOUT_FILENO);
      ::dup2(fileno(log), STDERR_FILENO);
    }
    ::execlp("gnuplot", "gnuplot", tmp_script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::error_code ec;
  fs::remove(tmp_script, ec);
  std::string messages;
  {
    std::ifstream in(tmp_log);
    std::string line, last;
    while (std::getline(in, line)) {
      if (!line.empty() && line.find_first_not_of(" ^") != std::string::npos) last = line;
    }
    messages = last;
  }
  fs::remove(tmp_log, ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(tmp_png)) {
    fs::remove(tmp_png, ec);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return fail("gnuplot not found on PATH");
    return fail("gnuplot failed on the plot script for '" + png_path + "'" +
                (messages.empty() ? std::string() : ": " + messages));
  }
  try {
    CommitTemp(tmp_png, png_path);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return true;
}

}  // namespace gyrosyn::synthesis
