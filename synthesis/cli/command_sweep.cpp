// gyrosyn sweep: γ regression sweeps across reduction orders × methods × grids × Lyapunov
// structures, on a thread pool, shardable for clusters, with a merge step and a baseline
// comparison for CI; `--slurm` submits the shards as a Slurm array and a merge job after it,
// `--collect` is that merge job. See gyrosyn/sweep/sweep.h for the case order and the CSV,
// docs/sweeps.md for users.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "command.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/sweep/sweep.h"
#include "gyrosyn/synthesis/number_text.h"
#include "job_flags.h"
#include "slurm_flags.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

constexpr const char* kDefaultMethods = "modal,balanced,coprime";
constexpr double kDefaultTolerance = 1e-6;

std::string Fmt(const char* format, double x) { return FormatNumber(format, x); }

[[noreturn]] void Usage(const std::string& flag, const std::string& rule) {
  throw std::invalid_argument("command line: " + flag + ": " + rule);
}

/// The CSV's path without ".csv".
std::string StemOf(const std::string& csv) {
  const std::string ext = ".csv";
  if (csv.size() > ext.size() && csv.compare(csv.size() - ext.size(), ext.size(), ext) == 0) {
    return csv.substr(0, csv.size() - ext.size());
  }
  return csv;
}
std::string PngPathFor(const std::string& csv) { return StemOf(csv) + ".png"; }
std::string SummaryPathFor(const std::string& csv) { return StemOf(csv) + "-summary.txt"; }

std::string JoinInts(const std::vector<int>& values) {
  std::string out;
  for (int v : values) out += (out.empty() ? "" : ",") + std::to_string(v);
  return out;
}

/// The axes as the flags that give them (for the Slurm scripts).
std::vector<std::string> AxesFlags(const SweepAxes& axes) {
  std::string methods, lyapunov;
  for (auto m : axes.methods) methods += (methods.empty() ? "" : ",") + model::ToString(m);
  for (auto l : axes.lyapunov) lyapunov += (lyapunov.empty() ? "" : ",") + ToString(l);
  return {"--orders", JoinInts(axes.orders), "--methods",  methods,
          "--grids",  JoinInts(axes.grids),  "--lyapunov", lyapunov};
}

std::string ProgressLine(const SweepRow& r, int finished, int total) {
  std::string line =
      "[" + std::to_string(finished) + "/" + std::to_string(total) + "] " + r.Label() + ": ";
  if (r.ok()) {
    line += "γ = " + Fmt("%.10g", r.gamma) + " (bound " + Fmt("%.10g", r.gamma_lower_bound) +
            ", gap " + Fmt("%.3f", r.gap_percent) + " %)";
    if (r.full_stable == 0) line += ", FULL MODEL UNSTABLE (spillover)";
  } else {
    line += "FAILED: " + r.message;
  }
  return line + " (" + Fmt("%.1f", r.seconds) + " s)";
}

class SweepCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.footer(
        "Every case is one synthesis job (as `gyrosyn synth`) on the base job (--job/--rotor and "
        "the flags above) with r, method, grid and structure replaced. Cases are numbered "
        "orders × methods × grids × structures (orders outermost); the CSV has one row per case "
        "in that order. Exit 0: all cases ran (and match --baseline); 1: a case failed or is "
        "missing, or the baseline differs; 2: bad input.\n"
        "Shards: --shard i/k (1-based) runs the cases with case % k == i-1; merge the parts with "
        "`gyrosyn sweep --merge part-1.csv ... part-k.csv --out all.csv` (byte-identical to the "
        "unsharded CSV except the seconds column).\n"
        "Slurm: --slurm [--shards k] [--jobs CPUS] [--slurm-option K=V ...] writes an array job "
        "(task i = shard i/k) and a merge job that runs after every task has ended, submits both "
        "and prints their ids; the merge leaves --out, its plot and OUT-summary.txt and names "
        "every missing case (docs/sweeps.md).\n"
        "Solver: without --solver or a job file's synthesis.solver the sweep uses 'fast' (Ipopt "
        "solves are serialised process-wide, so only fast/newton gain from --jobs).");
    flags_.AddJobFile(sub).Add(sub, "rotor");
    orders_opt_ = sub.add_option("--orders", orders_,
                                 "Modes per plane to sweep, e.g. 2,3,4 (required unless --merge)");
    methods_opt_ = sub.add_option("--methods", methods_,
                                  "Reductions: comma list of modal|balanced|coprime (default all "
                                  "three)");
    grids_opt_ = sub.add_option("--grids", grids_,
                                "Synthesis grid sizes, e.g. 11,21 (default: the job's grid)");
    lyapunov_opt_ = sub.add_option("--lyapunov", lyapunov_,
                                   "Structures: comma list of affine|constant|paper (default: "
                                   "the job's)");
    flags_.AddKeys(sub, {"synthesis.rate", "synthesis.gamma_mode"})
        .Add(sub, "synthesis.solver", "", "SDP solver (default fast, see below)")
        .Add(sub, "synthesis.certify", "",
             "Refine each case's grid where the dense LMI check fails");
    jobs_opt_ = sub.add_option("--jobs", jobs_,
                               "Worker threads (default: number of cores); with --slurm the CPUs "
                               "of each array task (default 1)");
    shard_opt_ =
        sub.add_option("--shard", shard_, "Run only shard i/k of the cases (1 ≤ i ≤ k, 1-based)");
    sub.add_option("--out", out_, "Sweep CSV to write")->capture_default_str();
    sub.add_option("--png", png_, "γ vs order plot (default: the CSV's name with .png)");
    sub.add_flag("--no-png", no_png_, "Do not draw the plot");
    sub.add_option("--baseline", baseline_,
                   "Stored sweep CSV to compare with (exit 1 when a row moved or is missing)");
    tolerance_opt_ =
        sub.add_option("--tolerance", tolerance_, "Relative γ tolerance for --baseline")
            ->capture_default_str();
    merge_opt_ =
        sub.add_option(
               "--merge", merge_,
               "Merge shard CSVs into --out instead of running (then --baseline may follow)")
            ->expected(1, -1);
    slurm_.Add(sub, "one task per shard");
    shards_opt_ = sub.add_option("--shards", shards_,
                                 "With --slurm or --collect: the number of shards k (default with "
                                 "--slurm: one per case)");
    slurm_dir_opt_ = sub.add_option("--slurm-dir", slurm_dir_,
                                    "With --slurm: folder for the scripts, parts and logs "
                                    "(default: the CSV's name with .slurm)");
    collect_opt_ = sub.add_option("--collect", collect_,
                                  "The merge job: merge the parts in this --slurm-dir of the sweep "
                                  "given by the other flags into --out, naming missing cases");
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2), all checked before any case runs ---
    if (!std::isfinite(tolerance_) || tolerance_ < 0.0) {
      Usage("--tolerance", "must be a finite number ≥ 0, got " + Fmt("%g", tolerance_));
    }
    if (out_.empty()) Usage("--out", "must be a non-empty path");
    if (tolerance_opt_->count() && baseline_.empty()) {
      Usage("--tolerance", "only makes sense with --baseline F.csv");
    }
    slurm_.Check();
    if (jobs_opt_->count() && jobs_ < 1) {
      Usage("--jobs", "must be an integer ≥ 1, got " + std::to_string(jobs_));
    }
    CheckModeFlags();
    std::vector<SweepRow> baseline;
    if (!baseline_.empty()) baseline = ReadSweepCsvFile(baseline_);
    if (!merge_.empty()) return Merge(baseline);
    if (!orders_opt_->count())
      Usage("--orders", "is required (e.g. --orders 2,3,4) unless --merge");

    JobSpec base = flags_.Load();
    if (!base.origins.count("synthesis.solver")) base.design.synthesis.solver = "fast";

    SweepAxes axes;
    axes.orders = ParseIntList(orders_, "command line: --orders");
    axes.methods = ParseMethodList(methods_opt_->count() ? methods_ : kDefaultMethods,
                                   "command line: --methods");
    axes.grids = grids_opt_->count() ? ParseIntList(grids_, "command line: --grids")
                                     : std::vector<int>{base.design.synthesis.grid_points};
    axes.lyapunov = lyapunov_opt_->count()
                        ? ParseLyapunovList(lyapunov_, "command line: --lyapunov")
                        : std::vector<LyapunovStructure>{base.design.synthesis.lyapunov};
    for (int g : axes.grids) {
      if (g < 2 || g > kMaxGridPoints) {
        Usage("--grids", "must be integers ≥ 2 (and ≤ " + std::to_string(kMaxGridPoints) +
                             "), got " + std::to_string(g));
      }
    }
    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(base.rotor);
    const model::RotorModel rotor = model::AssembleRotor(spec);
    model::RequireMagneticBearings(rotor, "gyrosyn sweep");
    for (int r : axes.orders) {
      CheckModesPerPlane(r, rotor.dofs_per_plane,
                         "command line: --orders (rotor '" + spec.name + "')");
    }
    const std::vector<SweepCase> all = EnumerateSweepCases(axes);
    if (shards_opt_->count() && (shards_ < 1 || shards_ > static_cast<int>(all.size()))) {
      Usage("--shards", "must be an integer in [1, " + std::to_string(all.size()) +
                            "] (at most one shard per case), got " + std::to_string(shards_));
    }
    if (slurm_.enabled()) return SubmitSlurm(base, axes, all);
    if (!collect_.empty()) return Collect(base, all, spec.name, baseline);

    SweepShard shard;
    if (!shard_.empty()) shard = ParseSweepShard(shard_, "command line: --shard");
    const std::vector<SweepCase> cases = SelectShard(all, shard);
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    const int threads =
        std::max(1, std::min<int>(jobs_opt_->count() ? jobs_ : (hw > 0 ? hw : 1), cases.size()));

    // --- run ---
    auto count = [](size_t n, const std::string& what) {
      return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
    };
    std::cerr << "gyrosyn sweep: " << count(all.size(), "case") << " ("
              << count(axes.orders.size(), "order") << " × " << count(axes.methods.size(), "method")
              << " × " << count(axes.grids.size(), "grid") << " × "
              << count(axes.lyapunov.size(), "structure") << ")";
    if (shard.count > 1) std::cerr << ", shard " << shard.ToString() << ": " << cases.size();
    std::cerr << ", solver " << base.design.synthesis.solver << ", " << threads << " thread"
              << (threads == 1 ? "" : "s") << "\n";
    SweepOptions options;
    options.threads = threads;
    options.on_case_done = [](const SweepRow& row, int finished, int total) {
      std::cerr << "gyrosyn sweep: " << ProgressLine(row, finished, total) << std::endl;
    };
    const std::vector<SweepRow> rows = RunSweep(base, cases, static_cast<int>(all.size()), options);

    std::vector<std::string> other_shards;
    for (const auto& c : all) {
      if (!shard.Contains(c.index)) other_shards.push_back(KeyOf(c));
    }
    return Finish(rows, baseline, other_shards);
  }

 private:
  static std::string KeyOf(const SweepCase& c) {
    SweepRow key;
    key.order = c.order;
    key.method = model::ToString(c.method);
    key.grid = c.grid;
    key.lyapunov = ToString(c.lyapunov);
    return key.Key();
  }

  /// Which of --merge, --slurm, --collect and --shard go together.
  void CheckModeFlags() const {
    const bool merge = merge_opt_->count() > 0, slurm = slurm_.enabled(),
               collect = collect_opt_->count() > 0;
    if (merge + slurm + collect > 1) {
      Usage(merge ? "--merge" : "--slurm", "--merge, --slurm and --collect exclude each other");
    }
    if ((slurm || collect) && shard_opt_->count()) {
      Usage("--shard", slurm ? "not with --slurm (give the number of shards with --shards k)"
                             : "not with --collect (give the number of shards with --shards k)");
    }
    if (shards_opt_->count() && !slurm && !collect) {
      Usage("--shards", "only with --slurm or --collect (to run one shard: --shard i/k)");
    }
    if (collect && !shards_opt_->count()) Usage("--collect", "needs --shards k");
    if (collect && collect_.empty()) Usage("--collect", "must be a non-empty folder");
    if (collect && jobs_opt_->count()) Usage("--jobs", "not with --collect (it runs no case)");
    if (slurm_dir_opt_->count() && !slurm) Usage("--slurm-dir", "only with --slurm");
  }

  /// --slurm: the scripts of a k-shard array and its merge job, then sbatch.
  int SubmitSlurm(const JobSpec& base, const SweepAxes& axes, const std::vector<SweepCase>& all) {
    namespace fs = std::filesystem;
    const int k = shards_opt_->count() ? shards_ : static_cast<int>(all.size());
    const int cpus = jobs_opt_->count() ? jobs_ : 1;
    const std::string out = AbsolutePath(out_);
    const std::string dir = AbsolutePath(slurm_dir_.empty() ? StemOf(out) + ".slurm" : slurm_dir_);
    const std::string parts = dir + "/parts", logs = dir + "/logs";
    // The base job as run, every key written out (the shards and the merge read this one file).
    JobSpec frozen = base;
    if (!frozen.rotor.empty()) frozen.rotor = AbsolutePath(frozen.rotor);
    const std::string job_file = dir + "/job.toml";

    const std::string exe = SelfExecutable();
    std::vector<std::string> sweep = {exe, "sweep", "--job", job_file};
    for (const auto& word : AxesFlags(axes)) sweep.push_back(word);

    SlurmRun run;
    run.command = "sweep";
    run.tasks_what = "shards";
    run.array_path = dir + "/sweep-array.sbatch";
    run.merge_path = dir + "/sweep-merge.sbatch";
    run.logs = logs + "/";
    const std::string shape = std::to_string(all.size()) + " case" + (all.size() == 1 ? "" : "s") +
                              " in " + std::to_string(k) + " shard" + (k == 1 ? "" : "s");
    run.array.comment = {"gyrosyn sweep, " + shape + ": task i runs shard i/" + std::to_string(k) +
                             " into " + parts + "/part-i.csv.",
                         "Written by `gyrosyn sweep --slurm`. Re-run some shards (then the merge):",
                         "  " + cluster::SubmitCommandLine(run.array_path, run.merge_path, "2,5")};
    run.array.job_name = "gyrosyn-sweep";
    run.array.array_size = k;
    run.array.cpus_per_task = cpus;
    run.array.log = logs + "/shard-%a.log";
    run.array.workdir = CurrentFolder();
    run.array.options = slurm_.Options();
    // SweepPartPath / SweepPartStatusPath with the task id for the shard number.
    const std::string part = parts + "/part-{task}.csv", status = parts + "/part-{task}.exit";
    assert(SweepPartPath(parts, 7) == parts + "/part-7.csv");
    assert(SweepPartStatusPath(parts, 7) == parts + "/part-7.exit");
    run.array.remove_first = {part, status};
    run.array.command = sweep;
    for (const char* w : {"--jobs", "{cpus}", "--shard"}) run.array.command.push_back(w);
    run.array.command.push_back("{task}/" + std::to_string(k));
    run.array.command.push_back("--out");
    run.array.command.push_back(part);
    run.array.command.push_back("--no-png");
    run.array.status_file = status;

    run.merge.comment = {
        "gyrosyn sweep, " + shape + ": merges " + parts + " into",
        out + " (and names the missing cases). Runs after every task of the",
        "array has ended: sbatch --dependency=afterany:<array job id> " + run.merge_path};
    run.merge.job_name = "gyrosyn-sweep-merge";
    run.merge.cpus_per_task = 1;
    run.merge.log = logs + "/merge.log";
    run.merge.workdir = CurrentFolder();
    run.merge.options = run.array.options;
    run.merge.command = sweep;
    for (const auto& w :
         std::vector<std::string>{"--shards", std::to_string(k), "--collect", dir, "--out", out}) {
      run.merge.command.push_back(w);
    }
    if (no_png_) {
      run.merge.command.push_back("--no-png");
    } else {
      run.merge.command.push_back("--png");
      run.merge.command.push_back(AbsolutePath(png_.empty() ? PngPathFor(out) : png_));
    }
    if (!baseline_.empty()) {
      run.merge.command.push_back("--baseline");
      run.merge.command.push_back(AbsolutePath(baseline_));
      if (tolerance_opt_->count()) {
        run.merge.command.push_back("--tolerance");
        run.merge.command.push_back(RoundTripNumber(tolerance_));
      }
    }
    run.results = {
        "the merged CSV will be " + out + ", its summary " + SummaryPathFor(out) +
        (no_png_ ? "" : ", the plot " + AbsolutePath(png_.empty() ? PngPathFor(out) : png_))};
    return WriteAndSubmit(run, slurm_.dry_run(), [&] {
      EnsureDirectory(parts);
      EnsureDirectory(logs);
      // A fresh start: parts of an earlier run in this folder would count as this sweep's.
      for (const auto& entry : fs::directory_iterator(parts)) {
        const std::string name = entry.path().filename().string();
        if (name.compare(0, 5, "part-") == 0) fs::remove(entry.path());
      }
      WriteFileAtomic(job_file,
                      "# The base job of `gyrosyn sweep --slurm` (every key).\n" + frozen.ToToml());
    });
  }

  /// --collect DIR: the merge job of --slurm.
  int Collect(const JobSpec& base, const std::vector<SweepCase>& all, const std::string& rotor_name,
              const std::vector<SweepRow>& baseline) {
    const std::string dir = collect_, parts = collect_ + "/parts";
    const SweepCollection got = CollectSweepParts(all, shards_, parts, base, rotor_name);
    report_.clear();
    Say("gyrosyn sweep: collected " + std::to_string(got.rows.size()) + " of " +
        std::to_string(all.size()) + " cases from " + parts + " (" + std::to_string(shards_) +
        " shard" + (shards_ == 1 ? "" : "s") + ")\n");
    int code = Finish(got.rows, baseline, {});
    if (!got.missing.empty()) {
      code = kExitFailed;
      std::vector<int> shards;
      Say("gyrosyn sweep: missing: " + std::to_string(got.missing_cases()) + " of " +
          std::to_string(all.size()) + " cases (not in " + out_ + "):\n");
      for (const MissingShard& m : got.missing) {
        shards.push_back(m.shard);
        Say("  shard " + std::to_string(m.shard) + "/" + std::to_string(shards_) + ": " + m.reason +
            "; log " + dir + "/logs/shard-" + std::to_string(m.shard) + ".log\n");
        for (const SweepCase& c : m.cases) {
          Say("    case " + std::to_string(c.index) + ": " + c.Label() + "\n");
        }
      }
      const std::string array_script = dir + "/sweep-array.sbatch";
      const std::string merge_script = dir + "/sweep-merge.sbatch";
      Say("gyrosyn sweep: re-run only those shards (this merge then runs again):\n  " +
          cluster::SubmitCommandLine(array_script, merge_script, cluster::ArrayList(shards)) +
          "\n");
    } else {
      Say("gyrosyn sweep: complete: every case of the " + std::to_string(shards_) +
          " shards is in " + out_ + "\n");
    }
    const std::string summary = SummaryPathFor(out_);
    WriteFileAtomic(summary, report_);
    std::cerr << "gyrosyn sweep: wrote " << summary << "\n";
    return code;
  }

  int Merge(const std::vector<SweepRow>& baseline) {
    for (const CLI::Option* opt :
         {orders_opt_, methods_opt_, grids_opt_, lyapunov_opt_, jobs_opt_}) {
      if (opt->count()) Usage(opt->get_name(), "cannot be combined with --merge");
    }
    for (const char* key :
         {"synthesis.rate", "synthesis.gamma_mode", "synthesis.solver", "synthesis.certify"}) {
      if (flags_.Given(key)) Usage("--merge", "cannot be combined with the job's flags");
    }
    if (flags_.Given("rotor") || !flags_.job_file().empty() || !shard_.empty()) {
      Usage("--merge", "takes only --out, --png/--no-png and --baseline/--tolerance");
    }
    std::vector<std::vector<SweepRow>> parts;
    for (const auto& path : merge_) parts.push_back(ReadSweepCsvFile(path, /*require_all=*/true));
    const std::vector<SweepRow> rows = MergeSweepParts(parts, merge_);
    std::cerr << "gyrosyn sweep: merged " << merge_.size()
              << (merge_.size() == 1 ? " part, " : " parts, ") << rows.size() << " cases\n";
    return Finish(rows, baseline, {});
  }

  /// Prints to stderr and keeps the text for the --collect summary.
  void Say(const std::string& text) {
    std::cerr << text;
    report_ += text;
  }

  int Finish(const std::vector<SweepRow>& rows, const std::vector<SweepRow>& baseline,
             const std::vector<std::string>& ignore_missing) {
    WriteFileAtomic(out_, FormatSweepCsv(rows));
    Say("gyrosyn sweep: wrote " + out_ + " (" + std::to_string(rows.size()) +
        (rows.size() == 1 ? " row" : " rows") + ")\n");
    if (!no_png_) {
      const std::string png = png_.empty() ? PngPathFor(out_) : png_;
      std::string error;
      if (RenderGnuplotPng(png, SweepGnuplotScript(rows, "gyrosyn sweep: γ vs modes per plane"),
                           &error)) {
        Say("gyrosyn sweep: wrote " + png + "\n");
      } else {
        Say("gyrosyn sweep: warning: plot not written: " + error + "\n");
      }
    }

    int failed = 0, unstable = 0;
    for (const auto& r : rows) {
      if (!r.ok()) ++failed;
      if (r.ok() && r.full_stable == 0) ++unstable;
    }
    const std::string of = " of " + std::to_string(rows.size());
    if (unstable > 0) {
      Say("gyrosyn sweep: warning: the full-model closed loop is UNSTABLE in " +
          std::to_string(unstable) + of + " cases (spillover; column full_stable)\n");
    }
    int code = kExitOk;
    if (failed > 0) {
      Say("gyrosyn sweep: failed: " + std::to_string(failed) + of +
          " cases failed (status failed, see column message):\n");
      for (const auto& r : rows) {
        if (!r.ok()) Say("  " + r.Label() + ": " + r.message + "\n");
      }
      code = kExitFailed;
    }
    if (!baseline_.empty()) {
      const BaselineComparison cmp =
          CompareSweepWithBaseline(rows, baseline, tolerance_, baseline_, ignore_missing);
      if (cmp.ok()) {
        Say("gyrosyn sweep: " + std::to_string(cmp.compared) + " rows within " +
            Fmt("%g", tolerance_) + " of baseline " + baseline_ + "\n");
      } else {
        Say("gyrosyn sweep: baseline " + baseline_ + ": " + std::to_string(cmp.changes.size()) +
            " difference" + (cmp.changes.size() == 1 ? "" : "s") + " (tolerance " +
            Fmt("%g", tolerance_) + " relative, " + std::to_string(cmp.compared) +
            " rows compared):\n");
        for (const auto& line : cmp.changes) Say("  " + line + "\n");
        code = kExitFailed;
      }
    }
    return code;
  }

  JobFlags flags_;
  SlurmFlags slurm_;
  std::string orders_, methods_, grids_, lyapunov_, shard_;
  std::string out_ = "sweep.csv", png_, baseline_, slurm_dir_, collect_;
  std::vector<std::string> merge_;
  double tolerance_ = kDefaultTolerance;
  int jobs_ = 0, shards_ = 0;
  bool no_png_ = false;
  std::string report_;
  CLI::Option *orders_opt_ = nullptr, *methods_opt_ = nullptr, *grids_opt_ = nullptr,
              *lyapunov_opt_ = nullptr, *jobs_opt_ = nullptr, *tolerance_opt_ = nullptr,
              *shard_opt_ = nullptr, *merge_opt_ = nullptr, *shards_opt_ = nullptr,
              *slurm_dir_opt_ = nullptr, *collect_opt_ = nullptr;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("sweep",
                         "γ sweep over orders × methods × grids × Lyapunov structures → CSV, "
                         "baseline check, shards and merge, Slurm arrays",
                         SweepCommand);

}  // namespace gyrosyn::cli
