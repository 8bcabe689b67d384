// The barrier building blocks: SdpLmiBarrier derivatives against a dense reference, the phase-I
// wrapper against finite differences, the generic Adjoint, and SolveBarrier driving a barrier
// that is not an SdpLmiBarrier.
#include "gyrosyn/solvers/barrier.h"

#include <atomic>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

// A random strictly feasible SDP: one dense 6×6 block with sparse low-rank F_i (row-cover path)
// and dense full-rank F_i (dense path), one 3×3 block, one diagonal block of 4 entries.
SdpProblem RandomProblem(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  const int m = 7;
  SdpBuilder b(m);
  const int big = b.AddBlock(6);
  const int small = b.AddBlock(3);
  const int lp = b.AddBlock(4, /*diagonal=*/true);
  for (int i = 0; i < m; ++i) b.SetObjective(i, normal(rng));
  for (int i = 0; i < m; ++i) {
    if (i % 3 == 0) {  // dense symmetric F_i
      for (int r = 0; r < 6; ++r) {
        for (int c = r; c < 6; ++c) b.Add(big, i, r, c, normal(rng));
      }
    } else if (i % 3 == 1) {  // one row and column (rank 2)
      const int row = i % 6;
      for (int c = 0; c < 6; ++c) b.Add(big, i, row, c, normal(rng));
    }
    if (i % 2 == 0) {
      b.Add(small, i, i % 3, (i + 1) % 3, normal(rng));
      b.Add(small, i, 2, 2, normal(rng));
    }
    b.Add(lp, i, i % 4, i % 4, normal(rng));
  }
  // −F0 = 5 I keeps x = 0 strictly feasible.
  for (int r = 0; r < 6; ++r) b.Add(big, -1, r, r, -5.0);
  for (int r = 0; r < 3; ++r) b.Add(small, -1, r, r, -5.0);
  for (int r = 0; r < 4; ++r) b.Add(lp, -1, r, r, -5.0);
  return b.Build("random");
}

// Dense reference: φ, g_i = −tr(S F_i), H_ik = tr(S F_i S F_k).
void DenseReference(const SdpProblem& p, const Eigen::VectorXd& x, double* value,
                    Eigen::VectorXd* g, Eigen::MatrixXd* H) {
  const int m = p.num_vars();
  *value = 0.0;
  g->setZero(m);
  H->setZero(m, m);
  for (int j = 0; j < p.num_blocks(); ++j) {
    const Eigen::MatrixXd F = p.BlockValue(j, x);
    const Eigen::MatrixXd S = F.inverse();
    *value -= std::log(F.determinant());
    std::vector<Eigen::MatrixXd> Fi(static_cast<size_t>(m),
                                    Eigen::MatrixXd::Zero(F.rows(), F.cols()));
    for (size_t k = 0; k < p.blocks[j].vars.size(); ++k) Fi[p.blocks[j].vars[k]] = p.blocks[j].F[k];
    for (int i = 0; i < m; ++i) {
      (*g)(i) -= (S * Fi[i]).trace();
      for (int k = 0; k < m; ++k) (*H)(i, k) += (S * Fi[i] * S * Fi[k]).trace();
    }
  }
}

TEST(SdpLmiBarrier, MatchesDenseReference) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const SdpProblem p = RandomProblem(seed);
    SdpLmiBarrier barrier(p);
    EXPECT_EQ(barrier.barrier_parameter(), 13);
    Eigen::VectorXd x = 0.05 * Eigen::VectorXd::LinSpaced(p.num_vars(), -1.0, 1.0);
    double value = 0.0, ref_value = 0.0;
    Eigen::VectorXd g, ref_g;
    Eigen::MatrixXd H, ref_H;
    ASSERT_TRUE(barrier.Evaluate(x, &value, &g, &H));
    DenseReference(p, x, &ref_value, &ref_g, &ref_H);
    EXPECT_NEAR(value, ref_value, 1e-10 * (1.0 + std::abs(ref_value)));
    EXPECT_LT((g - ref_g).norm(), 1e-10 * (1.0 + ref_g.norm()));
    const Eigen::MatrixXd lower = H.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd ref_lower = ref_H.triangularView<Eigen::Lower>();
    EXPECT_LT((lower - ref_lower).norm(), 1e-10 * (1.0 + ref_H.norm())) << "seed " << seed;
    for (int j = 0; j < p.num_blocks(); ++j) {
      EXPECT_LT((barrier.inverse(j) * p.BlockValue(j, x) -
                 Eigen::MatrixXd::Identity(p.blocks[j].dim, p.blocks[j].dim))
                    .norm(),
                1e-10);
    }
  }
}

// A 24×24 block whose F_i are of the three kinds the assembly routes are chosen by: many
// sparse symmetric pairs e_a e_bᵀ + e_b e_aᵀ (a block of them takes the pair route), full rows
// and columns (the dot route), and a few dense F_i (the per-variable products and gathers).
SdpProblem RoutesProblem(unsigned seed, bool with_dense) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<int> row(0, 23);
  const int m = 60;
  SdpBuilder b(m);
  const int big = b.AddBlock(24);
  for (int i = 0; i < m; ++i) {
    b.SetObjective(i, normal(rng));
    if (with_dense && i % 20 == 0) {
      for (int r = 0; r < 24; ++r) {
        for (int c = r; c < 24; ++c) b.Add(big, i, r, c, 0.1 * normal(rng));
      }
    } else if (i % 3 == 0) {
      const int a = row(rng);
      for (int c = 0; c < 24; ++c) b.Add(big, i, a, c, 0.1 * normal(rng));
    } else {
      const int a = row(rng), c = row(rng);
      b.Add(big, i, std::min(a, c), std::max(a, c), normal(rng));
      b.Add(big, i, c % 24, c % 24, 0.5 * normal(rng));
    }
  }
  for (int r = 0; r < 24; ++r) b.Add(big, -1, r, r, -5.0);
  return b.Build("routes");
}

TEST(SdpLmiBarrier, EveryAssemblyRouteMatchesTheDenseReference) {
  for (bool with_dense : {false, true}) {
    for (unsigned seed : {5u, 6u}) {
      const SdpProblem p = RoutesProblem(seed, with_dense);
      SdpLmiBarrier barrier(p);
      // Without dense F_i the covers are small: the pair route; with them, products and dots.
      const std::string routes = barrier.DescribeAssembly();
      if (with_dense) {
        EXPECT_NE(routes.find("24: products, dot for"), std::string::npos) << routes;
      } else {
        EXPECT_NE(routes.find("24: pair ("), std::string::npos) << routes;
      }
      const Eigen::VectorXd x = 0.02 * Eigen::VectorXd::LinSpaced(p.num_vars(), -1.0, 1.0);
      double value = 0.0, ref_value = 0.0;
      Eigen::VectorXd g, ref_g;
      Eigen::MatrixXd H, ref_H;
      ASSERT_TRUE(barrier.Evaluate(x, &value, &g, &H));
      DenseReference(p, x, &ref_value, &ref_g, &ref_H);
      const Eigen::MatrixXd lower = H.triangularView<Eigen::Lower>();
      const Eigen::MatrixXd ref_lower = ref_H.triangularView<Eigen::Lower>();
      EXPECT_LT((lower - ref_lower).norm(), 1e-10 * (1.0 + ref_H.norm()))
          << "seed " << seed << (with_dense ? " with dense F_i" : "");
      // The scaled Hessian (the primal-dual method's Schur complement) takes the same routes.
      std::vector<Eigen::MatrixXd> G = {barrier.inverse(0)};
      Eigen::MatrixXd M;
      ASSERT_TRUE(barrier.ScaledHessian(G, &M));
      EXPECT_LT((M - ref_H).norm(), 1e-10 * (1.0 + ref_H.norm()));
    }
  }
}

TEST(SdpLmiBarrier, RejectsPointsOutsideTheCone) {
  const SdpProblem p = RandomProblem(4);
  SdpLmiBarrier barrier(p);
  double value = 0.0;
  EXPECT_TRUE(barrier.Evaluate(Eigen::VectorXd::Zero(p.num_vars()), &value));
  EXPECT_FALSE(
      barrier.Evaluate(Eigen::VectorXd::Zero(p.num_vars()), -5.5, &value, nullptr, nullptr))
      << "F(0) − 5.5 I = −0.5 I is not positive definite";
  EXPECT_FALSE(barrier.Evaluate(Eigen::VectorXd::Constant(p.num_vars(), 1e3), &value));
}

// Forwards to an SdpLmiBarrier but keeps LmiBarrier's default Adjoint: a barrier that is not an
// SdpLmiBarrier, for the driver, and a check of the default Adjoint.
class ForwardingBarrier final : public LmiBarrier {
 public:
  explicit ForwardingBarrier(const SdpProblem& p) : inner_(p) {}
  int num_vars() const override { return inner_.num_vars(); }
  int num_blocks() const override { return inner_.num_blocks(); }
  int block_dim(int j) const override { return inner_.block_dim(j); }
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return inner_.BlockValue(j, x);
  }
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* g, Eigen::MatrixXd* H) override {
    ++evaluations;
    return inner_.Evaluate(x, shift, value, g, H);
  }
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override { return inner_.inverse(j); }
  const SdpLmiBarrier& inner() const { return inner_; }
  int evaluations = 0;

 private:
  SdpLmiBarrier inner_;
};

TEST(LmiBarrier, DefaultAdjointMatchesSparseAdjoint) {
  const SdpProblem p = RandomProblem(5);
  ForwardingBarrier barrier(p);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  std::vector<Eigen::MatrixXd> W;
  for (int j = 0; j < p.num_blocks(); ++j) {
    const int n = p.blocks[j].dim;
    Eigen::MatrixXd w = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
    w = p.blocks[j].diagonal ? Eigen::MatrixXd(w.diagonal().asDiagonal())
                             : Eigen::MatrixXd(w + w.transpose());
    W.push_back(w);
  }
  Eigen::VectorXd generic, sparse;
  barrier.Adjoint(W, &generic);
  barrier.inner().Adjoint(W, &sparse);
  EXPECT_LT((generic - sparse).norm(), 1e-12 * (1.0 + sparse.norm()));
}

TEST(ShiftedLmiBarrier, DerivativesMatchFiniteDifferences) {
  const SdpProblem p = RandomProblem(6);
  SdpLmiBarrier base(p);
  const int m = p.num_vars();
  for (double radius : {0.0, 2.0}) {
    ShiftedLmiBarrier shifted(&base, Eigen::VectorXd::Zero(m), radius);
    EXPECT_EQ(shifted.num_vars(), m + 1);
    EXPECT_EQ(shifted.barrier_parameter(), 13 + (radius > 0.0 ? 2 * m : 0));
    Eigen::VectorXd y = 0.1 * Eigen::VectorXd::LinSpaced(m + 1, -1.0, 1.0);
    y(m) = -1.0;  // F(x) − I ≻ 0 still (F(0) = 5 I)
    double value = 0.0;
    Eigen::VectorXd g;
    Eigen::MatrixXd H;
    ASSERT_TRUE(shifted.Evaluate(y, &value, &g, &H));
    const double h = 1e-6;
    for (int i = 0; i <= m; ++i) {
      Eigen::VectorXd yp = y, ym = y;
      yp(i) += h;
      ym(i) -= h;
      double vp = 0.0, vm = 0.0;
      Eigen::VectorXd gp, gm;
      ASSERT_TRUE(shifted.Evaluate(yp, &vp, &gp, nullptr));
      ASSERT_TRUE(shifted.Evaluate(ym, &vm, &gm, nullptr));
      EXPECT_NEAR(g(i), (vp - vm) / (2 * h), 1e-6 * (1.0 + std::abs(g(i)))) << i;
      const Eigen::VectorXd column = (gp - gm) / (2 * h);
      for (int k = i; k <= m; ++k) {
        EXPECT_NEAR(H(k, i), column(k), 1e-5 * (1.0 + std::abs(H(k, i)))) << k << "," << i;
      }
    }
  }
}

TEST(SolveBarrier, DrivesAnyLmiBarrierWithBothCentringSolvers) {
  const testing::TinyProblem tiny = testing::Lyapunov();
  for (const bool use_ipopt : {false, true}) {
    ForwardingBarrier barrier(tiny.problem);
    std::unique_ptr<CenteringSolver> centering =
        use_ipopt ? MakeIpoptCentering({}, false) : MakeNewtonCentering();
    const SdpResult r = SolveBarrier(barrier, tiny.problem.c, *centering, SdpOptions{});
    ASSERT_EQ(r.status, SdpStatus::kOptimal) << centering->name() << ": " << r.message;
    EXPECT_NEAR(r.objective, 5.0 / 6.0, 1e-7);
    EXPECT_LT((r.x - tiny.x).norm(), 1e-4);
    EXPECT_NEAR(r.dual_objective, 5.0 / 6.0, 1e-7);
    EXPECT_LE(r.duality_gap, 1e-7);
    EXPECT_LT(r.errors.primal_infeasibility, 1e-7);
    EXPECT_EQ(r.errors.dual_infeasibility, 0.0);
    EXPECT_GT(barrier.evaluations, 0);
    EXPECT_GT(r.iterations, 0);
  }
}

TEST(SolveBarrier, WarmStartIsUsedAndChecked) {
  const testing::TinyProblem tiny = testing::TwoByTwo();
  SdpLmiBarrier barrier(tiny.problem);
  auto newton = MakeNewtonCentering();
  SdpOptions options;
  const Eigen::VectorXd wrong = Eigen::VectorXd::Ones(3);
  options.warm_start = &wrong;
  const SdpResult bad = SolveBarrier(barrier, tiny.problem.c, *newton, options);
  EXPECT_EQ(bad.status, SdpStatus::kInvalidProblem);
  EXPECT_NE(bad.message.find("expected 2"), std::string::npos) << bad.message;
  const Eigen::VectorXd start = Eigen::Vector2d(2.0, 2.0);  // strictly feasible: no phase I
  options.warm_start = &start;
  std::vector<std::string> phases;
  options.progress = [&](const SdpProgress& p) { phases.push_back(p.phase); };
  const SdpResult r = SolveBarrier(barrier, tiny.problem.c, *newton, options);
  ASSERT_EQ(r.status, SdpStatus::kOptimal) << r.message;
  EXPECT_NEAR(r.objective, tiny.objective, 1e-7);
  ASSERT_FALSE(phases.empty());
  for (const std::string& phase : phases) EXPECT_EQ(phase, "barrier");
}

TEST(SolveBarrier, CancelFlagStops) {
  const testing::TinyProblem tiny = testing::Lyapunov();
  SdpLmiBarrier barrier(tiny.problem);
  auto newton = MakeNewtonCentering();
  std::atomic<bool> cancel{true};
  SdpOptions options;
  options.cancel = &cancel;
  EXPECT_EQ(SolveBarrier(barrier, tiny.problem.c, *newton, options).status, SdpStatus::kCancelled);
}

TEST(SolveBarrier, InfeasibleMessageNamesPhaseOne) {
  const testing::TinyProblem tiny = testing::Infeasible();
  SdpLmiBarrier barrier(tiny.problem);
  auto newton = MakeNewtonCentering();
  const SdpResult r = SolveBarrier(barrier, tiny.problem.c, *newton, SdpOptions{});
  EXPECT_EQ(r.status, SdpStatus::kInfeasible);
  EXPECT_NE(r.message.find("phase I"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace gyrosyn::solvers
