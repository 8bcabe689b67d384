// Option groups the subcommands share: the job file and the flags that override its keys.
//
// A flag of a job key takes its name and help text from the job key table (gyrosyn/jobs/job.h,
// JobKeys()); its text is read as the key's type and checked by the same rules as the job file's
// value, the message naming the flag ("command line: --grid: must be an integer ≥ 2 …, got 1").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gyrosyn/jobs/job.h"

namespace gyrosyn::cli {

class JobFlags {
 public:
  /// --job F: a job file (TOML, or JSON with the same keys).
  JobFlags& AddJobFile(CLI::App& sub);
  /// The flag of job key `key` (e.g. "synthesis.grid_points" → --grid); `flag` and `help`
  /// replace the table's when given.
  JobFlags& Add(CLI::App& sub, const std::string& key, const std::string& flag = "",
                const std::string& help = "");
  /// Add() for several keys with the table's flags.
  JobFlags& AddKeys(CLI::App& sub, const std::vector<std::string>& keys);

  /// The job file (or the defaults) with the given flags applied; validated. Throws
  /// std::invalid_argument naming the file/key or the flag.
  synthesis::JobSpec Load() const;
  /// True when the flag of `key` was given.
  bool Given(const std::string& key) const;
  const std::string& job_file() const { return job_file_; }

 private:
  struct Flag {
    std::string key, flag, text;
    bool boolean = false;
    bool value = false;  ///< boolean flags
    CLI::Option* option = nullptr;
  };
  std::string job_file_;
  std::vector<std::unique_ptr<Flag>> flags_;
};

/// --out DIR (default `dir`'s current value), with `what` saying what goes there.
void AddOutputDir(CLI::App& sub, std::string* dir, const std::string& what);

}  // namespace gyrosyn::cli
