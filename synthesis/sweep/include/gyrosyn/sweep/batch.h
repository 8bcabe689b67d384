// Batches of independent synthesis jobs (`gyrosyn batch`, docs/sweeps.md): a design study over
// many rotor variants or settings, one job file each. Every job runs as `gyrosyn synth --job F`
// would (reduce → synthesise → verify) and leaves its results in OUT/<name>/:
//   gains.{json,mat,csv,h}, verification.png   (successful jobs; see docs/formats.md)
//   job.toml                                    the job as run (every key; rotor path absolute)
//   result.csv                                  its row of the batch CSV (header + one row)
// and the batch as a whole OUT/batch.csv, one row per job in task order. Task t (1-based) is the
// t-th job of the list, which is also the Slurm array task id when the batch runs on a cluster.
//
// The batch CSV has the columns of a sweep CSV with `case,cases` replaced by `task,tasks,name`
// (the job file's name without extension), in the same number formats; only `seconds` changes
// from run to run (the wall time of the job's synthesis and verification, result files not
// included), so a batch run locally and one run as a Slurm array give the same file apart
// from that column.
//
// Errors: bad input (unreadable or invalid job files, two jobs with one name, a folder without
// jobs) throws std::invalid_argument naming the file and rule; a job whose computation fails is a
// row with status "failed" and its message, never an exception.
#pragma once

#include <string>
#include <vector>

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/sweep/sweep.h"

namespace gyrosyn::synthesis {

/// One job of a batch.
struct BatchJob {
  std::string name;  ///< the file name without its extension; unique in the batch
  std::string path;  ///< absolute
};

/// The jobs of `inputs` in order: a file is one job, a folder stands for its *.toml and *.json
/// files (not recursive), sorted by name. Throws std::invalid_argument for a path that does not
/// exist, a folder without job files, or two jobs with the same name.
std::vector<BatchJob> ListBatchJobs(const std::vector<std::string>& inputs);

/// One row of the batch CSV.
struct BatchRow {
  int task = 0;   ///< 1-based position in the batch
  int tasks = 0;  ///< jobs in the batch
  std::string name;
  SweepRow result;  ///< order … message as in a sweep row (case and cases unused)
};

/// The header, in column order: task, tasks, name, then SweepCsvColumns() without case, cases.
const std::vector<std::string>& BatchCsvColumns();
/// Header plus rows, in the sweep CSV's number formats.
std::string FormatBatchCsv(const std::vector<BatchRow>& rows);
/// Parses a batch CSV (every column required, any order); throws std::invalid_argument
/// "SOURCE:LINE: column 'gamma': …" on a malformed file.
std::vector<BatchRow> ParseBatchCsv(const std::string& text, const std::string& source);

/// OUT/<name> and OUT/<name>/result.csv.
std::string BatchJobDir(const std::string& out_dir, const BatchJob& job);
std::string BatchResultPath(const std::string& out_dir, const BatchJob& job);

/// Runs job `task` (1-based) of `jobs`: loads its file (std::invalid_argument when it is not a
/// valid job), runs it, writes OUT/<name>/{job.toml, result.csv} and, when it succeeded, the
/// gains files and plot. Returns its row; a failed computation or a failure to write the gains
/// files is a failed row. Throws std::runtime_error only when result.csv cannot be written.
BatchRow RunBatchJob(const std::vector<BatchJob>& jobs, int task, const std::string& out_dir);

/// The file a batch task writes its exit code to when it ends (Slurm runs): DIR/task-T.exit.
std::string BatchTaskStatusPath(const std::string& status_dir, int task);

/// A job without a result in OUT.
struct MissingTask {
  int task = 0;  ///< 1-based
  std::string name;
  std::string reason;  ///< from the task's exit code file when there is one
};
/// The batch's results found in OUT: the rows of the jobs that have a result.csv, in task order,
/// and the others. `status_dir` (may be empty) holds the tasks' exit code files. A result.csv that
/// is not this job's row (another task number, name or batch size: a folder reused for another
/// batch) throws std::invalid_argument naming it.
struct BatchCollection {
  std::vector<BatchRow> rows;
  std::vector<MissingTask> missing;
};
BatchCollection CollectBatchResults(const std::vector<BatchJob>& jobs, const std::string& out_dir,
                                    const std::string& status_dir = "");

}  // namespace gyrosyn::synthesis
