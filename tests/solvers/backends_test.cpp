// Every SDP backend on the shared tiny problems (analytic optima, infeasible, unbounded).
// Checks statuses, optima and certificates: λ_min(F(x)) ≥ 0, Z ⪰ 0, cᵀx − tr(F0 Z) small.
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

using testing::TinyProblem;

double MinEig(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

class BackendTest : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(BackendTest, SolvesTinyProblem) {
  const auto& [solver_name, problem_name] = GetParam();
  std::unique_ptr<SdpSolver> solver = MakeSdpSolver(solver_name);
  std::string why;
  if (!solver->available(&why)) GTEST_SKIP() << solver_name << " unavailable: " << why;
  TinyProblem tiny;
  for (TinyProblem& t : testing::TinyProblems()) {
    if (t.name == problem_name) tiny = std::move(t);
  }
  ASSERT_EQ(tiny.name, problem_name);
  const bool external = FindSdpSolver(solver_name)->external;
  if (external && tiny.native_only) GTEST_SKIP() << "degenerate input, checked for ours only";
  const SdpResult r = solver->Solve(tiny.problem);
  EXPECT_EQ(r.backend, solver_name);
  if (solver_name == "dsdp" && tiny.status == SdpStatus::kUnbounded) {
    // DSDP 5.8 has no unboundedness certificate on this side (external_backend_test.cpp):
    // it must not claim a solution or infeasibility, but cannot give the right status.
    EXPECT_NE(r.status, SdpStatus::kOptimal) << r.BriefReport();
    EXPECT_NE(r.status, SdpStatus::kInfeasible) << r.BriefReport();
    GTEST_SKIP() << "dsdp does not detect unboundedness: " << r.BriefReport();
  }
  if (external && tiny.status == SdpStatus::kOptimal && r.status == SdpStatus::kInaccurate) {
    // SDPA stops in pdFEAS at our 1e-8 target; the solution checks below still apply.
  } else if (tiny.no_interior && r.status == SdpStatus::kInaccurate) {
    // A barrier method solves the relaxation F(x) + εI ⪰ 0 and says so; never "infeasible".
    EXPECT_NE(r.message.find("no strictly feasible point"), std::string::npos) << r.message;
  } else {
    ASSERT_EQ(r.status, tiny.status) << r.BriefReport();
  }
  if (tiny.status != SdpStatus::kOptimal) {
    EXPECT_FALSE(r.message.empty());
    return;
  }
  EXPECT_NEAR(r.objective, tiny.objective, 1e-6 * std::max(1.0, std::abs(tiny.objective)))
      << r.BriefReport();
  if (r.x.size() == 0) return;  // external programs may not report x
  ASSERT_EQ(r.x.size(), tiny.x.size());
  EXPECT_LT((r.x - tiny.x).lpNorm<Eigen::Infinity>(), 1e-3) << r.x.transpose();
  for (int j = 0; j < tiny.problem.num_blocks(); ++j) {
    // Primal-dual solvers approach F(x) ⪰ 0 from outside, the relaxation of a problem without
    // interior by ε ≈ 2e-8: allow that much violation.
    EXPECT_GE(MinEig(tiny.problem.BlockValue(j, r.x)), -1e-7) << "block " << j;
  }
  if (r.Z.empty()) return;
  ASSERT_EQ(static_cast<int>(r.Z.size()), tiny.problem.num_blocks());
  for (const Eigen::MatrixXd& z : r.Z) EXPECT_GE(MinEig(z), -1e-9);
  // Dual feasibility tr(F_i Z) = c_i and a small gap: an independent optimality certificate.
  for (int i = 0; i < tiny.problem.num_vars(); ++i) {
    double trace = 0.0;
    for (int j = 0; j < tiny.problem.num_blocks(); ++j) {
      const SdpBlock& b = tiny.problem.blocks[j];
      for (size_t k = 0; k < b.vars.size(); ++k) {
        if (b.vars[k] == i) trace += (Eigen::MatrixXd(b.F[k]).cwiseProduct(r.Z[j])).sum();
      }
    }
    EXPECT_NEAR(trace, tiny.problem.c(i), 1e-6 * (1.0 + std::abs(tiny.problem.c(i))));
  }
  EXPECT_NEAR(r.objective, r.dual_objective, 1e-6 * std::max(1.0, std::abs(tiny.objective)));
}

std::vector<std::string> ProblemNames() {
  std::vector<std::string> names;
  for (const TinyProblem& t : testing::TinyProblems()) names.push_back(t.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, BackendTest,
                         ::testing::Combine(::testing::ValuesIn(SdpSolverNames()),
                                            ::testing::ValuesIn(ProblemNames())),
                         [](const auto& info) {
                           std::string solver = std::get<0>(info.param);  // "fast-barrier"
                           std::replace(solver.begin(), solver.end(), '-', '_');
                           return solver + "_" + std::get<1>(info.param);
                         });

TEST(BackendNames, EveryNameMakesASolverAndUnknownNamesThrow) {
  const std::vector<std::string> expected = {"ipopt", "newton", "fast", "fast-barrier",
                                             "csdp",  "sdpa",   "dsdp"};
  EXPECT_EQ(SdpSolverNames(), expected);
  ASSERT_EQ(SdpSolverRegistry().size(), expected.size());
  for (const SdpSolverInfo& info : SdpSolverRegistry()) {
    const auto solver = MakeSdpSolver(info.name);
    EXPECT_EQ(solver->name(), info.name);
    EXPECT_FALSE(info.description.empty());
    EXPECT_EQ(FindSdpSolver(info.name), &info);
    for (SdpProblemForm form : {SdpProblemForm::kSdpa, SdpProblemForm::kStructured}) {
      const bool accepted =
          std::find(info.forms.begin(), info.forms.end(), form) != info.forms.end();
      const bool native = std::find(info.native_forms.begin(), info.native_forms.end(), form) !=
                          info.native_forms.end();
      EXPECT_EQ(solver->Supports(form), accepted) << ToString(form);
      EXPECT_EQ(solver->SolvesNatively(form), native) << ToString(form);
    }
    EXPECT_EQ(info.external, info.name == "csdp" || info.name == "sdpa" || info.name == "dsdp");
  }
  EXPECT_EQ(FindSdpSolver("mosek"), nullptr);
  try {
    MakeSdpSolver("mosek");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), UnknownSdpSolverMessage("mosek"));
    EXPECT_EQ(std::string(e.what()),
              "unknown SDP solver 'mosek' (expected one of ipopt, newton, fast, fast-barrier, "
              "csdp, sdpa or dsdp)");
  }
}

TEST(BackendStatus, EveryStatusHasANameAndAContractClass) {
  const std::vector<std::pair<SdpStatus, std::string>> names = {
      {SdpStatus::kNotRun, "not_run"},          {SdpStatus::kOptimal, "optimal"},
      {SdpStatus::kInfeasible, "infeasible"},   {SdpStatus::kUnbounded, "unbounded"},
      {SdpStatus::kInaccurate, "inaccurate"},   {SdpStatus::kIterationLimit, "iteration_limit"},
      {SdpStatus::kTimeLimit, "time_limit"},    {SdpStatus::kNumericalError, "numerical_error"},
      {SdpStatus::kUnavailable, "unavailable"}, {SdpStatus::kInvalidProblem, "invalid_problem"},
      {SdpStatus::kCancelled, "cancelled"}};
  for (const auto& [status, name] : names) {
    EXPECT_EQ(ToString(status), name);
    const std::string cls = ToStatusClass(status);
    const bool failure = name == "iteration_limit" || name == "time_limit" ||
                         name == "numerical_error" || name == "unavailable" ||
                         name == "invalid_problem";
    EXPECT_EQ(cls, failure ? "error" : name);
    EXPECT_EQ(IsSolved(status), name == "optimal" || name == "inaccurate");
  }
  EXPECT_EQ(ToString(SdpProblemForm::kSdpa), "sdpa");
  EXPECT_EQ(ToString(SdpProblemForm::kStructured), "structured");
}

TEST(BackendStatus, InvalidProblemsAndOptionsAreReportedNotThrown) {
  SdpProblem bad = testing::OneByOne().problem;
  bad.c(0) = std::nan("");
  for (const std::string& name : SdpSolverNames()) {
    const SdpResult r = MakeSdpSolver(name)->Solve(bad);
    EXPECT_EQ(r.status, SdpStatus::kInvalidProblem) << name;
    SdpOptions options;
    options.tolerance = std::nan("");
    const SdpResult o = MakeSdpSolver(name)->Solve(testing::OneByOne().problem, options);
    EXPECT_EQ(o.status, SdpStatus::kInvalidProblem) << name;
    EXPECT_NE(o.message.find("tolerance"), std::string::npos) << o.message;
  }
}

TEST(IpoptBackend, KeepsIpoptStatusAndRejectsBadOptions) {
  const TinyProblem tiny = testing::TwoByTwo();
  auto solver = MakeSdpSolver("ipopt");
  const SdpResult ok = solver->Solve(tiny.problem);
  ASSERT_EQ(ok.status, SdpStatus::kOptimal);
  EXPECT_FALSE(ok.backend_status.empty());
  SdpOptions bad;
  bad.backend_options["no_such_ipopt_option"] = "3";
  const SdpResult r = solver->Solve(tiny.problem, bad);
  EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
  EXPECT_NE(r.message.find("no_such_ipopt_option"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace gyrosyn::solvers
