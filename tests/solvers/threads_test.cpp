// Thread-parallel Newton/Schur matrix assembly (SdpOptions::threads, LmiBarrier::set_threads):
// every entry is summed by one thread in a fixed order, so that Hessians, primal-dual Newton
// matrices and whole solves are the same bit for bit for 1, 2 and 3 threads.
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "solvers/sparse_problems.h"
#include "solvers/structured_problems.h"

namespace gyrosyn::solvers {
namespace {

// Bitwise equality (EXPECT_EQ on doubles would accept −0 = +0 but so does ==; NaN must not
// appear at all).
bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || !a.allFinite()) return false;
  return std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// A strictly feasible point of the generated problem that is not x = 0 (all terms active).
Eigen::VectorXd InteriorPoint(const StructuredLmiProblem& problem) {
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(problem.num_vars(), -0.05, 0.05);
  return x;
}

TEST(ThreadsTest, StructuredHessianAndNewtonMatrixAreTheSameForAnyThreadCount) {
  const StructuredLmiProblem problem = testing::GeneratedStructuredProblem(5, 2, 7);
  const Eigen::VectorXd x = InteriorPoint(problem);
  Eigen::MatrixXd reference_h, reference_m;
  Eigen::VectorXd reference_g;
  for (int threads : {1, 2, 3, 8}) {
    SCOPED_TRACE(threads);
    StructuredLmiBarrier barrier(problem);
    barrier.set_threads(threads);
    double value = 0.0;
    Eigen::VectorXd g;
    Eigen::MatrixXd h;
    ASSERT_TRUE(barrier.Evaluate(x, 0.0, &value, &g, &h));
    std::vector<Eigen::MatrixXd> G;
    for (int j = 0; j < barrier.num_blocks(); ++j) G.push_back(barrier.inverse(j) * 0.7);
    Eigen::MatrixXd M;
    ASSERT_TRUE(barrier.ScaledHessian(G, &M));
    if (threads == 1) {
      reference_h = h;
      reference_g = g;
      reference_m = M;
      // Against the generic barrier of the same LMIs (independent assembly): same Hessian.
      const SdpProblem sdp = problem.ToSdp();
      SdpLmiBarrier generic(sdp);
      Eigen::MatrixXd hg;
      Eigen::VectorXd gg;
      double vg = 0.0;
      ASSERT_TRUE(generic.Evaluate(x, 0.0, &vg, &gg, &hg));
      const Eigen::MatrixXd full = hg.selfadjointView<Eigen::Lower>();
      EXPECT_LT((full - h).norm(), 1e-10 * (1.0 + h.norm()));
      EXPECT_LT((gg - g).norm(), 1e-10 * (1.0 + g.norm()));
      EXPECT_NEAR(vg, value, 1e-10 * (1.0 + std::abs(value)));
      continue;
    }
    EXPECT_TRUE(SameBits(h, reference_h));
    EXPECT_TRUE(SameBits(g, reference_g));
    EXPECT_TRUE(SameBits(M, reference_m));
  }
}

TEST(ThreadsTest, GenericHessianAndNewtonMatrixAreTheSameForAnyThreadCount) {
  // A control problem (dense blocks) and a block-sparse one with an LP block (sparse pattern).
  std::vector<SdpProblem> problems = {
      ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/control3.dat-s"),
      testing::BlockSparseProblem(30, 3, 4, true, 5)};
  for (const SdpProblem& problem : problems) {
    SCOPED_TRACE(problem.name);
    // A strictly feasible point: the newton backend's answer at a loose tolerance.
    SdpOptions loose;
    loose.tolerance = 1e-2;
    const SdpResult start = MakeSdpSolver("newton")->Solve(problem, loose);
    ASSERT_TRUE(IsSolved(start.status)) << start.BriefReport();
    Eigen::MatrixXd reference_h, reference_m;
    Eigen::SparseMatrix<double> reference_s;
    for (int threads : {1, 2, 3}) {
      SCOPED_TRACE(threads);
      SdpLmiBarrier barrier(problem);
      barrier.set_threads(threads);
      double value = 0.0;
      Eigen::VectorXd g;
      Eigen::MatrixXd h;
      ASSERT_TRUE(barrier.Evaluate(start.x, 0.0, &value, &g, &h));
      std::vector<Eigen::MatrixXd> G;
      for (int j = 0; j < barrier.num_blocks(); ++j) G.push_back(barrier.inverse(j));
      Eigen::MatrixXd M;
      ASSERT_TRUE(barrier.ScaledHessian(G, &M));
      Eigen::SparseMatrix<double> S = *barrier.HessianPattern();
      ASSERT_TRUE(barrier.ScaledHessianSparse(G, &S));
      const Eigen::MatrixXd lower = h.triangularView<Eigen::Lower>();
      if (threads == 1) {
        reference_h = lower;
        reference_m = M;
        reference_s = S;
        // With G = F(x)⁻¹ the Newton matrix is the barrier Hessian.
        const Eigen::MatrixXd full = h.selfadjointView<Eigen::Lower>();
        EXPECT_LT((M - full).norm(), 1e-12 * (1.0 + full.norm()));
        EXPECT_LT((Eigen::MatrixXd(S) - lower).norm(), 1e-12 * (1.0 + full.norm()));
        continue;
      }
      EXPECT_TRUE(SameBits(lower, reference_h));
      EXPECT_TRUE(SameBits(M, reference_m));
      EXPECT_TRUE(SameBits(Eigen::MatrixXd(S), Eigen::MatrixXd(reference_s)));
    }
  }
}

// Whole solves: the same x bits for 1, 2 and 3 threads, on the structured problem with every
// native backend and on an SDPA problem with fast.
TEST(ThreadsTest, SolvesGiveTheSameBitsForAnyThreadCount) {
  const StructuredLmiProblem problem = testing::GeneratedStructuredProblem(4, 2, 5);
  for (const std::string name : {"fast", "fast-barrier", "newton", "ipopt"}) {
    SCOPED_TRACE(name);
    const auto solver = MakeSdpSolver(name);
    SdpResult reference;
    for (int threads : {1, 2, 3}) {
      SdpOptions options;
      options.threads = threads;
      const SdpResult r = solver->Solve(problem, options);
      ASSERT_EQ(r.status, SdpStatus::kOptimal) << threads << " threads: " << r.BriefReport();
      if (threads == 1) {
        reference = r;
        continue;
      }
      EXPECT_TRUE(SameBits(r.x, reference.x)) << threads << " threads";
      EXPECT_EQ(r.iterations, reference.iterations);
    }
  }
  const SdpProblem control = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/control2.dat-s");
  SdpResult reference;
  for (int threads : {1, 2, 3}) {
    SdpOptions options;
    options.threads = threads;
    const SdpResult r = MakeSdpSolver("fast")->Solve(control, options);
    ASSERT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
    if (threads == 1) {
      reference = r;
    } else {
      EXPECT_TRUE(SameBits(r.x, reference.x)) << threads << " threads";
    }
  }
}

TEST(ThreadsTest, ThreadCountIsRangeChecked) {
  SdpOptions options;
  std::string why;
  options.threads = 0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("threads"), std::string::npos) << why;
  options.threads = SdpOptions::kMaxThreads + 1;
  EXPECT_FALSE(options.IsValid(&why));
  const SdpResult r =
      MakeSdpSolver("fast")->Solve(testing::GeneratedStructuredProblem(2, 1, 2), options);
  EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
}

}  // namespace
}  // namespace gyrosyn::solvers
