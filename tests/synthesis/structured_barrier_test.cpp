// The structured log-det barrier (solvers/structured_lmi.h) against the generic SdpLmiBarrier
// on the same problem exported with ToSdp(), and against finite differences.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "synthesis/lmi_test_plants.h"
// Internal header of the synthesis module (the structured form of the LMIs).
#include "../../synthesis/core/src/lmi_structure.h"

namespace gyrosyn {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using solvers::SdpLmiBarrier;
using solvers::StructuredLmiBarrier;
using solvers::StructuredLmiProblem;
using testing::RandomMatrix;

// Mixed problem: two symmetric 3×3 variables sharing a term (with coefficients), a general 2×3
// and a symmetric 2×2 variable, blocks of different sizes with several terms each.
StructuredLmiProblem MakeRandomProblem(std::mt19937* rng) {
  StructuredLmiProblem p;
  const int s1 = p.AddVariable("S1", 3, 3, true);
  const int g = p.AddVariable("G", 2, 3, false);
  const int s2 = p.AddVariable("S2", 3, 3, true);
  const int w = p.AddVariable("W", 2, 2, true);
  p.AddObjective(w, MatrixXd::Identity(2, 2));
  p.AddObjective(s1, RandomMatrix(3, 3, rng));
  for (int dim : {6, 5, 7}) {
    const MatrixXd c = RandomMatrix(dim, dim, rng);
    const int b = p.AddBlock(c * c.transpose() + dim * MatrixXd::Identity(dim, dim));
    p.AddTerm(b, RandomMatrix(dim, 3, rng), RandomMatrix(dim, 3, rng), {{s1, 1.0}, {s2, 0.37}});
    p.AddTerm(b, RandomMatrix(dim, 2, rng), RandomMatrix(dim, 3, rng), {{g, 1.0}});
    p.AddTerm(b, RandomMatrix(dim, 3, rng), RandomMatrix(dim, 3, rng), {{s2, -0.8}});
    if (dim != 5) p.AddTerm(b, RandomMatrix(dim, 2, rng), RandomMatrix(dim, 2, rng), {{w, 1.0}});
  }
  return p;
}

double RelativeError(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).norm() / std::max(1e-300, b.norm());
}

MatrixXd Lower(const MatrixXd& h) { return h.triangularView<Eigen::Lower>(); }

void ExpectSameAsGeneric(const StructuredLmiProblem& problem, const VectorXd& x, double shift) {
  const solvers::SdpProblem sdp = problem.ToSdp("test");
  std::string why;
  ASSERT_TRUE(sdp.IsValid(&why)) << why;
  SdpLmiBarrier generic(sdp);
  StructuredLmiBarrier fast(problem);
  ASSERT_EQ(fast.num_vars(), generic.num_vars());
  ASSERT_EQ(fast.num_blocks(), generic.num_blocks());
  for (int j = 0; j < fast.num_blocks(); ++j) {
    ASSERT_EQ(fast.block_dim(j), generic.block_dim(j));
    EXPECT_LT(RelativeError(fast.BlockValue(j, x), generic.BlockValue(j, x)), 1e-13);
  }
  double v1 = 0, v2 = 0;
  VectorXd g1, g2;
  MatrixXd h1, h2;
  ASSERT_TRUE(generic.Evaluate(x, shift, &v1, &g1, &h1));
  ASSERT_TRUE(fast.Evaluate(x, shift, &v2, &g2, &h2));
  EXPECT_NEAR(v2, v1, 1e-9 * std::max(1.0, std::abs(v1)));
  EXPECT_LT(RelativeError(g2, g1), 1e-9);
  EXPECT_LT(RelativeError(Lower(h2), Lower(h1)), 1e-9);
  for (int j = 0; j < fast.num_blocks(); ++j) {
    EXPECT_LT(RelativeError(fast.inverse(j), generic.inverse(j)), 1e-9);
  }
  // Adjoint with the inverses as weights equals −gradient.
  std::vector<MatrixXd> W;
  for (int j = 0; j < fast.num_blocks(); ++j) W.push_back(fast.inverse(j));
  VectorXd a1, a2;
  fast.Adjoint(W, &a1);
  generic.Adjoint(W, &a2);
  EXPECT_LT(RelativeError(a1, a2), 1e-9);
  EXPECT_LT(RelativeError(a1, -g2), 1e-9);
}

TEST(StructuredBarrierTest, MatchesGenericBarrierOnRandomProblems) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 5; ++trial) {
    const StructuredLmiProblem problem = MakeRandomProblem(&rng);
    VectorXd x = 0.05 * RandomMatrix(problem.num_vars(), 1, &rng);
    ExpectSameAsGeneric(problem, x, 0.0);
    ExpectSameAsGeneric(problem, x, 0.3);  // phase-I shift
  }
}

TEST(StructuredBarrierTest, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(7);
  const StructuredLmiProblem problem = MakeRandomProblem(&rng);
  StructuredLmiBarrier barrier(problem);
  const VectorXd x = 0.05 * RandomMatrix(problem.num_vars(), 1, &rng);
  double value = 0;
  VectorXd g;
  MatrixXd H;
  ASSERT_TRUE(barrier.Evaluate(x, &value, &g, &H));
  const double h = 1e-6;
  for (int i = 0; i < problem.num_vars(); ++i) {
    VectorXd xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    double fp = 0, fm = 0;
    VectorXd gp, gm;
    ASSERT_TRUE(barrier.Evaluate(xp, &fp, &gp));
    ASSERT_TRUE(barrier.Evaluate(xm, &fm, &gm));
    EXPECT_NEAR(g(i), (fp - fm) / (2 * h), 1e-6 * std::max(1.0, std::abs(g(i))));
    const VectorXd column = (gp - gm) / (2 * h);
    for (int k = i; k < problem.num_vars(); ++k) {
      EXPECT_NEAR(H(k, i), column(k), 1e-5 * std::max(1.0, H.col(i).cwiseAbs().maxCoeff()));
    }
  }
}

TEST(StructuredBarrierTest, RejectsPointsOutsideTheCone) {
  std::mt19937 rng(3);
  const StructuredLmiProblem problem = MakeRandomProblem(&rng);
  StructuredLmiBarrier barrier(problem);
  const VectorXd x = 1e3 * RandomMatrix(problem.num_vars(), 1, &rng);
  double value = 0;
  EXPECT_FALSE(barrier.Evaluate(x, &value));
  // A large enough shift brings it back into the domain.
  double lowest = 0;
  for (int j = 0; j < barrier.num_blocks(); ++j) {
    lowest = std::min(
        lowest, Eigen::SelfAdjointEigenSolver<MatrixXd>(barrier.BlockValue(j, x)).eigenvalues()(0));
  }
  EXPECT_TRUE(barrier.Evaluate(x, 1.0 - lowest, &value, nullptr, nullptr));
}

TEST(StructuredBarrierTest, ValuesAndFlatLayout) {
  StructuredLmiProblem p;
  const int s = p.AddVariable("S", 3, 3, true);
  const int g = p.AddVariable("G", 2, 3, false);
  EXPECT_EQ(p.num_vars(), 6 + 6);
  EXPECT_EQ(p.variables()[g].offset, 6);
  MatrixXd S(3, 3);
  S << 1, 2, 4, 2, 3, 5, 4, 5, 6;
  MatrixXd G(2, 3);
  G << 1, 2, 3, 4, 5, 6;
  VectorXd x;
  p.SetValue(s, S, &x);
  p.SetValue(g, G, &x);
  // Upper triangle column by column, then vec(G).
  VectorXd expected(12);
  expected << 1, 2, 3, 4, 5, 6, 1, 4, 2, 5, 3, 6;
  EXPECT_EQ(x, expected);
  EXPECT_EQ(p.Value(s, x), S);
  EXPECT_EQ(p.Value(g, x), G);
  // Objective ⟨W, S⟩: off-diagonal unknowns collect W_ij + W_ji.
  MatrixXd W = MatrixXd::Zero(3, 3);
  W(0, 1) = 1.0;
  W(2, 2) = 2.0;
  p.AddObjective(s, W);
  EXPECT_DOUBLE_EQ(p.c().dot(x), 2.0 + 12.0);
  EXPECT_THROW(p.AddVariable("bad", 2, 3, true), std::invalid_argument);
  const int b = p.AddBlock(MatrixXd::Identity(4, 4));
  EXPECT_THROW(p.AddTerm(b, MatrixXd::Zero(4, 2), MatrixXd::Zero(4, 3), {{s, 1.0}}),
               std::invalid_argument);
  EXPECT_THROW(p.AddTerm(b, MatrixXd::Zero(4, 3), MatrixXd::Zero(4, 3), {{s, 1.0}, {g, 1.0}}),
               std::invalid_argument);
}

// P = βR is detected only for same-shaped P and R (a general 2×3 variable has P dim×2 and R
// dim×3: comparing them element-wise read past the end of P before).
TEST(StructuredBarrierTest, ProportionalTermsNeedTheSameShape) {
  StructuredLmiProblem p;
  const int s = p.AddVariable("S", 3, 3, true);
  const int g = p.AddVariable("G", 2, 3, false);
  const int b = p.AddBlock(MatrixXd::Identity(4, 4));
  std::mt19937 rng(3);
  const MatrixXd R = RandomMatrix(4, 3, &rng);
  p.AddTerm(b, -0.25 * R, R, {{s, 1.0}});
  p.AddTerm(b, R.leftCols(2), R, {{g, 1.0}});
  const auto& terms = p.blocks()[b].terms;
  ASSERT_EQ(terms.size(), 2u);
  EXPECT_DOUBLE_EQ(terms[0].p_over_r, -0.25);
  EXPECT_TRUE(std::isnan(terms[1].p_over_r));
}

// The gain-scheduled LMIs themselves (all three Lyapunov structures, both γ modes): the
// structured problem and its SDPA export agree at random points (shifted into the domain).
TEST(StructuredBarrierTest, GainScheduledLmisMatchGenericBarrier) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  std::mt19937 rng(11);
  for (auto structure :
       {synthesis::LyapunovStructure::kAffine, synthesis::LyapunovStructure::kConstant,
        synthesis::LyapunovStructure::kPaper}) {
    for (auto mode : {synthesis::GammaMode::kPhysical, synthesis::GammaMode::kPaper}) {
      SCOPED_TRACE(synthesis::ToString(structure) + "/" + synthesis::ToString(mode));
      synthesis::SynthesisOptions opts;
      opts.grid_points = 3;
      opts.lyapunov = structure;
      opts.gamma_mode = mode;
      const auto s = synthesis::internal::BuildStructure(
          plant, opts, synthesis::internal::SynthesisSpeeds(plant, opts));
      const VectorXd x = RandomMatrix(s.problem.num_vars(), 1, &rng);
      double lowest = 0;
      for (int j = 0; j < static_cast<int>(s.problem.blocks().size()); ++j) {
        lowest = std::min(
            lowest,
            Eigen::SelfAdjointEigenSolver<MatrixXd>(s.problem.BlockValue(j, x)).eigenvalues()(0));
      }
      ExpectSameAsGeneric(s.problem, x, 1.0 - lowest);
    }
  }
}

}  // namespace
}  // namespace gyrosyn
