// γ regression sweeps (issue 6): the cartesian product
//   orders (modes per plane) × methods (modal, balanced, coprime) × grid sizes × Lyapunov
//   structures,
// every case one RunSynthesisJob on a JobSpec derived from a base job, run on a thread pool, the
// results as a stable CSV (one row per case, sorted by case index) that users keep in their
// repositories and compare against in CI.
//
// Case order (the `case` column, 0-based): orders outermost, then methods, grids, structures —
//   case = ((i_order · n_methods + i_method) · n_grids + i_grid) · n_structures + i_structure.
// Sharding `i/k` (1-based, 1 ≤ i ≤ k) keeps the cases with case % k == i − 1 (round robin, so
// the expensive high orders spread over all shards). Every row carries its case index and the
// total case count, so merged shards are byte-identical to the unsharded sweep except the timing
// column `seconds`.
//
// Errors: bad user input (lists, shard, CSV files) throws std::invalid_argument naming the flag or
// file:line and column and the rule; a failed case is a row with status "failed" and its message,
// never an exception.
#pragma once

#include <atomic>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/synthesis/gain_scheduling.h"

namespace gyrosyn::synthesis {

/// The axes of a sweep; each list non-empty and free of duplicates (Validate).
struct SweepAxes {
  std::vector<int> orders;  ///< modes per plane r
  std::vector<model::ReductionMethod> methods;
  std::vector<int> grids;  ///< synthesis grid points
  std::vector<LyapunovStructure> lyapunov;
  std::size_t size() const {
    return orders.size() * methods.size() * grids.size() * lyapunov.size();
  }
  /// Throws std::invalid_argument ("--orders: must not be empty", "--grids: duplicate 21", …).
  void Validate() const;
};

/// One point of the product.
struct SweepCase {
  int index = 0;  ///< 0-based position in the full (unsharded) sweep
  int order = 0;
  model::ReductionMethod method = model::ReductionMethod::kModal;
  int grid = 0;
  LyapunovStructure lyapunov = LyapunovStructure::kAffine;
  /// "r=3 modal grid 21 affine" (progress lines, baseline reports).
  std::string Label() const;
  /// `base` with modes_per_plane, method, grid_points and lyapunov replaced (origins name the
  /// sweep flags, so a bad value is reported as "command line: --orders").
  JobSpec ApplyTo(const JobSpec& base) const;
};

/// All cases in case order (see the file comment). Calls axes.Validate().
std::vector<SweepCase> EnumerateSweepCases(const SweepAxes& axes);

/// Shard i/k, 1-based.
struct SweepShard {
  int index = 1;  ///< i, 1 ≤ i ≤ count
  int count = 1;  ///< k ≥ 1
  bool Contains(int case_index) const { return case_index % count == index - 1; }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
/// Parses "i/k" (1 ≤ i ≤ k); anything else throws std::invalid_argument naming `where`.
SweepShard ParseSweepShard(const std::string& text, const std::string& where);
/// The cases of one shard, in case order.
std::vector<SweepCase> SelectShard(const std::vector<SweepCase>& cases, const SweepShard& shard);

/// Comma-separated list parsers for the axis flags; `where` names the flag in messages.
std::vector<int> ParseIntList(const std::string& text, const std::string& where);
std::vector<model::ReductionMethod> ParseMethodList(const std::string& text,
                                                    const std::string& where);
std::vector<LyapunovStructure> ParseLyapunovList(const std::string& text, const std::string& where);

/// One CSV row. Numbers that do not exist (a failed case) are NaN / −1 and empty in the CSV.
struct SweepRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int case_index = 0;  ///< `case`
  int cases = 0;       ///< total cases of the full sweep
  int order = 0;
  std::string method;  ///< "modal" | "balanced" | "coprime"
  int grid = 0;
  std::string lyapunov;  ///< "affine" | "constant" | "paper"
  int states = -1;       ///< reduced plant states (−1 unknown)
  std::string status;    ///< "ok" | "failed"
  double gamma = kNaN;
  double gamma_lower_bound = kNaN;
  double gap_percent = kNaN;    ///< 100 (γ − bound) / bound
  double lmi_min_eig = kNaN;    ///< dense-grid LMI check (verification (1))
  int reduced_stable = -1;      ///< 1 / 0 / −1 unknown
  int full_stable = -1;         ///< 1 / 0 / −1 unknown
  double full_max_real = kNaN;  ///< s⁻¹
  std::string solver;           ///< backend name of the job
  std::string solver_status;    ///< "optimal", "inaccurate", … (empty if never solved)
  int iterations = -1;          ///< solver iterations, all solves of the case
  std::string gamma_mode;       ///< "physical" | "paper"
  double rate = kNaN;           ///< ν, rad/s²
  std::string rotor;            ///< rotor name
  double seconds = kNaN;        ///< wall time of the case (the only timing column)
  std::string message;          ///< why it failed; empty when ok

  bool ok() const { return status == "ok"; }
  /// "r=3 modal grid 21 affine".
  std::string Label() const;
  /// Matching key of a baseline comparison: (order, method, grid, lyapunov).
  std::string Key() const;
};

/// The CSV header, in column order.
const std::vector<std::string>& SweepCsvColumns();
/// Header plus rows in the given order. γ-type numbers "%.17g", seconds "%.3f", booleans
/// true/false, unknown values empty, text CSV-quoted when it holds , " or a line break.
std::string FormatSweepCsv(const std::vector<SweepRow>& rows);
/// Parses a sweep CSV. Columns may come in any order and unknown ones are ignored; columns
/// `order`, `method`, `grid`, `lyapunov`, `status`, `gamma` are required, and every column of
/// SweepCsvColumns() when `require_all` (merging). Missing columns, unparsable numbers, bad
/// quoting or a wrong field count throw std::invalid_argument "SOURCE:LINE: column 'gamma': …".
std::vector<SweepRow> ParseSweepCsv(std::string_view text, const std::string& source,
                                    bool require_all = false);
/// Reads and parses a file (unreadable → std::invalid_argument naming it).
std::vector<SweepRow> ReadSweepCsvFile(const std::string& path, bool require_all = false);

/// Merges shard CSVs (as parsed, with their sources for messages) into the unsharded sweep:
/// rows sorted by case index. Throws std::invalid_argument when a case appears twice
/// (overlapping shards), when parts disagree on the sweep (total case count, solver, rate,
/// γ mode, rotor, or the (order, method, grid, lyapunov) of a case index), or when cases are
/// missing (naming the first few).
std::vector<SweepRow> MergeSweepParts(const std::vector<std::vector<SweepRow>>& parts,
                                      const std::vector<std::string>& sources);

// --- shard folders (Slurm arrays, docs/sweeps.md) -----------------------------------------------
// Shard i of k writes DIR/part-i.csv (the CSV of `--shard i/k`) and, when its task ends, its exit
// code to DIR/part-i.exit. Collecting the folder tolerates shards that left nothing (a cancelled
// or killed task) and names their cases, where MergeSweepParts refuses an incomplete merge.

/// DIR/part-I.csv and DIR/part-I.exit of shard I (1-based).
std::string SweepPartPath(const std::string& dir, int shard);
std::string SweepPartStatusPath(const std::string& dir, int shard);

/// A shard whose cases are (partly) missing from the folder.
struct MissingShard {
  int shard = 0;                 ///< 1-based
  std::string reason;            ///< e.g. "no part file: the task was cancelled, killed …"
  std::vector<SweepCase> cases;  ///< its cases that no part holds, in case order
};

struct SweepCollection {
  std::vector<SweepRow> rows;         ///< the rows found, in case order
  std::vector<MissingShard> missing;  ///< by shard
  int missing_cases() const;
};

/// Reads the parts of the sweep `cases` (the whole sweep, in case order) run as `shard_count`
/// shards of `base` into `dir`. A missing part makes its shard's cases missing (the reason names
/// the task's exit code when it wrote one). A part that exists must belong to this sweep: every
/// column of SweepCsvColumns(), every row in that part's shard with the case index, order,
/// method, grid and structure of the case order, the total case count, and the solver, γ mode and
/// rate of `base` and rotor `rotor_name` (a failed row may leave the rotor empty); otherwise it
/// throws std::invalid_argument naming the file (a folder reused for another sweep).
SweepCollection CollectSweepParts(const std::vector<SweepCase>& cases, int shard_count,
                                  const std::string& dir, const JobSpec& base,
                                  const std::string& rotor_name);

/// Comparison of a sweep with a stored baseline, rows matched by Key().
struct BaselineComparison {
  int compared = 0;                  ///< rows present on both sides
  std::vector<std::string> changes;  ///< one line per differing or missing row
  bool ok() const { return changes.empty(); }
};
/// A row differs when |γ − γ_baseline| > tolerance·|γ_baseline| (both ok), its status or its
/// full_stable verdict changed, or it is missing on either side. Baseline rows whose key is in
/// `ignore_missing` (e.g. the other shards' cases) are not reported as missing. Duplicate keys in
/// `baseline` throw std::invalid_argument naming `baseline_source`.
BaselineComparison CompareSweepWithBaseline(const std::vector<SweepRow>& current,
                                            const std::vector<SweepRow>& baseline, double tolerance,
                                            const std::string& baseline_source,
                                            const std::vector<std::string>& ignore_missing = {});

/// Run control of RunSweep.
struct SweepOptions {
  int threads = 0;  ///< worker threads; ≤ 0 = std::thread::hardware_concurrency()
  /// Called (serialised, from the worker threads) after each case with the row and how many of
  /// the cases have finished so far (1-based) — in completion order, not case order.
  std::function<void(const SweepRow& row, int finished, int total)> on_case_done;
  /// Raised → remaining cases are not started and end as failed rows "cancelled".
  const std::atomic<bool>* cancel = nullptr;
};

/// Runs each case as RunSynthesisJob(case.ApplyTo(base)). `total_cases` is the size of the full
/// sweep (the `cases` column). Returns the rows in the order of `cases` (deterministic,
/// independent of the thread count). Never throws for a failing case: exceptions of one case
/// (std::invalid_argument included) become its failed row.
std::vector<SweepRow> RunSweep(const JobSpec& base, const std::vector<SweepCase>& cases,
                               int total_cases, const SweepOptions& options = {});

/// A gnuplot script (for RenderGnuplotPng): γ (solid) and its lower bound (dashed) vs order, one
/// line per method / grid / structure (linear axes); a black cross marks cases whose full-model
/// closed loop is unstable. Failed rows are left out.
std::string SweepGnuplotScript(const std::vector<SweepRow>& rows, const std::string& title);

}  // namespace gyrosyn::synthesis
