// The sparse (CHOLMOD) Newton path: the Hessian structure is exact (sparse vs dense Hessian at
// random feasible points, also for the phase-I wrapper), the CHOLMOD wrapper reports failures
// instead of aborting, generated block-sparse SDPs give the dense path's optimum (and CSDP's when
// installed) with the auto rule choosing sparse, and SDPLIB problems solved with the sparse path
// forced still reach their known optima.
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "../solvers/src/sparse_cholesky.h"
#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "solvers/sparse_problems.h"

namespace gyrosyn::solvers {
namespace {

using testing::BlockSparseProblem;

// The x̂ of BlockSparseProblem is not returned; find a strictly feasible point by solving the
// problem's analytic-centre-ish start: the dense newton backend's optimum moved towards the
// interior is overkill, so use phase I through SolveBarrier with c = 0 and a loose tolerance.
Eigen::VectorXd FeasiblePoint(const SdpProblem& problem) {
  SdpLmiBarrier barrier(problem);
  auto newton = MakeNewtonCentering();
  SdpOptions options;
  options.tolerance = 1e-2;
  const SdpResult r =
      SolveBarrier(barrier, Eigen::VectorXd::Zero(problem.num_vars()), *newton, options);
  return r.x;
}

// Checks the structure against the dense Hessian at x: every dense entry outside the structure
// is exactly zero, every structural entry equals the dense one to 1e-12 (relative to the
// largest entry) and is nonzero (the structure is not padded).
void ExpectSparseMatchesDense(LmiBarrier& barrier, const Eigen::VectorXd& x, double shift) {
  const int m = barrier.num_vars();
  double dense_value = 0.0, sparse_value = 0.0;
  Eigen::VectorXd dense_g, sparse_g;
  Eigen::MatrixXd H;
  ASSERT_TRUE(barrier.Evaluate(x, shift, &dense_value, &dense_g, &H));
  const Eigen::SparseMatrix<double>* pattern = barrier.HessianPattern();
  ASSERT_NE(pattern, nullptr);
  ASSERT_EQ(pattern->rows(), m);
  ASSERT_EQ(pattern->nonZeros(), barrier.HessianNonzeros());
  Eigen::SparseMatrix<double> Hs = *pattern;
  ASSERT_TRUE(barrier.EvaluateSparse(x, shift, &sparse_value, &sparse_g, &Hs));
  EXPECT_DOUBLE_EQ(sparse_value, dense_value);
  EXPECT_LE((sparse_g - dense_g).lpNorm<Eigen::Infinity>(),
            1e-12 * dense_g.lpNorm<Eigen::Infinity>());
  const double scale = H.triangularView<Eigen::Lower>().toDenseMatrix().cwiseAbs().maxCoeff();
  std::set<std::pair<int, int>> in_pattern;
  for (int c = 0; c < m; ++c) {
    int last_row = -1;
    for (Eigen::SparseMatrix<double>::InnerIterator it(Hs, c); it; ++it) {
      const int r = static_cast<int>(it.row());
      ASSERT_GE(r, c) << "structure must be the lower triangle";
      ASSERT_GT(r, last_row) << "rows must ascend";
      if (last_row < 0) {
        ASSERT_EQ(r, c) << "diagonal first";
      }
      last_row = r;
      in_pattern.emplace(r, c);
      EXPECT_NEAR(it.value(), H(r, c), 1e-12 * scale) << "(" << r << ", " << c << ")";
      EXPECT_NE(H(r, c), 0.0) << "padded structure at (" << r << ", " << c << ")";
    }
  }
  for (int c = 0; c < m; ++c) {
    for (int r = c; r < m; ++r) {
      if (in_pattern.count({r, c}) == 0) {
        EXPECT_EQ(H(r, c), 0.0) << "missing from the structure: (" << r << ", " << c << ")";
      }
    }
  }
}

TEST(SparseHessian, StructureIsExactForChainAndArrow) {
  for (const bool arrow : {false, true}) {
    const SdpProblem problem = BlockSparseProblem(6, 2, 3, arrow, 11);
    const Eigen::VectorXd center = FeasiblePoint(problem);
    SdpLmiBarrier barrier(problem);
    double phi = 0.0;
    ASSERT_TRUE(barrier.Evaluate(center, &phi)) << "arrow " << arrow;
    EXPECT_LT(barrier.HessianNonzeros(),
              problem.num_vars() * (problem.num_vars() + 1) / 2);  // really sparse
    std::mt19937 rng(3);
    std::normal_distribution<double> normal;
    int points = 0;
    for (int trial = 0; trial < 40 && points < 5; ++trial) {
      Eigen::VectorXd x = center;
      for (int i = 0; i < x.size(); ++i) x(i) += 0.05 * normal(rng);
      if (!barrier.Evaluate(x, &phi)) continue;
      ++points;
      SCOPED_TRACE("arrow " + std::to_string(arrow) + ", point " + std::to_string(points));
      ExpectSparseMatchesDense(barrier, x, 0.0);
    }
    EXPECT_EQ(points, 5);
  }
}

TEST(SparseHessian, PhaseOneWrapperAddsTheShiftRowLast) {
  const SdpProblem problem = BlockSparseProblem(5, 2, 3, /*arrow=*/false, 5);
  SdpLmiBarrier base(problem);
  const int m = problem.num_vars();
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(m);
  for (const double radius : {0.0, 10.0}) {
    ShiftedLmiBarrier shifted(&base, x0, radius);
    EXPECT_EQ(shifted.HessianNonzeros(), base.HessianNonzeros() + m + 1);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(m + 1);
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    for (int i = 0; i < m; ++i) y(i) = 0.3 * normal(rng);
    y(m) = 20.0;  // large shift: strictly inside
    double phi = 0.0;
    ASSERT_TRUE(shifted.Evaluate(y, &phi));
    SCOPED_TRACE("radius " + std::to_string(radius));
    ExpectSparseMatchesDense(shifted, y, 0.0);
    ExpectSparseMatchesDense(shifted, y, 0.5);  // an extra shift argument is honoured too
  }
}

TEST(SparseHessian, DenseProblemsReportFullStructure) {
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/control1.dat-s";
  if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
  const SdpProblem problem = ReadSdpaFile(path);
  SdpLmiBarrier barrier(problem);
  const int m = problem.num_vars();
  EXPECT_EQ(barrier.HessianNonzeros(), m * (m + 1) / 2);
}

TEST(SparseCholesky, FactorsSolvesAndReportsIndefiniteMatrices) {
  // Tridiagonal 2, −1 (positive definite) and a copy with one negative pivot.
  const int n = 50;
  std::vector<Eigen::Triplet<double>> trip;
  for (int i = 0; i < n; ++i) {
    trip.emplace_back(i, i, 2.0);
    if (i + 1 < n) trip.emplace_back(i + 1, i, -1.0);
  }
  Eigen::SparseMatrix<double> lower(n, n);
  lower.setFromTriplets(trip.begin(), trip.end());
  lower.makeCompressed();
  internal::SparseCholesky chol;
  ASSERT_TRUE(chol.Analyze(lower)) << chol.message();
  EXPECT_GT(chol.factor_nonzeros(), 0.0);
  ASSERT_TRUE(chol.Factorize(lower, 0.0)) << chol.message();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  Eigen::VectorXd x;
  ASSERT_TRUE(chol.Solve(b, &x));
  const Eigen::MatrixXd dense = Eigen::MatrixXd(lower).selfadjointView<Eigen::Lower>();
  EXPECT_LE((dense * x - b).norm(), 1e-12 * b.norm());
  // A + 3 I through the shift argument.
  ASSERT_TRUE(chol.Factorize(lower, 3.0));
  ASSERT_TRUE(chol.Solve(b, &x));
  const Eigen::MatrixXd shifted = dense + 3.0 * Eigen::MatrixXd::Identity(n, n);
  EXPECT_LE((shifted * x - b).norm(), 1e-12 * b.norm());
  // Indefinite: a status and message, no abort, no solve with a stale factor.
  Eigen::SparseMatrix<double> bad = lower;
  bad.coeffRef(20, 20) = -5.0;
  EXPECT_FALSE(chol.Factorize(bad, 0.0));
  EXPECT_NE(chol.message().find("not positive definite"), std::string::npos) << chol.message();
  EXPECT_FALSE(chol.failure_fatal());  // recoverable: a shift may help
  EXPECT_FALSE(chol.Solve(b, &x));
  // ... and recovers with a large enough shift.
  EXPECT_TRUE(chol.Factorize(bad, 10.0)) << chol.message();
}

SdpResult SolveNewton(const SdpProblem& problem, const std::string& linear_solver) {
  SdpOptions options;
  options.backend_options["linear_solver"] = linear_solver;
  return MakeSdpSolver("newton")->Solve(problem, options);
}

bool UsedSparse(const SdpResult& r) {
  return r.backend_status.rfind("linear solver: sparse", 0) == 0;
}

class GeneratedSparseSdp : public ::testing::TestWithParam<bool> {};

TEST_P(GeneratedSparseSdp, SparsePathMatchesDensePathAndCsdp) {
  const bool arrow = GetParam();
  const SdpProblem problem = BlockSparseProblem(100, 3, 4, arrow, 2026);
  ASSERT_GE(problem.num_vars(), 300);
  const SdpResult dense = SolveNewton(problem, "dense");
  const SdpResult automatic = SolveNewton(problem, "auto");
  ASSERT_EQ(dense.status, SdpStatus::kOptimal) << dense.BriefReport();
  ASSERT_EQ(automatic.status, SdpStatus::kOptimal) << automatic.BriefReport();
  EXPECT_EQ(dense.backend_status, "linear solver: dense");
  EXPECT_TRUE(UsedSparse(automatic)) << automatic.backend_status;
  const double scale = std::max(1.0, std::abs(dense.objective));
  EXPECT_LE(std::abs(automatic.objective - dense.objective), 1e-7 * scale)
      << "sparse " << automatic.objective << " dense " << dense.objective;
  // Certificates of the sparse run: F(x) ⪰ 0, Z ⪰ 0, small gap.
  for (int j = 0; j < problem.num_blocks(); ++j) {
    const Eigen::MatrixXd F = problem.BlockValue(j, automatic.x);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(F).eigenvalues()(0), -1e-9);
  }
  EXPECT_LE(std::abs(automatic.objective - automatic.dual_objective), 1e-6 * scale);
  EXPECT_LE(automatic.errors.primal_infeasibility, 1e-6);
  const auto csdp = MakeSdpSolver("csdp");
  if (csdp->available()) {
    const SdpResult reference = csdp->Solve(problem);
    ASSERT_EQ(reference.status, SdpStatus::kOptimal) << reference.BriefReport();
    EXPECT_LE(std::abs(automatic.objective - reference.objective), 1e-6 * scale)
        << "sparse " << automatic.objective << " csdp " << reference.objective;
  }
}

INSTANTIATE_TEST_SUITE_P(ChainAndArrow, GeneratedSparseSdp, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "arrow" : "chain"; });

TEST(SparseNewton, AutoKeepsSmallOrDenseProblemsDense) {
  const SdpProblem small = BlockSparseProblem(20, 3, 4, false, 1);  // m = 60 < 200
  const SdpResult r = SolveNewton(small, "auto");
  EXPECT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
  EXPECT_EQ(r.backend_status, "linear solver: dense");
  const SdpResult forced = SolveNewton(small, "sparse");
  EXPECT_TRUE(UsedSparse(forced)) << forced.backend_status;
  EXPECT_LE(std::abs(forced.objective - r.objective), 1e-7 * std::max(1.0, std::abs(r.objective)));
}

TEST(SparseNewton, BadLinearSolverOptionIsAnError) {
  const SdpProblem small = BlockSparseProblem(3, 2, 3, false, 1);
  const SdpResult r = SolveNewton(small, "cholmod");
  EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
  EXPECT_NE(r.message.find("linear_solver"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("auto, dense, sparse"), std::string::npos) << r.message;
}

// No SDPLIB problem in tests/data/sdplib is sent to the sparse path by the auto rule (only
// truss6/7 have sparse Hessians, at m < 200; see the user documentation), so the sparse path is
// forced here, through phase I (shifted barrier) and phase II.
struct Reference {
  const char* name;
  double optimum;
  double tolerance;
};

class SdplibSparse : public ::testing::TestWithParam<Reference> {};

TEST_P(SdplibSparse, ForcedSparseReachesKnownOptimum) {
  const Reference& ref = GetParam();
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/" + ref.name + ".dat-s";
  if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
  const SdpProblem problem = ReadSdpaFile(path);
  const SdpResult r = SolveNewton(problem, "sparse");
  EXPECT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
  EXPECT_TRUE(UsedSparse(r)) << r.backend_status;
  EXPECT_LE(std::abs(r.objective - ref.optimum), ref.tolerance * std::abs(ref.optimum))
      << r.BriefReport();
}

INSTANTIATE_TEST_SUITE_P(
    Sdplib, SdplibSparse,
    ::testing::Values(Reference{"control1", 17.78463, 1e-6}, Reference{"control2", 8.3, 1e-6},
                      Reference{"truss1", -8.999996, 1e-6}, Reference{"truss2", -123.3804, 1e-6},
                      Reference{"truss4", -9.009996, 1e-6}, Reference{"theta1", 23.0, 1e-6}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace gyrosyn::solvers
