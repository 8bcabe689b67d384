// The Slurm option group of `gyrosyn sweep` and `gyrosyn batch` (docs/sweeps.md, "Slurm"):
// --slurm, --slurm-option K=V (repeatable), --dry-run, and the submission both commands share —
// an array job and a merge job that runs after every task has ended (afterany), both written as
// sbatch scripts, then submitted with sbatch and reported.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gyrosyn/cluster/slurm.h"

namespace gyrosyn::cli {

class SlurmFlags {
 public:
  /// Adds --slurm, --slurm-option and --dry-run; `what` says what the array's tasks are.
  SlurmFlags& Add(CLI::App& sub, const std::string& what);
  bool enabled() const { return slurm_; }
  bool dry_run() const { return dry_run_; }
  /// Usage errors (std::invalid_argument): --dry-run or --slurm-option without --slurm, or a
  /// malformed or reserved --slurm-option.
  void Check() const;
  /// The parsed --slurm-option values (call Check() first).
  std::vector<cluster::SbatchOption> Options() const;

 private:
  bool slurm_ = false, dry_run_ = false;
  std::vector<std::string> options_;
};

/// The two scripts of a Slurm run and what to tell the user about them.
struct SlurmRun {
  std::string command;  ///< "sweep" or "batch", for the messages
  cluster::SlurmScript array, merge;
  std::string array_path, merge_path;  ///< where the scripts are written (absolute)
  std::string tasks_what;              ///< "shards" / "jobs", for the messages
  std::vector<std::string> results;    ///< lines saying where the results will appear
  std::string logs;                    ///< the logs folder
};

/// Builds both scripts' text (bad paths → std::invalid_argument, before anything is written),
/// calls `prepare` (the caller's folders and files), writes the scripts (atomically, executable),
/// and unless `dry_run` submits the array, then the merge with --dependency=afterany:<array id>,
/// and prints the job ids, where the results will appear and how to watch them (stdout).
/// Returns the exit code: 0, or 1 when sbatch fails (after the array was submitted, the message
/// says so and how to submit the merge by hand).
int WriteAndSubmit(const SlurmRun& run, bool dry_run, const std::function<void()>& prepare);

/// This executable's absolute path (the scripts call it; it must be reachable from the nodes).
std::string SelfExecutable();
/// `path` made absolute against the current folder (lexically normalised).
std::string AbsolutePath(const std::string& path);
/// The current folder.
std::string CurrentFolder();

}  // namespace gyrosyn::cli
