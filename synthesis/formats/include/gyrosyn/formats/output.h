// Output files, always written atomically: content goes to "<path>.tmp.<pid>" first and is
// renamed over <path> only when complete, so a failed run never leaves a truncated file.
// Errors (directory missing and not creatable, disk full) throw std::runtime_error.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace gyrosyn::synthesis {

/// Creates `dir` (and parents) if needed; throws std::runtime_error naming it on failure.
void EnsureDirectory(const std::string& dir);

/// Removes "<name>.tmp.<pid>[.ext]" files in `dir` left by gyrosyn processes that no longer run
/// (a kill -9 between write and rename). Commands call it when they start writing a folder.
void RemoveStaleTemporaries(const std::string& dir);

/// A set of files that appear together or not at all. While a FileSet is open on a thread, every
/// writer below writes and syncs its file under its temporary name but does not rename it;
/// Commit() renames them all (only renames: no write can fail in between) and syncs the folders.
/// A FileSet destroyed without Commit() — an exception, a failed write — removes its temporaries
/// and leaves every earlier file untouched. An existing target that is not a regular file (a
/// device such as /dev/full, a directory) is refused with std::invalid_argument.
class FileSet {
 public:
  FileSet();
  ~FileSet();
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;
  /// Renames the files into place; returns their paths. Throws std::runtime_error.
  std::vector<std::string> Commit();
  /// Used by the writers: `tmp` is complete and synced, to be renamed to `path`.
  void Defer(const std::string& tmp, const std::string& path);
  /// Where the content of `path` is now (its temporary while pending, else `path`).
  std::string ReadPath(const std::string& path) const;
  /// `script` with every quoted pending path replaced by its temporary (plots read the CSVs of
  /// the same set before it is committed).
  std::string RewritePaths(std::string script) const;

 private:
  FileSet* outer_;
  std::vector<std::pair<std::string, std::string>> pending_;
};
/// Writes `content` to `path` atomically.
void WriteFileAtomic(const std::string& path, const std::string& content);
/// Pretty-printed JSON (2-space indent, full double precision), atomically.
void WriteJsonAtomic(const std::string& path, const nlohmann::json& value);
/// Row-major nested list [[row0…], [row1…]] of a matrix (a vector → flat list).
nlohmann::json MatrixToJson(const Eigen::MatrixXd& m);
nlohmann::json VectorToJson(const Eigen::VectorXd& v);
/// Parses a row-major nested list; throws std::invalid_argument naming `what` on a bad shape.
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& what);

/// MATLAB v5 .mat file (Octave `load` reads it) with the given double matrices, atomically.
void WriteMatFile(const std::string& path, const std::map<std::string, Eigen::MatrixXd>& vars);

/// CSV with a header row; values at full precision ("%.17g"), atomically.
void WriteCsvAtomic(const std::string& path, const std::vector<std::string>& header,
                    const std::vector<std::vector<double>>& rows);

/// Plots rendered side by side. While a PlotBatch is open on a thread, RenderGnuplotPng starts
/// its gnuplot and returns true at once; Finish() waits for them all, renames each PNG into place
/// (or hands it to the open FileSet) and returns (PNG path, error) for every plot that failed.
/// Scripts are written when the plot starts, so the files a plot reads must exist by then. A
/// batch destroyed without Finish() (an exception on the way) reaps its children and removes
/// their temporaries: no PNG of it appears.
class PlotBatch {
 public:
  PlotBatch();
  ~PlotBatch();
  PlotBatch(const PlotBatch&) = delete;
  PlotBatch& operator=(const PlotBatch&) = delete;
  std::vector<std::pair<std::string, std::string>> Finish();
  /// One started gnuplot (defined in output.cpp; opaque here).
  struct Pending;

 private:
  friend bool RenderGnuplotPng(const std::string&, const std::string&, std::string*, int, int);
  PlotBatch* outer_;
  std::vector<Pending> pending_;
  std::vector<std::pair<std::string, std::string>> failed_;
};

/// Runs gnuplot on `script` (which must set its own output PNG via `png_path`): the script is
/// prefixed with "set terminal pngcairo/png size W,H; set output '<tmp>'" and the PNG renamed into
/// place on success. Returns false (with *error) when gnuplot is missing or fails — plots are
/// optional, numbers are not. Inside an open PlotBatch it only starts gnuplot (see there).
bool RenderGnuplotPng(const std::string& png_path, const std::string& script, std::string* error,
                      int width = 1000, int height = 650);

}  // namespace gyrosyn::synthesis
