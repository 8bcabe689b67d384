// Output files, always written atomically: content goes to "<path>.tmp.<pid>" first and is
// renamed over <path> only when complete, so a failed run never leaves a truncated file.
// Errors (directory missing and not creatable, disk full) throw std::runtime_error.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace gyrosyn::synthesis {

/// Creates `dir` (and parents) if needed; throws std::runtime_error naming it on failure.
void EnsureDirectory(const std::string& dir);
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

/// Runs gnuplot on `script` (which must set its own output PNG via `png_path`): the script is
/// prefixed with "set terminal pngcairo/png size W,H; set output '<tmp>'" and the PNG renamed into
/// place on success. Returns false (with *error) when gnuplot is missing or fails — plots are
/// optional, numbers are not.
bool RenderGnuplotPng(const std::string& png_path, const std::string& script, std::string* error,
                      int width = 1000, int height = 650);

}  // namespace gyrosyn::synthesis
