// External backends (csdp, sdpa, dsdp) on the tiny analytic problems, on SDPLIB control1 and
// truss1 against the SDPLIB optima, and their process handling (missing program, time limit,
// cancel flag, option errors, temporary files). Backends whose program is not installed skip.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

const fs::path kSdplib = GYROSYN_SDPLIB_DIR;

std::unique_ptr<SdpSolver> SolverOrSkip(const std::string& name, std::string* why) {
  auto solver = MakeSdpSolver(name);
  if (!solver->available(why)) return nullptr;
  return solver;
}

struct Case {
  std::string backend;
  testing::TinyProblem tiny;
};

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  for (const char* backend : {"csdp", "sdpa", "dsdp"}) {
    for (const testing::TinyProblem& t : testing::TinyProblems()) cases.push_back({backend, t});
  }
  return cases;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.backend << "/" << c.tiny.name; }

class ExternalTinyTest : public ::testing::TestWithParam<Case> {};

TEST_P(ExternalTinyTest, ReachesTheAnalyticSolutionOrTheRightStatus) {
  const Case& c = GetParam();
  std::string why;
  auto solver = SolverOrSkip(c.backend, &why);
  if (!solver) GTEST_SKIP() << why;
  if (c.tiny.native_only) GTEST_SKIP() << "degenerate input, checked for the native backends";
  if (c.backend == "dsdp" && c.tiny.status == SdpStatus::kUnbounded) {
    // DSDP 5.8 stops these with "Infeasible Starting Point" / no verdict: it has no
    // unboundedness certificate for our (its dual) side. Check it does not claim a solution.
    const SdpResult r = solver->Solve(c.tiny.problem);
    EXPECT_NE(r.status, SdpStatus::kOptimal) << r.BriefReport();
    EXPECT_NE(r.status, SdpStatus::kInfeasible) << r.BriefReport();
    GTEST_SKIP() << "dsdp does not detect unboundedness: " << r.BriefReport();
  }
  const SdpResult r = solver->Solve(c.tiny.problem);
  EXPECT_EQ(r.backend, c.backend);
  EXPECT_FALSE(r.backend_status.empty());
  if (c.tiny.status != SdpStatus::kOptimal) {
    EXPECT_EQ(r.status, c.tiny.status) << r.BriefReport();
    EXPECT_EQ(r.x.size(), 0);
    return;
  }
  // SDPA stops some of these at "pdFEAS" (gap 3e-7 > its 1e-8 target): reduced accuracy is
  // acceptable, a wrong value is not.
  ASSERT_TRUE(r.status == SdpStatus::kOptimal || r.status == SdpStatus::kInaccurate)
      << r.BriefReport();
  const double scale = std::max(1.0, std::abs(c.tiny.objective));
  EXPECT_NEAR(r.objective, c.tiny.objective, 1e-6 * scale) << r.BriefReport();
  EXPECT_NEAR(r.dual_objective, c.tiny.objective, 1e-6 * scale) << r.BriefReport();
  EXPECT_GE(r.iterations, 1);
  EXPECT_GT(r.seconds, 0.0);
  ASSERT_EQ(r.x.size(), c.tiny.x.size());
  EXPECT_LT((r.x - c.tiny.x).norm(), 1e-4) << r.x.transpose();
  EXPECT_NEAR(r.objective, c.tiny.problem.c.dot(r.x), 1e-12 * scale);
  EXPECT_LT(r.errors.dual_infeasibility, 1e-6);  // F(x) ⪰ 0
  EXPECT_NEAR(r.duality_gap, std::abs(r.objective - r.dual_objective), 1e-15);
  const bool has_diagonal = std::any_of(c.tiny.problem.blocks.begin(), c.tiny.problem.blocks.end(),
                                        [](const SdpBlock& b) { return b.diagonal; });
  if (c.backend == "dsdp" && has_diagonal) {
    EXPECT_TRUE(r.Z.empty());  // DSDP renumbers LP blocks in its solution file
    return;
  }
  // Certificates: the dual matrices are PSD and satisfy tr(F_i Z) = c_i.
  ASSERT_EQ(static_cast<int>(r.Z.size()), c.tiny.problem.num_blocks());
  EXPECT_LT(r.errors.primal_infeasibility, 1e-6);
  EXPECT_LT(r.errors.primal_cone, 1e-6);
  EXPECT_LT(r.errors.gap, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Backends, ExternalTinyTest, ::testing::ValuesIn(AllCases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.backend + "_" + info.param.tiny.name;
                         });

class ExternalSdplibTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExternalSdplibTest, MatchesTheSdplibOptima) {
  std::string why;
  auto solver = SolverOrSkip(GetParam(), &why);
  if (!solver) GTEST_SKIP() << why;
  if (!fs::is_directory(kSdplib)) FAIL() << "no SDPLIB folder (tests/data/sdplib)";
  // Optima from the SDPLIB table (README_SDPLIB.md), 7 significant digits.
  for (const auto& [name, optimum] :
       std::vector<std::pair<std::string, double>>{{"control1", 17.78463}, {"truss1", -8.999996}}) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile((kSdplib / (name + ".dat-s")).string());
    SdpOptions options;
    options.time_limit = 60.0;
    const SdpResult r = solver->Solve(p, options);
    ASSERT_TRUE(r.status == SdpStatus::kOptimal || r.status == SdpStatus::kInaccurate)
        << r.BriefReport();
    // The table's 7 digits allow 5e-7 relative; the solvers' own tolerances ~1e-7.
    EXPECT_NEAR(r.objective, optimum, 1e-6 * std::abs(optimum)) << r.BriefReport();
    EXPECT_EQ(r.x.size(), p.num_vars());
    EXPECT_LT(r.errors.dual_infeasibility, 1e-6) << "F(x) not PSD";
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, ExternalSdplibTest, ::testing::Values("csdp", "sdpa", "dsdp"));

// Sets an environment variable for the lifetime of the object.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) {
      had_ = true;
      old_ = old;
    }
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had_) {
      ::setenv(name_, old_.c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

TEST(ExternalBackendTest, MissingProgramIsUnavailableWithTheReason) {
  ScopedEnv path("PATH", "/nonexistent-gyrosyn-dir");
  for (const auto& [name, program] : std::vector<std::pair<std::string, std::string>>{
           {"csdp", "csdp"}, {"sdpa", "sdpa"}, {"dsdp", "dsdp5"}}) {
    auto solver = MakeSdpSolver(name);
    std::string why;
    EXPECT_FALSE(solver->available(&why));
    EXPECT_EQ(why, "program '" + program + "' not found on PATH");
    const SdpResult r = solver->Solve(testing::OneByOne().problem);
    EXPECT_EQ(r.status, SdpStatus::kUnavailable);
    EXPECT_THAT(r.message, HasSubstr("not found on PATH"));
  }
}

TEST(ExternalBackendTest, TemporaryFilesAreRemoved) {
  const fs::path dir =
      fs::temp_directory_path() / ("gyrosyn-ext-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    ScopedEnv tmp("TMPDIR", dir.string());
    for (const char* name : {"csdp", "sdpa", "dsdp"}) {
      std::string why;
      auto solver = SolverOrSkip(name, &why);
      if (!solver) continue;
      const SdpResult r = solver->Solve(testing::TwoByTwo().problem);
      EXPECT_TRUE(IsSolved(r.status)) << r.BriefReport();
      EXPECT_TRUE(fs::is_empty(dir)) << name << " left files in " << dir;
    }
  }
  fs::remove_all(dir);
}

TEST(ExternalBackendTest, UnknownOrNonNumericOptionsAreErrors) {
  for (const char* name : {"csdp", "sdpa", "dsdp"}) {
    std::string why;
    auto solver = SolverOrSkip(name, &why);
    if (!solver) continue;
    SdpOptions options;
    options.backend_options["no_such_option"] = "1";
    SdpResult r = solver->Solve(testing::OneByOne().problem, options);
    EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
    EXPECT_THAT(r.message, HasSubstr("unknown " + std::string(name) + " option 'no_such_option'"));
    options.backend_options.clear();
    const std::string key = std::string(name) == "csdp"   ? "objtol"
                            : std::string(name) == "sdpa" ? "epsilonStar"
                                                          : "gaptol";
    options.backend_options[key] = "1e-3; rm -rf /";
    r = solver->Solve(testing::OneByOne().problem, options);
    EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
    EXPECT_THAT(r.message, HasSubstr("must be a number"));
    // A valid override is passed through: a loose tolerance still solves.
    options.backend_options[key] = "1e-4";
    r = solver->Solve(testing::OneByOne().problem, options);
    EXPECT_TRUE(r.status == SdpStatus::kOptimal || r.status == SdpStatus::kInaccurate)
        << r.BriefReport();
    EXPECT_NEAR(r.objective, 1.0, 1e-3);
  }
}

TEST(ExternalBackendTest, CancelFlagAndTimeLimitStopTheProgram) {
  if (!fs::is_directory(kSdplib)) FAIL() << "no SDPLIB folder (tests/data/sdplib)";
  const SdpProblem p = ReadSdpaFile((kSdplib / "control5.dat-s").string());
  for (const char* name : {"csdp", "sdpa", "dsdp"}) {
    std::string why;
    auto solver = SolverOrSkip(name, &why);
    if (!solver) continue;
    SCOPED_TRACE(name);
    std::atomic<bool> cancel{true};
    SdpOptions options;
    options.cancel = &cancel;
    SdpResult r = solver->Solve(p, options);
    EXPECT_EQ(r.status, SdpStatus::kCancelled) << r.BriefReport();
    // control5 takes about 0.5 s single-threaded; a 0.02 s limit must stop it.
    SdpOptions limited;
    limited.time_limit = 0.02;
    r = solver->Solve(p, limited);
    EXPECT_EQ(r.status, SdpStatus::kTimeLimit) << r.BriefReport();
    EXPECT_THAT(r.message, HasSubstr("time limit"));
    EXPECT_LT(r.seconds, 5.0);
  }
}

}  // namespace
}  // namespace gyrosyn::solvers
