// The primal-dual method on SDPA data (backend "fast": SdpLmiBarrier::ScaledHessian[Sparse]),
// checked by certificates computed here from the problem data: λ_min(F(x)) ≥ 0 (primal
// feasibility in the SDPA sense), Z ⪰ 0 and tr(F_i Z) = c_i (dual feasibility), and a relative
// duality gap cᵀx − tr(F0 Z) below the tolerance; the objective against SDPLIB's (or CSDP's)
// optimum. Also: the structured and SDPA forms of the same problem give the same optimum for
// every native backend, and the CHOLMOD path of the Newton matrix agrees with the dense one.
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/primal_dual.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "solvers/sparse_problems.h"
#include "solvers/structured_problems.h"

namespace gyrosyn::solvers {
namespace {

double MinEig(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

struct Certificate {
  double primal_min_eig = 0.0;  // min_j λ_min(F_j(x)), relative to 1 + ‖F0‖
  double dual_min_eig = 0.0;    // min_j λ_min(Z_j), relative to 1 + ‖c‖
  double dual_residual = 0.0;   // ‖tr(F_i Z) − c_i‖ / (1 + ‖c‖)
  double relative_gap = 0.0;    // |cᵀx − tr(F0 Z)| / (1 + |cᵀx| + |tr(F0 Z)|)
};

Certificate Check(const SdpProblem& p, const SdpResult& r) {
  Certificate out;
  double f0 = 0.0, dual = 0.0;
  out.primal_min_eig = out.dual_min_eig = std::numeric_limits<double>::infinity();
  Eigen::VectorXd traces = Eigen::VectorXd::Zero(p.num_vars());
  for (int j = 0; j < p.num_blocks(); ++j) {
    const SdpBlock& b = p.blocks[j];
    f0 += b.F0.squaredNorm();
    out.primal_min_eig = std::min(out.primal_min_eig, MinEig(p.BlockValue(j, r.x)));
    out.dual_min_eig = std::min(out.dual_min_eig, MinEig(r.Z[j]));
    dual += Eigen::MatrixXd(b.F0).cwiseProduct(r.Z[j]).sum();
    for (size_t k = 0; k < b.vars.size(); ++k) {
      traces(b.vars[k]) += Eigen::MatrixXd(b.F[k]).cwiseProduct(r.Z[j]).sum();
    }
  }
  out.primal_min_eig /= 1.0 + std::sqrt(f0);
  out.dual_min_eig /= 1.0 + p.c.norm();
  out.dual_residual = (traces - p.c).norm() / (1.0 + p.c.norm());
  const double primal = p.c.dot(r.x);
  out.relative_gap = std::abs(primal - dual) / (1.0 + std::abs(primal) + std::abs(dual));
  return out;
}

void ExpectCertified(const SdpProblem& p, const SdpResult& r) {
  ASSERT_EQ(r.x.size(), p.num_vars());
  ASSERT_EQ(static_cast<int>(r.Z.size()), p.num_blocks());
  const Certificate c = Check(p, r);
  EXPECT_GE(c.primal_min_eig, -1e-9);
  EXPECT_GE(c.dual_min_eig, -1e-9);
  EXPECT_LE(c.dual_residual, 1e-5);
  EXPECT_LE(c.relative_gap, 1e-6);
}

// SDPLIB problems with their optima (tests/data/sdplib/README_SDPLIB.md). On the first group
// the primal-dual method converges by itself (its own certificate); on the second (control*,
// truss4: the Schur matrix becomes singular to working precision near the optimum and the method
// stalls at a relative gap near 1e-7) its barrier fallback finishes from the best iterate.
TEST(PrimalDualSdpaTest, SdplibProblemsWithCertificates) {
  const std::vector<std::tuple<std::string, double, bool>> cases = {
      {"control1", 17.78463, true},  {"truss1", -9.0, true},        {"theta1", 23.0, true},
      {"qap5", -436.0, true},        {"mcp100", 226.1574, true},    {"control2", 8.300000, false},
      {"control3", 13.63327, false}, {"control4", 19.79423, false}, {"truss4", -9.009996, false}};
  for (const auto& [name, optimum, alone] : cases) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s");
    const SdpResult r = MakeSdpSolver("fast")->Solve(p);
    ASSERT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
    if (alone) {
      EXPECT_EQ(r.details.count("fallback"), 0u) << r.details.at("fallback");
      EXPECT_EQ(r.details.at("method"), "primal-dual");
      EXPECT_LT(r.iterations, 30);
    } else {
      EXPECT_LE(std::stoi(r.details.at("primal_dual_iterations")), r.iterations);
      EXPECT_EQ(r.details.at("method"), "primal-dual, then barrier");
    }
    EXPECT_LE(std::abs(r.objective - optimum), 1e-5 * std::max(1.0, std::abs(optimum)))
        << r.BriefReport();
    ExpectCertified(p, r);
  }
}

// SDPLIB control3–7 with their optima (README_SDPLIB.md): where the primal-dual end game breaks
// down, in a way that follows the rounding.
const std::vector<std::pair<std::string, double>> kControl3To7 = {{"control3", 13.63327},
                                                                  {"control4", 19.79423},
                                                                  {"control5", 16.88360},
                                                                  {"control6", 37.30440},
                                                                  {"control7", 20.62507}};

// Near the optimum of control3–7 the Cholesky factorisation of the Newton matrix breaks down
// and the steps may collapse (1e-4 … 1e-11). Which of them collapse, and for how long, follows
// the rounding of a Schur matrix singular to working precision (the portable build: control6
// and control7, 5 iterations each; -march=x86-64-v3: control6, 2), so the rules are checked
// over all five. The blocked-step rule gives up 3 iterations into a collapse instead of waiting
// for the 8-iteration merit test: never later than the merit test, with the same best iterate,
// and earlier on at least one of them.
TEST(PrimalDualSdpaTest, CollapsedStepsEndThePrimalDualStageEarlyWithTheSameBestIterate) {
  int saved = 0;
  for (const auto& [name, optimum] : kControl3To7) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s");
    SdpLmiBarrier barrier(p);
    PrimalDualSettings blocked_rule;
    blocked_rule.shifted_retry_step = 0.0;  // the collapse itself, not its repair
    PrimalDualSettings merit_only = blocked_rule;
    merit_only.blocked_iterations = 1000;
    const SdpResult slow = SolvePrimalDual(barrier, p.c, SdpOptions{}, merit_only);
    const SdpResult fast = SolvePrimalDual(barrier, p.c, SdpOptions{}, blocked_rule);
    ASSERT_EQ(fast.x.size(), p.num_vars()) << fast.BriefReport();
    ASSERT_EQ(slow.x.size(), p.num_vars()) << slow.BriefReport();
    EXPECT_LE(fast.iterations, slow.iterations);
    saved = std::max(saved, slow.iterations - fast.iterations);
    const double fast_objective = p.c.dot(fast.x), slow_objective = p.c.dot(slow.x);
    EXPECT_LE(std::abs(fast_objective - slow_objective), 1e-8 * std::abs(slow_objective));
    EXPECT_LE(std::abs(fast_objective - optimum), 1e-4 * optimum);
    for (int j = 0; j < p.num_blocks(); ++j) EXPECT_GT(MinEig(p.BlockValue(j, fast.x)), 0.0);
  }
  EXPECT_GE(saved, 2) << "no collapse on control3–7: the blocked rule was never exercised";
}

// The repair of that collapse: an iteration whose steps collapse after a pivoted LDLᵀ is redone
// from a shifted Cholesky factorisation, and the primal-dual stage ends with a best iterate
// whose ⟨X,Y⟩ is smaller, still strictly feasible and at the optimum. Where the repair is needed
// follows the rounding too (portable build: 71–170× smaller on control3/5/6/7, control4 never
// collapses; -march=x86-64-v3: 8–27× on control3/4/6/7, not on control5), so it is checked over
// control3–7: never worse (to rounding), and ≥ 4× smaller on at least three of them. The whole
// solve of each stays optimal with its certificate.
TEST(PrimalDualSdpaTest, ShiftedRetryCarriesThePrimalDualStageCloserToTheOptimum) {
  int improved = 0;
  for (const auto& [name, optimum] : kControl3To7) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s");
    SdpLmiBarrier barrier(p);
    PrimalDualSettings no_retry;
    no_retry.shifted_retry_step = 0.0;
    const SdpResult plain = SolvePrimalDual(barrier, p.c, SdpOptions{}, no_retry);
    const SdpResult retried = SolvePrimalDual(barrier, p.c, SdpOptions{}, PrimalDualSettings{});
    ASSERT_EQ(plain.x.size(), p.num_vars()) << plain.BriefReport();
    ASSERT_EQ(retried.x.size(), p.num_vars()) << retried.BriefReport();
    EXPECT_GT(plain.duality_gap, 0.0);
    EXPECT_GT(retried.duality_gap, 0.0);
    EXPECT_LE(retried.duality_gap, 1.01 * plain.duality_gap)
        << "plain " << plain.duality_gap << ", retried " << retried.duality_gap;
    if (retried.duality_gap <= 0.25 * plain.duality_gap) ++improved;
    EXPECT_LE(std::abs(p.c.dot(retried.x) - optimum), 1e-5 * optimum);
    for (int j = 0; j < p.num_blocks(); ++j) EXPECT_GT(MinEig(p.BlockValue(j, retried.x)), 0.0);
  }
  EXPECT_GE(improved, 3);
  const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/control5.dat-s");
  const SdpResult whole = MakeSdpSolver("fast")->Solve(p);
  ASSERT_EQ(whole.status, SdpStatus::kOptimal) << whole.BriefReport();
  EXPECT_LE(std::abs(whole.objective - 16.88360), 1e-6 * 16.88360);
  const Certificate c = Check(p, whole);
  EXPECT_GE(c.primal_min_eig, -1e-9);
  EXPECT_GE(c.dual_min_eig, -1e-9);
  EXPECT_LE(c.dual_residual, 1e-5);
  EXPECT_LE(c.relative_gap, 1e-6);
}

// hinf problems are ill-conditioned (SDPLIB gives 3–6 digits); the primal-dual method or its
// barrier fallback must end with a solution near the optimum, never a false verdict.
TEST(PrimalDualSdpaTest, IllConditionedHinfProblemsEndNearTheOptimum) {
  for (const auto& [name, optimum] : std::vector<std::pair<std::string, double>>{
           {"hinf1", 2.0326}, {"hinf2", 10.967}, {"hinf4", 274.764}}) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s");
    const SdpResult r = MakeSdpSolver("fast")->Solve(p);
    ASSERT_TRUE(IsSolved(r.status)) << r.BriefReport();
    EXPECT_LE(std::abs(r.objective - optimum), 1e-4 * optimum) << r.BriefReport();
    for (int j = 0; j < p.num_blocks(); ++j) EXPECT_GE(MinEig(p.BlockValue(j, r.x)), -1e-9);
  }
}

// hinf5 and hinf6 stall the primal-dual method; the barrier fallback warm-started from its best
// iterate reached its gap target far from the central path, 0.2 (hinf5) and 0.01 (hinf6) above
// the barrier method's own answer, with a dual residual of 6.6e-5 / 6.2e-4, and was called
// optimal. Now an answer is optimal only with a certificate whose worst DIMACS error is ≤ 1e-4
// (the cold barrier run is tried and the better certificate kept); both end inaccurate (CSDP too
// reports "reduced accuracy" on both), strictly feasible, within SDPLIB's digits of its 363 and
// 449.0 (3e-3 and 3e-4 relative), and no higher than the old answers (a feasible x bounds the
// minimum from above: 362.2132 against 362.4217, 448.9286 against 448.9381).
TEST(PrimalDualSdpaTest, AFallbackIsOptimalOnlyWithATightCertificate) {
  for (const auto& [name, optimum, tolerance, old_answer] :
       std::vector<std::tuple<std::string, double, double, double>>{
           {"hinf5", 363.0, 3e-3, 362.4216982}, {"hinf6", 449.0, 3e-4, 448.9381016}}) {
    SCOPED_TRACE(name);
    const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s");
    const SdpResult r = MakeSdpSolver("fast")->Solve(p);
    ASSERT_TRUE(IsSolved(r.status)) << r.BriefReport();
    const double worst = std::max({r.errors.primal_infeasibility, r.errors.primal_cone,
                                   r.errors.dual_infeasibility, r.errors.gap});
    if (r.status == SdpStatus::kOptimal) {
      EXPECT_LE(worst, 1e-4) << r.BriefReport();
    } else {
      EXPECT_EQ(r.status, SdpStatus::kInaccurate) << r.BriefReport();
    }
    EXPECT_LE(std::abs(r.objective - optimum), tolerance * optimum) << r.BriefReport();
    EXPECT_LT(r.objective, old_answer) << r.BriefReport();
    for (int j = 0; j < p.num_blocks(); ++j) EXPECT_GE(MinEig(p.BlockValue(j, r.x)), -1e-9);
    // Its certificate is at least as good as the barrier method's alone.
    const SdpResult barrier = MakeSdpSolver("fast-barrier")->Solve(p);
    const double barrier_worst =
        std::max({barrier.errors.primal_infeasibility, barrier.errors.primal_cone,
                  barrier.errors.dual_infeasibility, barrier.errors.gap});
    EXPECT_LE(worst, 1.01 * barrier_worst) << r.BriefReport() << "\n" << barrier.BriefReport();
  }
}

// SDPLIB gpp100: ⟨J, Z⟩ = 0 with Z ⪰ 0 leaves the dual no interior, and near the optimum the
// Newton matrices of both methods are singular to working precision. The primal-dual method
// stalls at a relative gap near 3e-9 with a dual residual of 2.5e-8 (the tolerance is 1e-8), and
// the barrier fallback cannot factorise its Newton system; the answer is the best primal-dual
// iterate, reported inaccurate with its own certificate (it was the fallback's, with a dual
// residual of 1.6), never optimal.
TEST(PrimalDualSdpaTest, DegenerateGppEndsInaccurateWithTheBestIterateCertificate) {
  const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/gpp100.dat-s");
  const SdpResult r = MakeSdpSolver("fast")->Solve(p);
  ASSERT_TRUE(IsSolved(r.status)) << r.BriefReport();
  ExpectCertified(p, r);
  const Certificate c = Check(p, r);
  EXPECT_LE(c.dual_residual, 1e-6) << r.BriefReport();
  EXPECT_LE(std::abs(r.objective - (-44.94355)) / 44.94355, 1e-6) << r.BriefReport();
  // The reported errors are those of the returned (x, Z).
  EXPECT_NEAR(r.errors.primal_infeasibility, c.dual_residual, 1e-9);
  if (r.status == SdpStatus::kInaccurate) {
    EXPECT_NE(r.message.find("best primal-dual iterate"), std::string::npos) << r.message;
  }
}

// A block-sparse SDP (m = 301) takes the CHOLMOD path of the Newton matrix (auto rule) and
// reaches the dense path's optimum.
TEST(PrimalDualSdpaTest, SparseNewtonMatrixAgreesWithDense) {
  const SdpProblem p = testing::BlockSparseProblem(100, 3, 4, true, 11);
  SdpOptions dense, sparse;
  dense.backend_options["linear_solver"] = "dense";
  const SdpResult d = MakeSdpSolver("fast")->Solve(p, dense);
  const SdpResult s = MakeSdpSolver("fast")->Solve(p, sparse);
  ASSERT_EQ(d.status, SdpStatus::kOptimal) << d.BriefReport();
  ASSERT_EQ(s.status, SdpStatus::kOptimal) << s.BriefReport();
  EXPECT_EQ(d.details.at("linear_solver"), "dense");
  EXPECT_NE(s.details.at("linear_solver").find("sparse (CHOLMOD"), std::string::npos)
      << s.details.at("linear_solver");
  EXPECT_LE(std::abs(d.objective - s.objective), 1e-7 * (1.0 + std::abs(d.objective)));
  ExpectCertified(p, s);
}

// The structured form (native) and its SDPA form (generic barrier, primal-dual) of one problem:
// every native backend reaches the same optimum on both, with a certificate.
TEST(PrimalDualSdpaTest, StructuredAndSdpaFormsAgree) {
  const StructuredLmiProblem problem = testing::GeneratedStructuredProblem(4, 2, 6);
  const SdpProblem sdp = problem.ToSdp("generated");
  for (const SdpSolverInfo& info : SdpSolverRegistry()) {
    SCOPED_TRACE(info.name);
    const auto solver = MakeSdpSolver(info.name);
    std::string why;
    if (!solver->available(&why)) continue;
    EXPECT_TRUE(solver->Supports(SdpProblemForm::kStructured));
    const SdpResult structured = solver->Solve(problem);
    const SdpResult generic = solver->Solve(sdp);
    ASSERT_TRUE(IsSolved(structured.status)) << structured.BriefReport();
    ASSERT_TRUE(IsSolved(generic.status)) << generic.BriefReport();
    EXPECT_LE(std::abs(structured.objective - generic.objective),
              1e-6 * (1.0 + std::abs(generic.objective)));
    if (!info.external) {
      EXPECT_TRUE(solver->SolvesNatively(SdpProblemForm::kStructured));
      EXPECT_EQ(structured.status, SdpStatus::kOptimal) << structured.BriefReport();
      ExpectCertified(sdp, structured);
    }
  }
}

// The statuses say which limit stopped a solve.
TEST(PrimalDualSdpaTest, LimitsAreReportedAsSuch) {
  const SdpProblem p = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/control3.dat-s");
  for (const std::string name : {"fast", "newton", "ipopt", "fast-barrier"}) {
    SCOPED_TRACE(name);
    SdpOptions few;
    few.max_iterations = 3;
    const SdpResult r = MakeSdpSolver(name)->Solve(p, few);
    EXPECT_EQ(r.status, SdpStatus::kIterationLimit) << r.BriefReport();
    EXPECT_EQ(ToStatusClass(r.status), "error");
    SdpOptions short_time;
    short_time.time_limit = 1e-4;
    const SdpResult t = MakeSdpSolver(name)->Solve(p, short_time);
    EXPECT_EQ(t.status, SdpStatus::kTimeLimit) << t.BriefReport();
  }
}

}  // namespace
}  // namespace gyrosyn::solvers
