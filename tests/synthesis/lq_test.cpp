// Frozen-speed LQ designs (SPEC §5 lower bound, §6 observer and conventional controller):
// analytic scalar oracles, Riccati residuals and stability on the MBC500 stand-in, γ ≥ γ_lb.
#include "gyrosyn/synthesis/lq.h"

#include <cmath>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::synthesis {
namespace {

// ẋ = (a + p w) x + b u, y = c x, yv = cv x.
model::LpvPlant ScalarPlant(double a, double w, double b, double c, double cv, double scale) {
  model::LpvPlant plant;
  plant.A0 = Eigen::MatrixXd::Constant(1, 1, a);
  plant.A1 = Eigen::MatrixXd::Constant(1, 1, w);
  plant.B = Eigen::MatrixXd::Constant(1, 1, b);
  plant.C = Eigen::MatrixXd::Constant(1, 1, c);
  plant.Cv = Eigen::MatrixXd::Constant(1, 1, cv);
  plant.pmax = 100.0;
  plant.ki = 4.0;
  plant.state_scale = Eigen::VectorXd::Constant(1, scale);
  return plant;
}

const model::LpvPlant& DefaultPlant() {
  static const model::LpvPlant plant = model::ReduceRotor(
      model::AssembleRotor(model::DefaultRotorSpec()), model::ReductionMethod::kModal, 2);
  return plant;
}

double RelErr(double x, double ref) { return std::abs(x - ref) / std::abs(ref); }

class ScalarLqrTest : public ::testing::TestWithParam<double> {};

// 2 A P − P² b² / R + Q = 0  ⇒  P = R (A + √(A² + b² Q / R)) / b²,  K = −b P / R.
TEST_P(ScalarLqrTest, MatchesTheClosedForm) {
  const double a = 3.0, w = -0.05, b = 2.0, c = 0.5, cv = 0.2;
  const model::LpvPlant plant = ScalarPlant(a, w, b, c, cv, GetParam());
  Weights weights;
  weights.displacement_ref = 0.1;
  weights.velocity_ref = 2.0;
  weights.current_ref = 0.5;
  for (double p : {0.0, 40.0, 100.0}) {
    const double A = a + p * w;
    const double Q = c * c / 0.01 + cv * cv / 4.0;
    const double R = 1.0 / 0.25;
    const double P = R * (A + std::sqrt(A * A + b * b * Q / R)) / (b * b);
    const LqrDesign lqr = DesignLqr(plant, weights, p);
    ASSERT_TRUE(lqr.ok) << lqr.message;
    EXPECT_LT(RelErr(lqr.P(0, 0), P), 1e-10) << "p = " << p;
    EXPECT_LT(RelErr(lqr.K(0, 0), -b * P / R), 1e-10) << "p = " << p;
  }
}

// Filter: 2 A S − S² c² / V + W = 0, W = (b/ki)², V = σ²  ⇒  L = S c / V.
TEST_P(ScalarLqrTest, ObserverMatchesTheClosedForm) {
  const double a = -1.0, w = 0.1, b = 2.0, c = 0.5;
  const model::LpvPlant plant = ScalarPlant(a, w, b, c, 0.0, GetParam());
  Weights weights;
  weights.sensor_noise = 0.3;
  for (double p : {0.0, 25.0, 100.0}) {
    const double A = a + p * w;
    const double W = (b / plant.ki) * (b / plant.ki);
    const double V = 0.09;
    const double S = V * (A + std::sqrt(A * A + c * c * W / V)) / (c * c);
    const ObserverDesign obs = DesignObserver(plant, weights, p);
    ASSERT_TRUE(obs.ok) << obs.message;
    EXPECT_LT(RelErr(obs.S(0, 0), S), 1e-10) << "p = " << p;
    EXPECT_LT(RelErr(obs.L(0, 0), S * c / V), 1e-10) << "p = " << p;
    EXPECT_LT(A - obs.L(0, 0) * c, 0.0);
  }
}

// The modal scaling used inside must not change the answer.
INSTANTIATE_TEST_SUITE_P(Scalings, ScalarLqrTest, ::testing::Values(1.0, 7.5, 1e-3));

TEST(LqTest, WeightsFollowSpec) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd qh = StateWeight(plant, w);
  ASSERT_EQ(qh.rows(), 2 * plant.outputs());
  EXPECT_TRUE(qh.topRows(plant.outputs()).isApprox(plant.C / w.displacement_ref));
  EXPECT_TRUE(qh.bottomRows(plant.outputs()).isApprox(plant.Cv / w.velocity_ref));
  EXPECT_TRUE(InputWeight(plant, w).isApprox(
      Eigen::MatrixXd::Identity(plant.inputs(), plant.inputs()) * 4.0));
  EXPECT_TRUE(DisturbanceInput(plant, GammaMode::kPhysical).isApprox(plant.B / plant.ki));
  EXPECT_TRUE(DisturbanceInput(plant, GammaMode::kPaper)
                  .isApprox(Eigen::MatrixXd::Identity(plant.states(), plant.states())));
}

TEST(LqTest, LqrSolvesTheRiccatiEquationAndStabilises) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd qh = StateWeight(plant, w);
  const Eigen::MatrixXd Q = qh.transpose() * qh;
  const Eigen::MatrixXd R = InputWeight(plant, w);
  for (double p : {0.0, 628.0, 1571.0}) {
    const LqrDesign lqr = DesignLqr(plant, w, p);
    ASSERT_TRUE(lqr.ok) << lqr.message;
    const Eigen::MatrixXd A = plant.A(p);
    const Eigen::MatrixXd& P = lqr.P;
    const Eigen::MatrixXd res =
        A.transpose() * P + P * A - P * plant.B * R.inverse() * plant.B.transpose() * P + Q;
    const double scale = (A.transpose() * P).norm() + Q.norm();
    EXPECT_LT(res.norm() / scale, 1e-8) << "p = " << p;
    EXPECT_LT((P - P.transpose()).norm(), 1e-10 * P.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 0.0);
    EXPECT_TRUE(lqr.K.isApprox(-R.inverse() * plant.B.transpose() * P, 1e-9));
    EXPECT_LT(model::MaxRealPart(A + plant.B * lqr.K), 0.0) << "p = " << p;
  }
}

TEST(LqTest, ObserverGainStabilisesTheErrorDynamics) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd Bw = plant.B / plant.ki;
  const double v = w.sensor_noise * w.sensor_noise;
  std::vector<double> speeds;
  for (int k = 0; k <= 10; ++k) speeds.push_back(157.1 * k);
  const ObserverSchedule schedule = DesignObserverSchedule(plant, w, speeds);
  ASSERT_TRUE(schedule.ok) << schedule.message;
  ASSERT_EQ(schedule.L.size(), speeds.size());
  for (size_t k = 0; k < speeds.size(); ++k) {
    const Eigen::MatrixXd A = plant.A(speeds[k]);
    const Eigen::MatrixXd& L = schedule.L[k];
    ASSERT_EQ(L.rows(), plant.states());
    ASSERT_EQ(L.cols(), plant.outputs());
    EXPECT_LT(model::MaxRealPart(A - L * plant.C), 0.0) << "p = " << speeds[k];
    // L = S Cᵀ V⁻¹ with S the stabilising filter Riccati solution.
    const ObserverDesign obs = DesignObserver(plant, w, speeds[k]);
    ASSERT_TRUE(obs.ok);
    const Eigen::MatrixXd& S = obs.S;
    const Eigen::MatrixXd res =
        A * S + S * A.transpose() - S * plant.C.transpose() * plant.C * S / v + Bw * Bw.transpose();
    EXPECT_LT(res.norm() / ((A * S).norm() + (Bw * Bw.transpose()).norm()), 1e-8);
    EXPECT_TRUE(L.isApprox(S * plant.C.transpose() / v, 1e-9));
  }
}

TEST(LqTest, LowerBoundIsTheMaximumOfThePointwiseCosts) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd Bw = DisturbanceInput(plant, GammaMode::kPhysical);
  const std::vector<double> speeds = {0.0, 500.0, 1042.0, 1571.0};
  const LqrLowerBound bound = PointwiseLqrBound(plant, w, Bw, speeds);
  ASSERT_TRUE(bound.ok) << bound.message;
  ASSERT_EQ(bound.pointwise.size(), speeds.size());
  double best = 0.0;
  for (size_t k = 0; k < speeds.size(); ++k) {
    const LqrDesign lqr = DesignLqr(plant, w, speeds[k]);
    const double value = (Bw.transpose() * lqr.P * Bw).trace();
    EXPECT_LT(RelErr(bound.pointwise[k], value), 1e-12);
    EXPECT_GT(value, 0.0);
    best = std::max(best, value);
  }
  EXPECT_EQ(bound.gamma_lower_bound, best);
  EXPECT_EQ(RelativeGap(2.0, 1.0), 1.0);
}

TEST(LqTest, ConventionalControllerStabilisesTheReducedPlantAtItsDesignSpeed) {
  const model::LpvPlant& plant = DefaultPlant();
  const ConventionalLq lq = DesignConventionalLq(plant, Weights{});
  ASSERT_TRUE(lq.ok) << lq.message;
  EXPECT_EQ(lq.p, 1042.0);
  const int n = plant.states();
  Eigen::MatrixXd acl(2 * n, 2 * n);
  const Eigen::MatrixXd A = plant.A(lq.p);
  acl << A, plant.B * lq.K, lq.L * plant.C, A + plant.B * lq.K - lq.L * plant.C;
  EXPECT_LT(model::MaxRealPart(acl), 0.0);
}

// γ is an upper bound over all admissible speed trajectories, frozen ones included (SPEC §5).
class LowerBoundVsGammaTest
    : public ::testing::TestWithParam<std::tuple<LyapunovStructure, GammaMode>> {};

TEST_P(LowerBoundVsGammaTest, GammaIsAtLeastTheLowerBound) {
  const model::LpvPlant& plant = DefaultPlant();
  SynthesisOptions opts;
  opts.grid_points = 3;
  opts.lyapunov = std::get<0>(GetParam());
  opts.gamma_mode = std::get<1>(GetParam());
  const SynthesisResult result = SynthesiseGainScheduled(plant, opts);
  ASSERT_TRUE(result.ok) << result.message;
  const LqrLowerBound bound = PointwiseLqrBound(
      plant, opts.weights, DisturbanceInput(plant, opts.gamma_mode), result.speeds);
  ASSERT_TRUE(bound.ok) << bound.message;
  EXPECT_GT(bound.gamma_lower_bound, 0.0);
  EXPECT_GE(result.gamma, bound.gamma_lower_bound * (1.0 - 1e-6));
  EXPECT_GE(RelativeGap(result.gamma, bound.gamma_lower_bound), -1e-6);
}

INSTANTIATE_TEST_SUITE_P(
    Structures, LowerBoundVsGammaTest,
    ::testing::Values(std::make_tuple(LyapunovStructure::kAffine, GammaMode::kPhysical),
                      std::make_tuple(LyapunovStructure::kConstant, GammaMode::kPhysical),
                      std::make_tuple(LyapunovStructure::kAffine, GammaMode::kPaper)));

}  // namespace
}  // namespace gyrosyn::synthesis
