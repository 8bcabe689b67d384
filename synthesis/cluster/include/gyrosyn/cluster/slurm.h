// Slurm batch scripts and their submission (docs/sweeps.md, "Slurm"): an array job whose task t
// (1 ≤ t ≤ N, Slurm's SLURM_ARRAY_TASK_ID) runs one command line, and a follow-up job that runs
// once every task has ended, whatever the tasks' exit codes (`--dependency=afterany:ID`), so that
// it can report what is missing. Both are plain bash scripts with #SBATCH lines that users can
// read and resubmit with `sbatch` by hand (e.g. only some tasks: `sbatch --array=2,5 F`).
//
// This library knows bash quoting and sbatch, nothing of what the tasks compute: the commands
// come from the caller.
//
// Errors: bad user input (a malformed or reserved --slurm-option) throws std::invalid_argument
// naming `where` and the rule; sbatch that cannot be started or that refuses a script throws
// std::runtime_error with sbatch's own message.
#pragma once

#include <string>
#include <vector>

namespace gyrosyn::cluster {

/// One `#SBATCH --KEY=VALUE` line (or `#SBATCH --KEY` for flags such as `hold`).
struct SbatchOption {
  std::string key;  ///< long option name without the dashes, e.g. "partition"
  std::string value;
  bool has_value = false;
  /// "#SBATCH --partition=short" (the value is written as given: sbatch reads it literally).
  std::string Line() const;
};

/// Parses `--slurm-option` text "KEY=VALUE" or "KEY" (a leading "--" is accepted). KEY must be a
/// long sbatch option name (≥ 2 of [A-Za-z0-9-], starting with a letter); VALUE must not hold a
/// line break. The options every gyrosyn script sets itself are refused, naming what to use
/// instead: array, dependency, cpus-per-task, output, error, chdir, parsable, wrap, and their
/// one-letter forms. Throws std::invalid_argument "WHERE: rule, got 'TEXT'".
SbatchOption ParseSbatchOption(const std::string& text, const std::string& where);

/// `text` as one bash word that expands to exactly `text` ('…', with ' written as '\'').
std::string ShellQuote(const std::string& text);

/// One bash word of a script's command line: `text` quoted, except that "{task}" expands to the
/// array task id ("$task") and "{cpus}" to the task's CPU count ("${SLURM_CPUS_PER_TASK:-N}").
std::string ShellWord(const std::string& text, int cpus_per_task = 1);

/// An sbatch script. With array_size N > 0 it is an array job (`--array=1-N`) and every word
/// may use {task} (see ShellWord); with 0 a single job.
struct SlurmScript {
  std::vector<std::string> comment;  ///< lines of the header comment (without "# ")
  std::string job_name;
  int array_size = 0;
  int cpus_per_task = 1;  ///< ≥ 1
  std::string log;        ///< --output (stdout and stderr), absolute; "%a" = the task id
  std::string workdir;    ///< --chdir, absolute
  std::vector<SbatchOption> options;      ///< the user's, after the script's own lines
  std::vector<std::string> remove_first;  ///< files deleted before the command runs (words)
  std::vector<std::string> command;       ///< the command line (words)
  /// Non-empty: a file (word) that receives the command's exit code when it ends (a task that
  /// is cancelled or killed writes none).
  std::string status_file;

  /// The script text (bash; `set -u`; exits with the command's exit code).
  std::string Text() const;
};

/// Runs `sbatch --parsable ARGS… SCRIPT` and returns the job id (the text before any ";cluster"
/// suffix). Throws std::runtime_error "sbatch …: MESSAGE" when sbatch cannot be started (not on
/// PATH: Slurm's client commands are not installed here) or exits non-zero.
std::string SubmitSbatch(const std::string& script, const std::vector<std::string>& args = {});

/// The two submissions as one shell line a user can paste, e.g. to re-run tasks 2 and 5:
///   id=$(sbatch --parsable --array=2,5 'A.sbatch') && sbatch --dependency=afterany:${id%%;*}
///   'M.sbatch'
/// (`array_list` empty: the script's own --array).
std::string SubmitCommandLine(const std::string& array_script, const std::string& after_script,
                              const std::string& array_list = "");

/// Sorted task numbers as an sbatch --array list: {1,2,3,5} → "1-3,5".
std::string ArrayList(std::vector<int> tasks);

}  // namespace gyrosyn::cluster
