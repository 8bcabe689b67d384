// Sweep library (synthesis/sweep.h): case enumeration and its order, sharding as a partition,
// list/shard parsing errors, CSV round trip (bit-exact γ, quoting), CSV validation messages
// (file:line: column), merging (and its refusals), baseline comparison on synthetic rows, and
// RunSweep on a tiny real problem (thread-count independence, failed cases as rows).
#include "gyrosyn/sweep/sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace gyrosyn::synthesis {
namespace {

using model::ReductionMethod;
using ::testing::HasSubstr;

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument>";
}

SweepAxes SmallAxes() {
  SweepAxes axes;
  axes.orders = {2, 3, 4};
  axes.methods = {ReductionMethod::kModal, ReductionMethod::kBalanced, ReductionMethod::kCoprime};
  axes.grids = {11, 21};
  axes.lyapunov = {LyapunovStructure::kAffine, LyapunovStructure::kPaper};
  return axes;
}

TEST(SweepCasesTest, EnumerationIsTheProductInDocumentedOrder) {
  const SweepAxes axes = SmallAxes();
  const std::vector<SweepCase> cases = EnumerateSweepCases(axes);
  ASSERT_EQ(cases.size(), 36u);
  ASSERT_EQ(axes.size(), 36u);
  std::set<std::string> labels;
  for (size_t k = 0; k < cases.size(); ++k) {
    const SweepCase& c = cases[k];
    EXPECT_EQ(c.index, static_cast<int>(k));
    // case = ((i_order·3 + i_method)·2 + i_grid)·2 + i_structure
    size_t rest = k;
    EXPECT_EQ(c.lyapunov, axes.lyapunov[rest % 2]);
    rest /= 2;
    EXPECT_EQ(c.grid, axes.grids[rest % 2]);
    rest /= 2;
    EXPECT_EQ(c.method, axes.methods[rest % 3]);
    EXPECT_EQ(c.order, axes.orders[rest / 3]);
    labels.insert(c.Label());
  }
  EXPECT_EQ(labels.size(), cases.size());  // every combination exactly once
  EXPECT_EQ(cases[0].Label(), "r=2 modal grid 11 affine");
  EXPECT_EQ(cases[35].Label(), "r=4 coprime grid 21 paper");
}

TEST(SweepCasesTest, ApplyToReplacesTheSweptKeysAndKeepsTheRest) {
  JobSpec base;
  base.design.synthesis.rate = 10.0;
  base.design.synthesis.solver = "newton";
  base.design.synthesis.gamma_mode = GammaMode::kPaper;
  SweepCase c;
  c.order = 4;
  c.method = ReductionMethod::kCoprime;
  c.grid = 7;
  c.lyapunov = LyapunovStructure::kConstant;
  const JobSpec job = c.ApplyTo(base);
  EXPECT_EQ(job.design.reduction.modes_per_plane, 4);
  EXPECT_EQ(job.design.reduction.method, ReductionMethod::kCoprime);
  EXPECT_EQ(job.design.synthesis.grid_points, 7);
  EXPECT_EQ(job.design.synthesis.lyapunov, LyapunovStructure::kConstant);
  EXPECT_EQ(job.design.synthesis.rate, 10.0);
  EXPECT_EQ(job.design.synthesis.solver, "newton");
  EXPECT_EQ(job.design.synthesis.gamma_mode, GammaMode::kPaper);
  EXPECT_EQ(job.Origin("reduction.modes_per_plane"), "command line: --orders");
}

TEST(SweepCasesTest, AxesAreValidated) {
  SweepAxes axes = SmallAxes();
  axes.orders = {};
  EXPECT_THAT(ErrorOf([&] { EnumerateSweepCases(axes); }), HasSubstr("--orders"));
  axes = SmallAxes();
  axes.grids = {21, 11, 21};
  EXPECT_THAT(ErrorOf([&] { EnumerateSweepCases(axes); }),
              HasSubstr("--grids: duplicate value 21"));
  axes = SmallAxes();
  axes.methods.push_back(ReductionMethod::kModal);
  EXPECT_THAT(ErrorOf([&] { EnumerateSweepCases(axes); }),
              HasSubstr("--methods: duplicate value modal"));
  axes = SmallAxes();
  axes.orders = {0, 2};
  EXPECT_THAT(ErrorOf([&] { EnumerateSweepCases(axes); }), HasSubstr("--orders: must be integers"));
}

TEST(SweepCasesTest, ListParsersNameTheFlagAndTheRule) {
  EXPECT_EQ(ParseIntList("2, 3,4", "--orders"), (std::vector<int>{2, 3, 4}));
  EXPECT_THAT(ErrorOf([] { ParseIntList("2,x", "--orders"); }),
              HasSubstr("--orders: must be a comma-separated list of integers, got 'x'"));
  EXPECT_THAT(ErrorOf([] { ParseIntList("2,,3", "--orders"); }), HasSubstr("empty item"));
  EXPECT_THAT(ErrorOf([] { ParseIntList("", "--orders"); }), HasSubstr("--orders"));
  EXPECT_EQ(ParseMethodList("coprime,modal", "--methods"),
            (std::vector<ReductionMethod>{ReductionMethod::kCoprime, ReductionMethod::kModal}));
  EXPECT_THAT(
      ErrorOf([] { ParseMethodList("modal,svd", "--methods"); }),
      HasSubstr("--methods: must be a list of 'modal', 'balanced' or 'coprime', got 'svd'"));
  EXPECT_THAT(ErrorOf([] { ParseLyapunovList("affine,quadratic", "--lyapunov"); }),
              HasSubstr("--lyapunov: must be a list of 'affine', 'constant' or 'paper'"));
}

TEST(SweepShardTest, ParsesOneBasedIOverK) {
  const SweepShard s = ParseSweepShard("2/3", "--shard");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 3);
  EXPECT_EQ(s.ToString(), "2/3");
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "-1/2", "", "1/2/3", "1 /2", "2/"}) {
    EXPECT_THAT(ErrorOf([&] { ParseSweepShard(bad, "--shard"); }),
                HasSubstr("--shard: must be i/k with integers 1 ≤ i ≤ k (1-based)"))
        << bad;
  }
}

TEST(SweepShardTest, ShardsPartitionTheCasesRoundRobin) {
  const std::vector<SweepCase> all = EnumerateSweepCases(SmallAxes());
  for (int k = 1; k <= 7; ++k) {
    std::vector<int> seen(all.size(), 0);
    for (int i = 1; i <= k; ++i) {
      const std::vector<SweepCase> part = SelectShard(all, SweepShard{i, k});
      for (size_t j = 0; j < part.size(); ++j) {
        ++seen[part[j].index];
        EXPECT_EQ(part[j].index % k, i - 1);
        if (j > 0) {
          EXPECT_LT(part[j - 1].index, part[j].index);  // case order kept
        }
      }
      // Balanced: sizes differ by at most one.
      EXPECT_LE(std::abs(static_cast<int>(part.size()) * k - static_cast<int>(all.size())), k);
    }
    for (int n : seen) EXPECT_EQ(n, 1) << "k = " << k;
  }
}

// --- rows and CSV --------------------------------------------------------------------------------

std::vector<SweepRow> SyntheticRows(int order_count = 3) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(1.0, 100.0);
  SweepAxes axes;
  for (int r = 2; r < 2 + order_count; ++r) axes.orders.push_back(r);
  axes.methods = {ReductionMethod::kModal, ReductionMethod::kBalanced};
  axes.grids = {5};
  axes.lyapunov = {LyapunovStructure::kAffine};
  std::vector<SweepRow> rows;
  const auto cases = EnumerateSweepCases(axes);
  for (const auto& c : cases) {
    SweepRow r;
    r.case_index = c.index;
    r.cases = static_cast<int>(cases.size());
    r.order = c.order;
    r.method = model::ToString(c.method);
    r.grid = c.grid;
    r.lyapunov = ToString(c.lyapunov);
    r.states = 4 * c.order;
    r.status = "ok";
    r.gamma = u(rng) * (1.0 + 1e-16 * c.index);  // arbitrary doubles, all 17 digits matter
    r.gamma_lower_bound = r.gamma / (1.0 + u(rng) / 1000.0);
    r.gap_percent = 100.0 * (r.gamma - r.gamma_lower_bound) / r.gamma_lower_bound;
    r.lmi_min_eig = -u(rng) * 1e-9;
    r.reduced_stable = 1;
    r.full_stable = c.index % 2;
    r.full_max_real = -u(rng);
    r.solver = "fast";
    r.solver_status = "optimal";
    r.iterations = 80 + c.index;
    r.gamma_mode = "physical";
    r.rate = 26.1;
    r.rotor = "mbc500, stand-in";  // a comma: must be quoted
    r.seconds = 0.25 * c.index;
    rows.push_back(r);
  }
  rows[1].status = "failed";
  rows[1].gamma = rows[1].gamma_lower_bound = rows[1].gap_percent = SweepRow::kNaN;
  rows[1].lmi_min_eig = rows[1].full_max_real = SweepRow::kNaN;
  rows[1].reduced_stable = rows[1].full_stable = -1;
  rows[1].message = "solver csdp status error (\"csdp\" not found), try again\nsecond line";
  return rows;
}

TEST(SweepCsvTest, RoundTripIsExactAndStable) {
  const std::vector<SweepRow> rows = SyntheticRows();
  const std::string csv = FormatSweepCsv(rows);
  const std::vector<SweepRow> back = ParseSweepCsv(csv, "rows.csv", /*require_all=*/true);
  ASSERT_EQ(back.size(), rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    const SweepRow& a = rows[k];
    const SweepRow& b = back[k];
    EXPECT_EQ(a.case_index, b.case_index);
    EXPECT_EQ(a.cases, b.cases);
    EXPECT_EQ(a.Key(), b.Key());
    EXPECT_EQ(a.status, b.status);
    if (a.ok()) {
      EXPECT_EQ(a.gamma, b.gamma) << "γ must round-trip bit for bit";  // exact, not NEAR
      EXPECT_EQ(a.gamma_lower_bound, b.gamma_lower_bound);
      EXPECT_EQ(a.lmi_min_eig, b.lmi_min_eig);
    } else {
      EXPECT_TRUE(std::isnan(b.gamma));
      EXPECT_EQ(b.full_stable, -1);
    }
    EXPECT_EQ(a.full_stable, b.full_stable);
    EXPECT_EQ(a.rotor, b.rotor);
    EXPECT_EQ(a.iterations, b.iterations);
  }
  EXPECT_EQ(back[1].message,
            "solver csdp status error (\"csdp\" not found), try again; second line");
  // Canonical: formatting what was parsed reproduces the bytes.
  EXPECT_EQ(FormatSweepCsv(back), csv);
  // One line per row (line breaks in messages are folded).
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(rows.size() + 1));
  // The header is the documented column list.
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "case,cases,order,method,grid,lyapunov,states,status,gamma,gamma_lower_bound,"
            "gap_percent,lmi_min_eig,reduced_stable,full_stable,full_max_real,solver,"
            "solver_status,iterations,gamma_mode,rate,rotor,seconds,message");
}

TEST(SweepCsvTest, ReadsMinimalHandWrittenBaselinesWithColumnsInAnyOrder) {
  const std::string csv =
      "gamma,status,lyapunov,grid,method,order,notes\r\n"
      "31.5,ok,affine,21,modal,3,\"hand, written\"\r\n"
      "\r\n"
      ",failed,affine,21,coprime,4,\r\n";
  const auto rows = ParseSweepCsv(csv, "mine.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].Label(), "r=3 modal grid 21 affine");
  EXPECT_EQ(rows[0].gamma, 31.5);
  EXPECT_EQ(rows[1].status, "failed");
  EXPECT_EQ(rows[1].full_stable, -1);
}

TEST(SweepCsvTest, BadFilesNameFileLineColumnAndRule) {
  const std::string good = FormatSweepCsv(SyntheticRows());
  EXPECT_THAT(ErrorOf([] { ParseSweepCsv("", "b.csv"); }), HasSubstr("b.csv: empty file"));
  EXPECT_THAT(ErrorOf([] { ParseSweepCsv("order,method,grid,lyapunov,status\n", "b.csv"); }),
              HasSubstr("b.csv:1: missing column 'gamma'"));
  EXPECT_THAT(
      ErrorOf([] { ParseSweepCsv("order,method,grid,lyapunov,status,gamma\n", "b.csv", true); }),
      HasSubstr("b.csv:1: missing column 'case'"));
  auto with_gamma = [](const std::string& gamma) {
    return "order,method,grid,lyapunov,status,gamma\n3,modal,21,affine,ok,31\n"
           "4,modal,21,affine,ok," +
           gamma + "\n";
  };
  EXPECT_THAT(ErrorOf([&] { ParseSweepCsv(with_gamma("3l.2"), "b.csv"); }),
              HasSubstr("b.csv:3: column 'gamma': not a number: '3l.2'"));
  EXPECT_THAT(
      ErrorOf([&] { ParseSweepCsv(with_gamma(""), "b.csv"); }),
      HasSubstr("b.csv:3: column 'gamma': must be a finite number in a row with status ok"));
  EXPECT_THAT(ErrorOf([&] { ParseSweepCsv(with_gamma("1,2"), "b.csv"); }),
              HasSubstr("b.csv:3: expected 6 fields (as in the header), got 7"));
  EXPECT_THAT(ErrorOf([&] { ParseSweepCsv(with_gamma("\"31"), "b.csv"); }),
              HasSubstr("b.csv:3: unterminated quoted field"));
  EXPECT_THAT(ErrorOf([] {
                ParseSweepCsv("order,method,grid,lyapunov,status,gamma\n3,svd,21,affine,ok,1\n",
                              "b.csv");
              }),
              HasSubstr("b.csv:2: column 'method': must be one of 'modal', 'balanced' or "
                        "'coprime', got 'svd'"));
  EXPECT_THAT(ErrorOf([] {
                ParseSweepCsv("order,method,grid,lyapunov,status,gamma\nx,modal,21,affine,ok,1\n",
                              "b.csv");
              }),
              HasSubstr("b.csv:2: column 'order': must be an integer"));
  EXPECT_THAT(ErrorOf([] {
                ParseSweepCsv("order,method,grid,lyapunov,status,gamma\n3,modal,21,affine,done,1\n",
                              "b.csv");
              }),
              HasSubstr("b.csv:2: column 'status': must be one of 'ok' or 'failed'"));
  // A broken number deep in a full file: the line is the row's line.
  const size_t line4 = [&] {
    size_t pos = 0;
    for (int i = 0; i < 3; ++i) pos = good.find('\n', pos) + 1;
    return pos;
  }();
  std::string broken = good;
  const size_t iter = broken.find(",optimal,", line4) + 9;
  broken.replace(iter, broken.find(',', iter) - iter, "eighty");
  EXPECT_THAT(ErrorOf([&] { ParseSweepCsv(broken, "full.csv", true); }),
              HasSubstr("full.csv:4: column 'iterations': must be an integer ≥ 0, got 'eighty'"));
  EXPECT_THAT(ErrorOf([] { ReadSweepCsvFile("/nonexistent/sweep.csv"); }),
              HasSubstr("/nonexistent/sweep.csv: cannot read"));
}

// --- merge ---------------------------------------------------------------------------------------

std::vector<std::vector<SweepRow>> Shards(const std::vector<SweepRow>& rows, int k) {
  std::vector<std::vector<SweepRow>> parts(k);
  for (const auto& r : rows) parts[r.case_index % k].push_back(r);
  return parts;
}

TEST(SweepMergeTest, MergedShardsReproduceTheSweep) {
  const std::vector<SweepRow> rows = SyntheticRows();
  for (int k = 1; k <= 4; ++k) {
    auto parts = Shards(rows, k);
    std::vector<std::string> names;
    for (int i = 0; i < k; ++i) names.push_back("part-" + std::to_string(i + 1) + ".csv");
    // Order of the parts must not matter.
    std::reverse(parts.begin(), parts.end());
    std::reverse(names.begin(), names.end());
    EXPECT_EQ(FormatSweepCsv(MergeSweepParts(parts, names)), FormatSweepCsv(rows)) << k;
  }
}

TEST(SweepMergeTest, OverlappingMissingOrIncompatiblePartsAreErrors) {
  const std::vector<SweepRow> rows = SyntheticRows();
  auto parts = Shards(rows, 3);
  EXPECT_THAT(ErrorOf([&] {
                MergeSweepParts({parts[0], parts[1], parts[2], parts[1]},
                                {"a.csv", "b.csv", "c.csv", "b2.csv"});
              }),
              HasSubstr("appears in both b.csv and b2.csv: overlapping shards"));
  EXPECT_THAT(ErrorOf([&] {
                MergeSweepParts({parts[0], parts[2]}, {"a.csv", "c.csv"});
              }),
              HasSubstr("2 of 6 cases missing (case 1, 4): merge every shard"));
  auto other_solver = parts[2];
  for (auto& r : other_solver) r.solver = "ipopt";
  EXPECT_THAT(ErrorOf([&] {
                MergeSweepParts({parts[0], parts[1], other_solver}, {"a.csv", "b.csv", "c.csv"});
              }),
              HasSubstr("incompatible parts: a.csv has solver 'fast' but c.csv"));
  // Same case count, different sweep: a shard of orders {2,3,4} × methods {modal, balanced}
  // merged with shards of orders {2,3} × methods {modal, balanced, coprime}.
  std::vector<SweepRow> other;
  {
    SweepAxes axes;
    axes.orders = {2, 3};
    axes.methods = {ReductionMethod::kModal, ReductionMethod::kBalanced, ReductionMethod::kCoprime};
    axes.grids = {5};
    axes.lyapunov = {LyapunovStructure::kAffine};
    for (const auto& c : EnumerateSweepCases(axes)) {
      SweepRow r = rows[c.index];
      r.order = c.order;
      r.method = model::ToString(c.method);
      other.push_back(r);
    }
  }
  auto other_parts = Shards(other, 3);
  EXPECT_THAT(ErrorOf([&] {
                MergeSweepParts({parts[0], parts[1], other_parts[2]}, {"a.csv", "b.csv", "x.csv"});
              }),
              HasSubstr("not shards of one sweep"));
  EXPECT_THAT(ErrorOf([&] {
                MergeSweepParts({{}, {}}, {"a.csv", "b.csv"});
              }),
              HasSubstr("no rows"));
}

// --- baseline ------------------------------------------------------------------------------------

TEST(SweepBaselineTest, IdenticalSweepPassesAndEveryRowIsCompared) {
  const auto rows = SyntheticRows();
  const BaselineComparison cmp = CompareSweepWithBaseline(rows, rows, 1e-6, "base.csv");
  EXPECT_TRUE(cmp.ok());
  EXPECT_EQ(cmp.compared, static_cast<int>(rows.size()));
}

TEST(SweepBaselineTest, GammaMovedBeyondToleranceIsReportedByRow) {
  const double tol = 1e-6;
  const auto base = SyntheticRows();
  auto cur = base;
  cur[2].gamma *= 1.0 + 10.0 * tol;  // fails
  cur[3].gamma *= 1.0 + 0.5 * tol;   // within tolerance
  cur[4].gamma *= 1.0 - 10.0 * tol;  // fails (downwards too)
  const BaselineComparison cmp = CompareSweepWithBaseline(cur, base, tol, "base.csv");
  ASSERT_EQ(cmp.changes.size(), 2u);
  EXPECT_THAT(cmp.changes[0], HasSubstr(base[2].Label() + ": γ "));
  EXPECT_THAT(cmp.changes[0], HasSubstr("relative change 1e-05 > tolerance 1e-06"));
  EXPECT_THAT(cmp.changes[1], HasSubstr(base[4].Label()));
  // The same with a looser tolerance passes.
  EXPECT_TRUE(CompareSweepWithBaseline(cur, base, 20.0 * tol, "base.csv").ok());
}

TEST(SweepBaselineTest, StatusStabilityAndMissingRowsAreReported) {
  const auto base = SyntheticRows();
  auto cur = base;
  cur[0].status = "failed";
  cur[0].message = "solver fast status error";
  cur[2].full_stable = 1 - cur[2].full_stable;
  cur.erase(cur.begin() + 5);  // missing in this sweep
  SweepRow extra = base[3];
  extra.order = 9;
  cur.push_back(extra);  // missing in the baseline
  const BaselineComparison cmp = CompareSweepWithBaseline(cur, base, 1e-6, "base.csv");
  ASSERT_EQ(cmp.changes.size(), 4u) << ::testing::PrintToString(cmp.changes);
  EXPECT_THAT(cmp.changes[0], HasSubstr(base[0].Label() + ": status ok → failed (solver fast"));
  EXPECT_THAT(cmp.changes[1], HasSubstr(base[2].Label() + ": full-model closed loop"));
  EXPECT_THAT(cmp.changes[2], HasSubstr(base[5].Label() + ": in the baseline, missing in this"));
  EXPECT_THAT(cmp.changes[3], HasSubstr("r=9 balanced grid 5 affine: in this sweep, missing in"));
  EXPECT_EQ(cmp.compared, static_cast<int>(base.size()) - 1);
  // A shard compares only its own rows: the other shards' keys are not "missing".
  const auto halves = Shards(base, 2);
  const auto& shard = halves[0];
  std::vector<std::string> others;
  for (const auto& r : halves[1]) others.push_back(r.Key());
  EXPECT_TRUE(CompareSweepWithBaseline(shard, base, 1e-6, "base.csv", others).ok());
  EXPECT_FALSE(CompareSweepWithBaseline(shard, base, 1e-6, "base.csv").ok());
  // A baseline with a key twice is bad input.
  auto twice = base;
  twice.push_back(base[0]);
  EXPECT_THAT(ErrorOf([&] { CompareSweepWithBaseline(base, twice, 1e-6, "base.csv"); }),
              HasSubstr("base.csv: row " + base[0].Label() + " appears twice"));
}

// --- running -------------------------------------------------------------------------------------

TEST(RunSweepTest, RowsComeInCaseOrderAndDoNotDependOnThreads) {
  SweepAxes axes;
  axes.orders = {1, 2};
  axes.methods = {ReductionMethod::kModal, ReductionMethod::kBalanced};
  axes.grids = {3};
  axes.lyapunov = {LyapunovStructure::kAffine};
  const auto cases = EnumerateSweepCases(axes);
  JobSpec base;
  base.design.synthesis.solver = "fast";
  std::vector<int> finished;
  SweepOptions serial;
  serial.threads = 1;
  serial.on_case_done = [&](const SweepRow&, int done, int total) {
    finished.push_back(done);
    EXPECT_EQ(total, 4);
  };
  const auto one = RunSweep(base, cases, 4, serial);
  EXPECT_EQ(finished, (std::vector<int>{1, 2, 3, 4}));
  SweepOptions parallel;
  parallel.threads = 3;
  const auto three = RunSweep(base, cases, 4, parallel);
  ASSERT_EQ(one.size(), 4u);
  ASSERT_EQ(three.size(), 4u);
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].case_index, static_cast<int>(k));
    EXPECT_EQ(one[k].Label(), cases[k].Label());
    ASSERT_TRUE(one[k].ok()) << one[k].message;
    EXPECT_EQ(one[k].states, 4 * cases[k].order);
    EXPECT_EQ(one[k].solver, "fast");
    EXPECT_EQ(one[k].cases, 4);
    // Certificates, not stored numbers: γ ≥ its pointwise-LQR lower bound.
    EXPECT_GE(one[k].gamma, one[k].gamma_lower_bound * (1.0 - 1e-9));
    EXPECT_GE(one[k].gap_percent, -1e-7);
    EXPECT_GE(one[k].seconds, 0.0);
    // Thread-count independence: bit-identical γ.
    EXPECT_EQ(one[k].gamma, three[k].gamma) << one[k].Label();
    EXPECT_EQ(one[k].gamma_lower_bound, three[k].gamma_lower_bound);
    EXPECT_EQ(one[k].iterations, three[k].iterations);
  }
}

TEST(RunSweepTest, AFailingCaseIsAFailedRowNotAnAbort) {
  SweepCase ok_case;
  ok_case.index = 0;
  ok_case.order = 1;
  ok_case.grid = 3;
  SweepCase bad_case = ok_case;
  bad_case.index = 1;
  bad_case.order = 99;  // more modes than the rotor has: RunSynthesisJob throws
  JobSpec base;
  base.design.synthesis.solver = "fast";
  SweepOptions options;
  options.threads = 2;
  const auto rows = RunSweep(base, {ok_case, bad_case}, 2, options);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].ok()) << rows[0].message;
  EXPECT_EQ(rows[1].status, "failed");
  EXPECT_THAT(rows[1].message, HasSubstr("--orders"));
  EXPECT_TRUE(std::isnan(rows[1].gamma));
  // A cancelled sweep: remaining cases end as failed rows.
  std::atomic<bool> cancel{true};
  options.cancel = &cancel;
  const auto cancelled = RunSweep(base, {ok_case}, 1, options);
  ASSERT_EQ(cancelled.size(), 1u);
  EXPECT_EQ(cancelled[0].status, "failed");
  EXPECT_EQ(cancelled[0].message, "cancelled");
}

TEST(SweepPlotTest, ScriptHasOneSeriesPerMethodWithOrdersSorted) {
  auto rows = SyntheticRows();
  const std::string gp = SweepGnuplotScript(rows, "title_with_underscore");
  EXPECT_THAT(gp, HasSubstr("title 'modal'"));
  EXPECT_THAT(gp, HasSubstr("title 'balanced bound'"));
  EXPECT_THAT(gp, HasSubstr("title\\_with\\_underscore"));
  // Spillover cases (full_stable false, status ok) are marked; the failed row is not.
  EXPECT_THAT(gp, HasSubstr("title 'full model unstable'"));
  const size_t u = gp.find("$unstable << EOD\n");
  ASSERT_NE(u, std::string::npos);
  const std::string header = "$unstable << EOD\n";
  const size_t from = u + header.size();
  const std::string block = gp.substr(from, gp.find("EOD", from) - from);
  int marked = 0;
  for (const auto& r : rows) marked += r.ok() && r.full_stable == 0;
  EXPECT_EQ(std::count(block.begin(), block.end(), '\n'), marked);
  EXPECT_GT(marked, 0);
  // The failed row (case 1: r=2 balanced) is left out: balanced starts at r = 3.
  const size_t s1 = gp.find("$s1 << EOD\n");
  ASSERT_NE(s1, std::string::npos);
  EXPECT_EQ(gp.substr(s1 + 11, 2), "3 ");
}

}  // namespace
}  // namespace gyrosyn::synthesis
