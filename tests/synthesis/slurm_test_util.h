// Helpers of the Slurm tests (slurm_test.cpp with a real cluster, slurm_scripts_test.cpp without):
// files, shell commands, and comparing gyrosyn's CSVs apart from their `seconds` column.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_test_util.h"

namespace gyrosyn::slurm_test {

inline std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void Write(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

inline std::string Quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// A shell command's exit code and output (stdout + stderr), in the test's environment.
inline cli_test::RunResult Shell(const std::string& command) {
  cli_test::RunResult r;
  std::FILE* p = ::popen(("(" + command + ") 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// The fields of one CSV line as written (quotes kept); no field of gyrosyn's CSVs spans lines.
inline std::vector<std::string> RawFields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

/// The CSV with every field of the `seconds` column replaced by "-", all else byte for byte.
inline std::string WithoutSeconds(const std::string& csv) {
  const auto lines = Lines(csv);
  if (lines.empty()) return "";
  const auto header = RawFields(lines[0]);
  size_t col = header.size();
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "seconds") col = i;
  }
  EXPECT_LT(col, header.size()) << "no seconds column";
  std::string out;
  for (size_t k = 0; k < lines.size(); ++k) {
    auto f = RawFields(lines[k]);
    if (k > 0 && col < f.size()) {
      EXPECT_FALSE(f[col].empty()) << "a row without its seconds: " << lines[k];
      f[col] = "-";
    }
    for (size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

/// The header and the data lines of `csv` whose first field (case or task) satisfies `keep`.
inline std::string Rows(const std::string& csv, const std::function<bool(int)>& keep) {
  const auto lines = Lines(csv);
  if (lines.empty()) return "";
  std::string out = lines[0] + "\n";
  for (size_t k = 1; k < lines.size(); ++k) {
    if (keep(std::stoi(RawFields(lines[k])[0]))) out += lines[k] + "\n";
  }
  return out;
}

/// The line after the first line holding `marker` (leading blanks removed), e.g. the re-run
/// command of a merge summary.
inline std::string LineAfter(const std::string& text, const std::string& marker) {
  const auto lines = Lines(text);
  for (size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].find(marker) != std::string::npos) {
      const std::string& next = lines[i + 1];
      const size_t from = next.find_first_not_of(' ');
      return from == std::string::npos ? "" : next.substr(from);
    }
  }
  return "";
}

}  // namespace gyrosyn::slurm_test
