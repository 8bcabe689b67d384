// gyrosyn batch: a batch of independent synthesis jobs (a design study: many rotor variants or
// settings, one job file each), run here on a thread pool or as a Slurm array with one task per
// job; every job's results in OUT/<name>/, the batch as OUT/batch.csv. See gyrosyn/sweep/batch.h
// for the files, docs/sweeps.md for users.
//
// Its own command rather than a mode of `synth`: synth runs one job into one folder and exits
// with that job's status, while a batch needs a list of jobs, per-job folders, a table over all
// of them and a report of the jobs that failed or never ran — the same shape as a sweep, run the
// same way (locally, or --slurm with a merge job).
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "command.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/sweep/batch.h"
#include "gyrosyn/synthesis/number_text.h"
#include "slurm_flags.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;
namespace fs = std::filesystem;

[[noreturn]] void Usage(const std::string& flag, const std::string& rule) {
  throw std::invalid_argument("command line: " + flag + ": " + rule);
}

std::string ProgressLine(const BatchRow& b, int finished, int total) {
  const SweepRow& r = b.result;
  std::string line = "[" + std::to_string(finished) + "/" + std::to_string(total) + "] " + b.name +
                     " (" + r.Label() + "): ";
  if (r.ok()) {
    line += "γ = " + FormatNumber("%.10g", r.gamma) + " (bound " +
            FormatNumber("%.10g", r.gamma_lower_bound) + ", gap " +
            FormatNumber("%.3f", r.gap_percent) + " %)";
    if (r.full_stable == 0) line += ", FULL MODEL UNSTABLE (spillover)";
  } else {
    line += "FAILED: " + r.message;
  }
  return line + " (" + FormatNumber("%.1f", r.seconds) + " s)";
}

class BatchCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.footer(
        "Each job runs as `gyrosyn synth --job F` would (reduce, synthesise, verify) into "
        "OUT/<name>/ (gains.*, verification.png, job.toml, result.csv), <name> being the job "
        "file's name without extension; OUT/batch.csv has one row per job in task order (task t = "
        "the t-th job; folders are expanded to their *.toml and *.json files, sorted). Exit 0: "
        "every job succeeded; 1: a job failed or has no result; 2: bad input (every job file is "
        "checked before any job runs).\n"
        "Slurm: --slurm writes an array job (task t runs job t) and a merge job that runs after "
        "every task has ended and writes OUT/batch.csv and OUT/batch-summary.txt, naming the jobs "
        "without a result (docs/sweeps.md).");
    sub.add_option("jobs", inputs_, "Job files (TOML or JSON) and folders of job files")
        ->required();
    sub.add_option("--out", out_, "Output folder: OUT/<name>/ per job and OUT/batch.csv")
        ->capture_default_str();
    jobs_opt_ = sub.add_option("--jobs", jobs_,
                               "Jobs run at once, here (default: number of cores, at most the "
                               "number of jobs)");
    slurm_.Add(sub, "one task per job");
    task_opt_ = sub.add_option("--task", task_,
                               "Run only job T (1-based) into OUT/<name>/ (what array task T "
                               "runs)");
    sub.add_flag("--collect", collect_,
                 "Write OUT/batch.csv from the results in OUT, naming the jobs without one (what "
                 "the merge job runs)");
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2), checked before any job runs ---
    slurm_.Check();
    if (out_.empty()) Usage("--out", "must be a non-empty folder");
    const bool task_mode = task_opt_->count() > 0;
    if (slurm_.enabled() + task_mode + collect_ > 1) {
      Usage(slurm_.enabled() ? "--slurm" : "--task",
            "--slurm, --task and --collect exclude each other");
    }
    if (jobs_opt_->count() && jobs_ < 1) {
      Usage("--jobs", "must be an integer ≥ 1, got " + std::to_string(jobs_));
    }
    if (jobs_opt_->count() && (slurm_.enabled() || task_mode || collect_)) {
      Usage("--jobs", "only for a batch run here (a Slurm task runs one job on one CPU)");
    }
    const std::vector<BatchJob> jobs = ListBatchJobs(inputs_);
    const int n = static_cast<int>(jobs.size());
    if (task_mode && (task_ < 1 || task_ > n)) {
      Usage("--task", "must be an integer in [1, " + std::to_string(n) + "] (the batch has " +
                          std::to_string(n) + " job" + (n == 1 ? "" : "s") + "), got " +
                          std::to_string(task_));
    }
    if (collect_) return Collect(jobs);
    if (task_mode) {
      Check(jobs[task_ - 1]);
      const BatchRow row = RunBatchJob(jobs, task_, out_);
      std::cerr << "gyrosyn batch: " << ProgressLine(row, 1, 1) << "\n";
      std::cerr << "gyrosyn batch: wrote " << BatchResultPath(out_, jobs[task_ - 1]) << "\n";
      return row.result.ok() ? kExitOk : kExitFailed;
    }
    for (const auto& job : jobs) Check(job);
    if (slurm_.enabled()) return SubmitSlurm(jobs);
    return RunHere(jobs);
  }

 private:
  /// Bad input of one job, before anything runs: its keys, its rotor file, r for that rotor.
  static void Check(const BatchJob& job) {
    const JobSpec spec = LoadJobFile(job.path);
    const model::RotorSpec rotor_spec = model::LoadRotorSpecOrDefault(spec.rotor);
    const model::RotorModel rotor = model::AssembleRotor(rotor_spec);
    CheckJobForRotor(spec, rotor, " (rotor '" + rotor_spec.name + "')");
  }

  int RunHere(const std::vector<BatchJob>& jobs) {
    const int n = static_cast<int>(jobs.size());
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    const int threads = std::max(1, std::min(jobs_opt_->count() ? jobs_ : (hw > 0 ? hw : 1), n));
    std::cerr << "gyrosyn batch: " << n << " job" << (n == 1 ? "" : "s") << ", " << threads
              << " at once, results in " << out_ << "/\n";
    EnsureDirectory(out_);
    std::vector<BatchRow> rows(n);
    std::atomic<int> next{0};
    std::mutex mutex;
    int finished = 0;
    std::string error;  // a result file that could not be written
    auto worker = [&]() {
      for (int k = next++; k < n; k = next++) {
        BatchRow row;
        try {
          row = RunBatchJob(jobs, k + 1, out_);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(mutex);
          if (error.empty()) error = e.what();
          continue;
        }
        std::lock_guard<std::mutex> lock(mutex);
        rows[k] = row;
        std::cerr << "gyrosyn batch: " << ProgressLine(row, ++finished, n) << std::endl;
      }
    };
    if (threads == 1) {
      worker();
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
      for (auto& t : pool) t.join();
    }
    if (!error.empty()) throw std::runtime_error(error);
    return Finish(rows, {});
  }

  int Collect(const std::vector<BatchJob>& jobs) {
    const BatchCollection got = CollectBatchResults(jobs, out_, StatusDir());
    Say("gyrosyn batch: collected " + std::to_string(got.rows.size()) + " of " +
        std::to_string(jobs.size()) + " job results in " + out_ + "\n");
    return Finish(got.rows, got.missing);
  }

  int Finish(const std::vector<BatchRow>& rows, const std::vector<MissingTask>& missing) {
    const std::string csv = out_ + "/batch.csv";
    WriteFileAtomic(csv, FormatBatchCsv(rows));
    Say("gyrosyn batch: wrote " + csv + " (" + std::to_string(rows.size()) +
        (rows.size() == 1 ? " row" : " rows") + ")\n");
    int failed = 0, unstable = 0;
    for (const auto& r : rows) {
      if (!r.result.ok()) ++failed;
      if (r.result.ok() && r.result.full_stable == 0) ++unstable;
    }
    const std::string of = " of " + std::to_string(rows.size());
    if (unstable > 0) {
      Say("gyrosyn batch: warning: the full-model closed loop is UNSTABLE in " +
          std::to_string(unstable) + of + " jobs (spillover; column full_stable):\n");
      for (const auto& r : rows) {
        if (r.result.ok() && r.result.full_stable == 0) Say("  " + r.name + "\n");
      }
    }
    int code = kExitOk;
    if (failed > 0) {
      Say("gyrosyn batch: failed: " + std::to_string(failed) + of +
          " jobs failed (status failed, see column message):\n");
      for (const auto& r : rows) {
        if (!r.result.ok()) {
          Say("  task " + std::to_string(r.task) + " " + r.name + ": " + r.result.message + "\n");
        }
      }
      code = kExitFailed;
    }
    if (!missing.empty()) {
      code = kExitFailed;
      std::vector<int> tasks;
      Say("gyrosyn batch: missing: " + std::to_string(missing.size()) + " of " +
          std::to_string(rows.size() + missing.size()) + " jobs have no result:\n");
      for (const MissingTask& m : missing) {
        tasks.push_back(m.task);
        Say("  task " + std::to_string(m.task) + " " + m.name + ": " + m.reason + "; log " +
            SlurmDir() + "/logs/job-" + std::to_string(m.task) + ".log\n");
      }
      Say("gyrosyn batch: re-run only those jobs (this merge then runs again):\n  " +
          cluster::SubmitCommandLine(SlurmDir() + "/batch-array.sbatch",
                                     SlurmDir() + "/batch-merge.sbatch",
                                     cluster::ArrayList(tasks)) +
          "\n");
    } else if (failed == 0) {
      Say("gyrosyn batch: every job succeeded\n");
    }
    const std::string summary = out_ + "/batch-summary.txt";
    WriteFileAtomic(summary, report_);
    std::cerr << "gyrosyn batch: wrote " << summary << "\n";
    return code;
  }

  int SubmitSlurm(const std::vector<BatchJob>& jobs) {
    const int n = static_cast<int>(jobs.size());
    const std::string out = AbsolutePath(out_);
    const std::string dir = out + "/slurm", logs = dir + "/logs", status = dir + "/status";
    std::vector<std::string> batch = {SelfExecutable(), "batch"};
    for (const auto& job : jobs) batch.push_back(job.path);
    batch.push_back("--out");
    batch.push_back(out);

    SlurmRun run;
    run.command = "batch";
    run.tasks_what = "jobs";
    run.array_path = dir + "/batch-array.sbatch";
    run.merge_path = dir + "/batch-merge.sbatch";
    run.logs = logs + "/";
    const std::string shape = std::to_string(n) + " job" + (n == 1 ? "" : "s");
    run.array.comment = {
        "gyrosyn batch of " + shape + ": task t runs job t into " + out + "/<name>/.",
        "Written by `gyrosyn batch --slurm`. Re-run some jobs (then the merge):",
        "  " + cluster::SubmitCommandLine(run.array_path, run.merge_path, "2,5")};
    for (int t = 1; t <= n; ++t) {
      run.array.comment.push_back("  task " + std::to_string(t) + ": " + jobs[t - 1].name + "  " +
                                  jobs[t - 1].path);
    }
    run.array.job_name = "gyrosyn-batch";
    run.array.array_size = n;
    run.array.cpus_per_task = 1;
    run.array.log = logs + "/job-%a.log";
    run.array.workdir = CurrentFolder();
    run.array.options = slurm_.Options();
    const std::string status_file = status + "/task-{task}.exit";  // BatchTaskStatusPath
    run.array.remove_first = {status_file};
    run.array.command = batch;
    run.array.command.push_back("--task");
    run.array.command.push_back("{task}");
    run.array.status_file = status_file;

    run.merge.comment = {"gyrosyn batch of " + shape + ": writes " + out + "/batch.csv and names",
                         "the jobs without a result. Runs after every task of the array has ended:",
                         "  sbatch --dependency=afterany:<array job id> " + run.merge_path};
    run.merge.job_name = "gyrosyn-batch-merge";
    run.merge.log = logs + "/merge.log";
    run.merge.workdir = CurrentFolder();
    run.merge.options = run.array.options;
    run.merge.command = batch;
    run.merge.command.push_back("--collect");
    run.results = {"the results will be in " + out + "/<name>/, the table " + out +
                   "/batch.csv, its summary " + out + "/batch-summary.txt"};
    return WriteAndSubmit(run, slurm_.dry_run(), [&] {
      EnsureDirectory(logs);
      EnsureDirectory(status);
      // A fresh start: results of an earlier run would count as this batch's.
      for (const auto& entry : fs::directory_iterator(status)) fs::remove(entry.path());
      for (const auto& job : jobs) {
        std::error_code ec;
        fs::remove(BatchResultPath(out, job), ec);
      }
    });
  }

  std::string SlurmDir() const { return AbsolutePath(out_) + "/slurm"; }
  std::string StatusDir() const { return SlurmDir() + "/status"; }

  void Say(const std::string& text) {
    std::cerr << text;
    report_ += text;
  }

  std::vector<std::string> inputs_;
  std::string out_ = "batch";
  int jobs_ = 0, task_ = 0;
  bool collect_ = false;
  SlurmFlags slurm_;
  std::string report_;
  CLI::Option *jobs_opt_ = nullptr, *task_opt_ = nullptr;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("batch",
                         "A batch of independent synthesis jobs (a folder of job files) → one "
                         "results folder per job and batch.csv; here or as a Slurm array",
                         BatchCommand);

}  // namespace gyrosyn::cli
