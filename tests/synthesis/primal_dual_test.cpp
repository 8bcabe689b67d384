// The primal-dual (NT) method of solvers/primal_dual.h on structured LMIs: its Newton matrix
// against a brute-force trace formula, its optimum and certificate against the barrier method,
// and its refusal to claim optimality on infeasible or unbounded problems.
#include <atomic>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/primal_dual.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "synthesis/lmi_test_plants.h"
// Internal header of the synthesis module (the structured form of the LMIs).
#include "../../synthesis/core/src/lmi_structure.h"

namespace gyrosyn {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using solvers::SdpResult;
using solvers::SdpStatus;
using solvers::StructuredLmiBarrier;
using solvers::StructuredLmiProblem;
using testing::RandomMatrix;

solvers::ScaledNewtonMatrix NewtonMatrixOf(StructuredLmiBarrier* barrier) {
  return [barrier](const std::vector<MatrixXd>& G, MatrixXd* M) {
    return barrier->ScaledHessian(G, M);
  };
}

SdpResult SolvePd(StructuredLmiBarrier* barrier, const solvers::SdpOptions& options = {}) {
  return solvers::SolvePrimalDual(*barrier, barrier->problem().c(), NewtonMatrixOf(barrier),
                                  options);
}

SdpResult SolveWithBarrier(StructuredLmiBarrier* barrier) {
  auto centering = solvers::MakeNewtonCentering();
  return solvers::SolveBarrier(*barrier, barrier->problem().c(), *centering, {});
}

synthesis::internal::GainScheduledStructure Structure(synthesis::LyapunovStructure structure,
                                                      synthesis::GammaMode mode, int grid) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  synthesis::SynthesisOptions opts;
  opts.grid_points = grid;
  opts.lyapunov = structure;
  opts.gamma_mode = mode;
  return synthesis::internal::BuildStructure(plant, opts,
                                             synthesis::internal::SynthesisSpeeds(plant, opts));
}

TEST(PrimalDualTest, ScaledHessianMatchesTheTraceFormula) {
  const auto s =
      Structure(synthesis::LyapunovStructure::kAffine, synthesis::GammaMode::kPhysical, 3);
  StructuredLmiBarrier barrier(s.problem);
  const int m = barrier.num_vars();
  const int nb = barrier.num_blocks();
  std::mt19937 rng(5);
  std::vector<MatrixXd> G(static_cast<size_t>(nb));
  for (int j = 0; j < nb; ++j) {
    const MatrixXd a = RandomMatrix(barrier.block_dim(j), barrier.block_dim(j), &rng);
    G[j] = a * a.transpose() + MatrixXd::Identity(a.rows(), a.rows());
  }
  MatrixXd M;
  ASSERT_TRUE(barrier.ScaledHessian(G, &M));
  ASSERT_EQ(M.rows(), m);
  // M_ik = Σ_j tr(G_j L_ij G_j L_kj) with L_ij = F_j(e_i) − F_j(0).
  const VectorXd zero = VectorXd::Zero(m);
  std::vector<std::vector<MatrixXd>> L(static_cast<size_t>(m));
  for (int i = 0; i < m; ++i) {
    const VectorXd e = VectorXd::Unit(m, i);
    for (int j = 0; j < nb; ++j)
      L[i].push_back(barrier.BlockValue(j, e) - barrier.BlockValue(j, zero));
  }
  double worst = 0.0;
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k <= i; ++k) {
      double expected = 0.0;
      for (int j = 0; j < nb; ++j) expected += (G[j] * L[i][j] * G[j] * L[k][j]).trace();
      worst = std::max(worst, std::abs(M(i, k) - expected) / (1.0 + std::abs(expected)));
      ASSERT_DOUBLE_EQ(M(i, k), M(k, i));
    }
  }
  EXPECT_LT(worst, 1e-10);
  // Wrong sizes are refused.
  G.pop_back();
  EXPECT_FALSE(barrier.ScaledHessian(G, &M));
}

TEST(PrimalDualTest, MatchesTheBarrierMethodWithACertificate) {
  for (auto structure :
       {synthesis::LyapunovStructure::kAffine, synthesis::LyapunovStructure::kConstant,
        synthesis::LyapunovStructure::kPaper}) {
    for (auto mode : {synthesis::GammaMode::kPhysical, synthesis::GammaMode::kPaper}) {
      SCOPED_TRACE(synthesis::ToString(structure) + "/" + synthesis::ToString(mode));
      const auto s = Structure(structure, mode, 5);
      StructuredLmiBarrier barrier(s.problem);
      const SdpResult pd = SolvePd(&barrier);
      const SdpResult reference = SolveWithBarrier(&barrier);
      ASSERT_EQ(pd.status, SdpStatus::kOptimal) << pd.message;
      ASSERT_EQ(reference.status, SdpStatus::kOptimal) << reference.message;
      EXPECT_NEAR(pd.objective, reference.objective, 1e-7 * std::abs(reference.objective));
      EXPECT_LT(pd.iterations, reference.iterations);
      // x strictly feasible, Y = Z positive definite and dual feasible, gap small.
      double value = 0.0;
      EXPECT_TRUE(barrier.Evaluate(pd.x, &value));
      ASSERT_EQ(static_cast<int>(pd.Z.size()), barrier.num_blocks());
      for (const MatrixXd& z : pd.Z) {
        EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(z).eigenvalues()(0), 0.0);
      }
      VectorXd adjoint;
      barrier.Adjoint(pd.Z, &adjoint);
      const VectorXd& c = s.problem.c();
      EXPECT_LT((adjoint - c).norm(), 1e-8 * (1.0 + c.norm()));
      EXPECT_LE(pd.objective - pd.dual_objective,
                1e-8 * (1.0 + std::abs(pd.objective) + std::abs(pd.dual_objective)));
      EXPECT_GE(pd.objective - pd.dual_objective, -1e-9 * std::abs(pd.objective));
    }
  }
}

TEST(PrimalDualTest, StrictlyFeasibleWarmStartIsUsed) {
  const auto s =
      Structure(synthesis::LyapunovStructure::kAffine, synthesis::GammaMode::kPhysical, 5);
  StructuredLmiBarrier barrier(s.problem);
  const SdpResult cold = SolvePd(&barrier);
  ASSERT_EQ(cold.status, SdpStatus::kOptimal) << cold.message;
  // A strictly feasible point: the barrier's phase-I/early iterate is not exposed, so use the
  // cold solution moved inside by the synthesis warm-start rule (X, Y shrunk, Z enlarged).
  synthesis::LyapunovSolution previous = synthesis::internal::ExtractSolution(s, cold.x);
  previous.X0 *= 1.0 / 1.01;
  previous.XP *= 1.0 / 1.01;
  previous.Y0 *= 1.0 / 1.01;
  previous.YP *= 1.0 / 1.01;
  previous.Z =
      1.01 * (previous.Z + 0.01 * MatrixXd::Identity(previous.Z.rows(), previous.Z.rows()));
  VectorXd start;
  ASSERT_TRUE(synthesis::internal::FlattenSolution(s, previous, &start));
  double value = 0.0;
  ASSERT_TRUE(barrier.Evaluate(start, &value));
  solvers::SdpOptions options;
  options.warm_start = &start;
  const SdpResult warm = SolvePd(&barrier, options);
  ASSERT_EQ(warm.status, SdpStatus::kOptimal) << warm.message;
  EXPECT_NEAR(warm.objective, cold.objective, 1e-7 * std::abs(cold.objective));
}

// One symmetric 1×1 variable v: blocks v ≥ 0 and −1 − v ≥ 0 (infeasible), or only v ≥ 0 with
// objective −v (unbounded).
StructuredLmiProblem ScalarProblem(bool infeasible) {
  StructuredLmiProblem p;
  const int v = p.AddVariable("v", 1, 1, true);
  const MatrixXd half = MatrixXd::Constant(1, 1, 0.5), one = MatrixXd::Ones(1, 1);
  const int b0 = p.AddBlock(MatrixXd::Zero(1, 1));
  p.AddTerm(b0, half, one, {{v, 1.0}});  // He(½ v) = v
  if (infeasible) {
    const int b1 = p.AddBlock(-MatrixXd::Ones(1, 1));
    p.AddTerm(b1, -half, one, {{v, 1.0}});  // −1 − v
    p.AddObjective(v, one);
  } else {
    p.AddObjective(v, -one);
  }
  return p;
}

TEST(PrimalDualTest, InfeasibleAndUnboundedProblemsAreNotReportedOptimal) {
  for (bool infeasible : {true, false}) {
    SCOPED_TRACE(infeasible ? "infeasible" : "unbounded");
    StructuredLmiBarrier barrier(ScalarProblem(infeasible));
    const SdpResult pd = SolvePd(&barrier);
    EXPECT_EQ(solvers::ToStatusClass(pd.status), "error") << solvers::ToString(pd.status);
    EXPECT_FALSE(pd.message.empty());
    // The barrier method, the fallback of the fast path, certifies what it is.
    const SdpResult reference = SolveWithBarrier(&barrier);
    EXPECT_EQ(reference.status, infeasible ? SdpStatus::kInfeasible : SdpStatus::kUnbounded)
        << reference.message;
  }
}

TEST(PrimalDualTest, CancelFlagStopsTheSolve) {
  const auto s =
      Structure(synthesis::LyapunovStructure::kAffine, synthesis::GammaMode::kPhysical, 3);
  StructuredLmiBarrier barrier(s.problem);
  std::atomic<bool> cancel{true};
  solvers::SdpOptions options;
  options.cancel = &cancel;
  EXPECT_EQ(SolvePd(&barrier, options).status, SdpStatus::kCancelled);
}

}  // namespace
}  // namespace gyrosyn
