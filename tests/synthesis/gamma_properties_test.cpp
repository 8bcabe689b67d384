// Properties of the guaranteed cost γ (docs/synthesis.md#the-lmis): orderings between structures,
// rates and grids, the exactness of the `paper` structure's end-point certificate, independence of
// the scaling, warm starts, and the frozen-speed H2 and LQR bounds (SLICOT Lyapunov/Riccati as
// oracles).
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "gyrosyn/model/state_space.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "synthesis/lmi_test_plants.h"

namespace gyrosyn::synthesis {
namespace {

using Eigen::MatrixXd;

SynthesisResult Solve(const model::LpvPlant& plant, SynthesisOptions opts,
                      const LyapunovSolution* warm = nullptr) {
  opts.solver = "fast";
  SynthesisResult result = SynthesiseGainScheduled(plant, opts, warm);
  EXPECT_TRUE(result.ok()) << result.status.message() << " / " << result.solver.BriefReport();
  return result;
}

SynthesisOptions Grid(int points, LyapunovStructure s = LyapunovStructure::kAffine) {
  SynthesisOptions opts;
  opts.grid_points = points;
  opts.lyapunov = s;
  return opts;
}

constexpr double kRel = 1e-6;  // solver tolerance on γ, relative

TEST(GammaPropertiesTest, ConstantLyapunovIsNoBetterThanAffine) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  const double affine = Solve(plant, Grid(5)).gamma;
  const double paper = Solve(plant, Grid(5, LyapunovStructure::kPaper)).gamma;
  const double constant = Solve(plant, Grid(5, LyapunovStructure::kConstant)).gamma;
  // constant ⊂ paper ⊂ affine as sets of X(θ): γ is ordered the other way.
  EXPECT_GE(constant, paper * (1 - kRel));
  EXPECT_GE(paper, affine * (1 - kRel));
  EXPECT_GT(affine, 0.0);
}

// With XP on the modal positions, A1 XP = 0 and the LMIs are affine in θ: the end points certify
// the interval, so 2 and 11 grid points give the same γ.
TEST(GammaPropertiesTest, PaperStructureTwoPointGridIsExact) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  const SynthesisResult two = Solve(plant, Grid(2, LyapunovStructure::kPaper));
  const SynthesisResult eleven = Solve(plant, Grid(11, LyapunovStructure::kPaper));
  EXPECT_NEAR(two.gamma, eleven.gamma, kRel * eleven.gamma);
  // ... and the 2-point solution satisfies the LMIs everywhere in between.
  for (int k = 0; k <= 20; ++k) {
    const double p = plant.pmax * k / 20.0;
    const LmiCheck check = CheckLmis(plant, Grid(2, LyapunovStructure::kPaper), two.solution, p);
    EXPECT_GE(check.lmi1_min_eig, -1e-9) << p;
    EXPECT_GE(check.lmi2_min_eig, -1e-9) << p;
  }
  // XP has the [[XP1, XP1], [XP1, XP1]] pattern on positions only.
  const MatrixXd& XP = two.solution.XP;
  const int r = plant.modes_per_plane;
  EXPECT_LE((XP.block(0, 0, r, r) - XP.block(2 * r, 2 * r, r, r)).norm(), 1e-12 * XP.norm());
  EXPECT_LE((XP.block(0, 0, r, r) - XP.block(0, 2 * r, r, r)).norm(), 1e-12 * XP.norm());
  EXPECT_LE(XP.block(r, 0, r, 4 * r).norm(), 1e-15 * XP.norm() + 1e-300);
  EXPECT_GT(XP.norm(), 0.0);
}

TEST(GammaPropertiesTest, GammaGrowsWithTheRateBoundAndTheGrid) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(1, 2);
  SynthesisOptions opts = Grid(3);
  opts.rate = 0.0;
  const double frozen = Solve(plant, opts).gamma;
  opts.rate = 26.1;
  const double nominal = Solve(plant, opts).gamma;
  opts.rate = 5000.0;
  const double fast_rate = Solve(plant, opts).gamma;
  EXPECT_GE(nominal, frozen * (1 - kRel));
  EXPECT_GE(fast_rate, nominal * (1 - kRel));
  // Nested grids: {0, ½, 1} ⊂ {0, ¼, ½, ¾, 1}, more constraints.
  opts.rate = 26.1;
  opts.grid_points = 5;
  EXPECT_GE(Solve(plant, opts).gamma, nominal * (1 - kRel));
}

TEST(GammaPropertiesTest, GammaDoesNotDependOnTheStateScaling) {
  model::LpvPlant plant = testing::MakeModalTestPlant(1, 2);
  const double modal = Solve(plant, Grid(3)).gamma;
  for (int i = 0; i < plant.states(); ++i) plant.state_scale(i) *= 1.0 + 0.5 * i;
  EXPECT_NEAR(Solve(plant, Grid(3)).gamma, modal, kRel * modal);
}

// Frozen speed is an admissible trajectory: at each grid point the closed loop with K(p_k) is
// stable and its squared H2 norm trace(Bwᵀ P Bw) (P from the Lyapunov equation) is ≤ γ, which
// in turn is ≥ the pointwise LQR optimum trace(Bwᵀ P_lqr Bw) (docs/synthesis.md#the-lmis lower
// bound).
TEST(GammaPropertiesTest, GammaBoundsTheFrozenSpeedH2CostAndExceedsTheLqrBound) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  const SynthesisOptions opts = Grid(4);
  const SynthesisResult result = Solve(plant, opts);
  const Weights& w = opts.weights;
  MatrixXd Qh(plant.C.rows() + plant.Cv.rows(), plant.states());
  Qh << plant.C / w.displacement_ref, plant.Cv / w.velocity_ref;
  const MatrixXd R =
      MatrixXd::Identity(plant.inputs(), plant.inputs()) / (w.current_ref * w.current_ref);
  const MatrixXd Bw = plant.B / plant.ki;
  double lqr_bound = 0.0;
  for (size_t k = 0; k < result.speeds.size(); ++k) {
    const double p = result.speeds[k];
    const MatrixXd& K = result.K[k];
    // In modal-scaled coordinates x̃ = T x (well conditioned for SLICOT): Ã = T A T⁻¹,
    // B̃ = T B, Q̃ = T⁻¹ Q T⁻¹, K̃ = K T⁻¹, and trace(Bwᵀ P Bw) = trace((T Bw)ᵀ P̃ (T Bw)).
    const Eigen::VectorXd T = plant.state_scale, Ti = T.cwiseInverse();
    const MatrixXd As = T.asDiagonal() * plant.A(p) * Ti.asDiagonal();
    const MatrixXd Bs = T.asDiagonal() * plant.B;
    const MatrixXd Ks = K * Ti.asDiagonal();
    const MatrixXd Bws = T.asDiagonal() * Bw;
    const MatrixXd Qs = Ti.asDiagonal() * Qh.transpose() * Qh * Ti.asDiagonal();
    const MatrixXd Acl = As + Bs * Ks;
    ASSERT_LT(model::MaxRealPart(Acl), 0.0) << p;
    // Aclᵀ P + P Acl + Q = 0.
    const model::LyapunovResult lyap =
        model::SolveLyapunov(Acl.transpose(), Qs + Ks.transpose() * R * Ks);
    ASSERT_TRUE(lyap.ok) << lyap.message;
    const double h2 = (Bws.transpose() * lyap.X * Bws).trace();
    EXPECT_LE(h2, result.gamma * (1 + kRel)) << p;
    const model::CareResult care = model::SolveCare(As, Bs, Qs, R);
    ASSERT_TRUE(care.ok) << care.message;
    const double lqr = (Bws.transpose() * care.P * Bws).trace();
    EXPECT_LE(lqr, h2 * (1 + kRel)) << p;
    lqr_bound = std::max(lqr_bound, lqr);
  }
  EXPECT_GE(result.gamma, lqr_bound * (1 - kRel));
}

TEST(GammaPropertiesTest, WarmStartReachesTheColdGamma) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(2, 1);
  const SynthesisResult coarse = Solve(plant, Grid(3));
  SynthesisOptions refined = Grid(3);
  refined.extra_speeds = {0.3 * plant.pmax, 0.8 * plant.pmax};
  const SynthesisResult cold = Solve(plant, refined);
  const SynthesisResult warm = Solve(plant, refined, &coarse.solution);
  EXPECT_NEAR(warm.gamma, cold.gamma, kRel * cold.gamma);
  EXPECT_NE(warm.note.find("warm"), std::string::npos) << warm.note;
  // Same grid: the previous optimum is (after a tiny shrink) strictly feasible.
  const SynthesisResult again = Solve(plant, Grid(3), &coarse.solution);
  EXPECT_NE(again.note.find("warm-started"), std::string::npos) << again.note;
  EXPECT_NEAR(again.gamma, coarse.gamma, kRel * coarse.gamma);
  // A solution of another size is ignored (cold start), not an error.
  const SynthesisResult other = Solve(testing::MakeModalTestPlant(1, 1), Grid(3));
  const SynthesisResult mismatched = Solve(plant, Grid(3), &other.solution);
  EXPECT_NEAR(mismatched.gamma, coarse.gamma, kRel * coarse.gamma);
}

}  // namespace
}  // namespace gyrosyn::synthesis
