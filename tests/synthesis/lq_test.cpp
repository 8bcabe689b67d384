// Frozen-speed LQ designs (docs/synthesis.md#the-lmis lower bound, docs/synthesis.md#verification:
// observer and conventional controller): analytic scalar oracles, Riccati residuals and stability
// on the MBC500 stand-in, γ ≥ γ_lb; the Riccati path on dense speed grids, on a 40-state plant, and
// through `gyrosyn synth`.
#include "gyrosyn/synthesis/lq.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"
#include "synthesis/cli_test_util.h"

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
// r = 3 is the CLI default (12 states); r = 4 has 16 states.
const model::LpvPlant& DefaultPlant3() {
  static const model::LpvPlant plant = model::ReduceRotor(
      model::AssembleRotor(model::DefaultRotorSpec()), model::ReductionMethod::kModal, 3);
  return plant;
}
const model::LpvPlant& DefaultPlant4() {
  static const model::LpvPlant plant = model::ReduceRotor(
      model::AssembleRotor(model::DefaultRotorSpec()), model::ReductionMethod::kModal, 4);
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
    ASSERT_TRUE(lqr.ok()) << lqr.status.message();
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
    ASSERT_TRUE(obs.ok()) << obs.status.message();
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
    ASSERT_TRUE(lqr.ok()) << lqr.status.message();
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
  ASSERT_TRUE(schedule.ok()) << schedule.status.message();
  ASSERT_EQ(schedule.L.size(), speeds.size());
  for (size_t k = 0; k < speeds.size(); ++k) {
    const Eigen::MatrixXd A = plant.A(speeds[k]);
    const Eigen::MatrixXd& L = schedule.L[k];
    ASSERT_EQ(L.rows(), plant.states());
    ASSERT_EQ(L.cols(), plant.outputs());
    EXPECT_LT(model::MaxRealPart(A - L * plant.C), 0.0) << "p = " << speeds[k];
    // L = S Cᵀ V⁻¹ with S the stabilising filter Riccati solution.
    const ObserverDesign obs = DesignObserver(plant, w, speeds[k]);
    ASSERT_TRUE(obs.ok());
    const Eigen::MatrixXd& S = obs.S;
    const Eigen::MatrixXd res =
        A * S + S * A.transpose() - S * plant.C.transpose() * plant.C * S / v + Bw * Bw.transpose();
    EXPECT_LT(res.norm() / ((A * S).norm() + (Bw * Bw.transpose()).norm()), 1e-8);
    EXPECT_TRUE(L.isApprox(S * plant.C.transpose() / v, 1e-9));
  }
}

// The speeds are shared among threads, each computed alone: the same numbers for any count, and
// the first failure in speed order is the one reported.
TEST(LqTest, ScheduleAndLowerBoundAreTheSameForAnyThreadCount) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd Bw = DisturbanceInput(plant, GammaMode::kPhysical);
  std::vector<double> speeds;
  for (int k = 0; k <= 20; ++k) speeds.push_back(78.55 * k);
  const ObserverSchedule one = DesignObserverSchedule(plant, w, speeds, 1);
  const LqrLowerBound bound_one = PointwiseLqrBound(plant, w, Bw, speeds, 1);
  ASSERT_TRUE(one.ok() && bound_one.ok());
  for (int threads : {2, 3}) {
    SCOPED_TRACE(threads);
    const ObserverSchedule many = DesignObserverSchedule(plant, w, speeds, threads);
    ASSERT_TRUE(many.ok());
    ASSERT_EQ(many.L.size(), one.L.size());
    for (size_t k = 0; k < speeds.size(); ++k) EXPECT_TRUE(many.L[k] == one.L[k]) << k;
    const LqrLowerBound bound = PointwiseLqrBound(plant, w, Bw, speeds, threads);
    ASSERT_TRUE(bound.ok());
    EXPECT_EQ(bound.pointwise, bound_one.pointwise);
    EXPECT_EQ(bound.gamma_lower_bound, bound_one.gamma_lower_bound);
    EXPECT_EQ(bound.p_at_max, bound_one.p_at_max);
  }
  // Two failing speeds (NaN): the first is named whatever the thread count.
  std::vector<double> bad = speeds;
  bad[5] = std::numeric_limits<double>::quiet_NaN();
  bad[15] = std::numeric_limits<double>::infinity();
  const ObserverSchedule failed_one = DesignObserverSchedule(plant, w, bad, 1);
  const ObserverSchedule failed_two = DesignObserverSchedule(plant, w, bad, 2);
  ASSERT_FALSE(failed_one.ok());
  ASSERT_FALSE(failed_two.ok());
  EXPECT_EQ(failed_two.status.message(), failed_one.status.message());
  const LqrLowerBound bound_failed_one = PointwiseLqrBound(plant, w, Bw, bad, 1);
  const LqrLowerBound bound_failed_two = PointwiseLqrBound(plant, w, Bw, bad, 2);
  ASSERT_FALSE(bound_failed_one.ok());
  EXPECT_EQ(bound_failed_two.status.message(), bound_failed_one.status.message());
}

TEST(LqTest, LowerBoundIsTheMaximumOfThePointwiseCosts) {
  const model::LpvPlant& plant = DefaultPlant();
  const Weights w;
  const Eigen::MatrixXd Bw = DisturbanceInput(plant, GammaMode::kPhysical);
  const std::vector<double> speeds = {0.0, 500.0, 1042.0, 1571.0};
  const LqrLowerBound bound = PointwiseLqrBound(plant, w, Bw, speeds);
  ASSERT_TRUE(bound.ok()) << bound.status.message();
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
  ASSERT_TRUE(lq.ok()) << lq.status.message();
  EXPECT_EQ(lq.p, 1042.0);
  const int n = plant.states();
  Eigen::MatrixXd acl(2 * n, 2 * n);
  const Eigen::MatrixXd A = plant.A(lq.p);
  acl << A, plant.B * lq.K, lq.L * plant.C, A + plant.B * lq.K - lq.L * plant.C;
  EXPECT_LT(model::MaxRealPart(acl), 0.0);
}

// --- the Riccati path on dense grids and larger plants ---

std::vector<double> Grid(const model::LpvPlant& plant, int points) {
  std::vector<double> speeds;
  for (int k = 0; k < points; ++k)
    speeds.push_back(k == points - 1 ? plant.pmax : plant.pmax * k / (points - 1));
  return speeds;
}

// ρ_X of model::SolveCare (relative to the size of the terms), in plant coordinates, for
// Aᵀ X + X A − X G X + Q.
double RelativeResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd res = A.transpose() * X + X * A - X * G * X + Q;
  return res.norm() / ((A.transpose() * X).norm() + (X * A).norm() + (X * G * X).norm() + Q.norm());
}

// Every LQR and observer Riccati equation on `points` speeds: solved, stabilising, and with a
// relative residual below `residual_bound` in plant coordinates (printed).
void ExpectLqAtEverySpeed(const model::LpvPlant& plant, int points, double residual_bound) {
  const Weights w;
  const Eigen::MatrixXd qh = StateWeight(plant, w);
  const Eigen::MatrixXd Q = qh.transpose() * qh;
  const Eigen::MatrixXd R = InputWeight(plant, w);
  const Eigen::MatrixXd G = plant.B * R.inverse() * plant.B.transpose();
  const Eigen::MatrixXd Bw = plant.B / plant.ki;
  const double v = w.sensor_noise * w.sensor_noise;
  const Eigen::MatrixXd Gf = plant.C.transpose() * plant.C / v;
  double worst_lqr = 0.0, worst_obs = 0.0;
  for (double p : Grid(plant, points)) {
    const LqrDesign lqr = DesignLqr(plant, w, p);
    ASSERT_TRUE(lqr.ok()) << lqr.status.message();
    const ObserverDesign obs = DesignObserver(plant, w, p);
    ASSERT_TRUE(obs.ok()) << obs.status.message();
    const Eigen::MatrixXd A = plant.A(p);
    EXPECT_LT(model::MaxRealPart(A + plant.B * lqr.K), 0.0) << "p = " << p;
    EXPECT_LT(model::MaxRealPart(A - obs.L * plant.C), 0.0) << "p = " << p;
    worst_lqr = std::max(worst_lqr, RelativeResidual(A, G, Q, lqr.P));
    worst_obs =
        std::max(worst_obs, RelativeResidual(A.transpose(), Gf, Bw * Bw.transpose(), obs.S));
  }
  EXPECT_LT(worst_lqr, residual_bound);
  EXPECT_LT(worst_obs, residual_bound);
  std::printf(
      "%d states, %d speeds: largest relative residual in plant coordinates: LQR %.2g, "
      "observer %.2g\n",
      plant.states(), points, worst_lqr, worst_obs);
}

// Issue: `synth --grid 101` (and 201, 301, 2001) failed with "LQR Riccati equation at p = 267.07
// rad/s: SB02OD INFO = 4" (r = 3 under reference LAPACK; with OpenBLAS the same happens at r = 4
// near p = 267). Every speed of a 401-point grid, for r = 3 and r = 4.
TEST(LqRiccatiTest, DefaultPlantAt401Speeds) {
  const std::vector<double> speeds = Grid(DefaultPlant3(), 401);
  ASSERT_NE(std::find(speeds.begin(), speeds.end(), 1571.0 * 68 / 400), speeds.end());  // 267.07
  ExpectLqAtEverySpeed(DefaultPlant3(), 401, 1e-12);
  ExpectLqAtEverySpeed(DefaultPlant4(), 401, 1e-12);
}

// The Riccati data of DesignLqr / DesignObserver (modal-scaled coordinates x̃ = T x), for calls
// of model::SolveCare with chosen methods.
struct ScaledLq {
  Eigen::MatrixXd a, b, q, r;  // regulator
  Eigen::MatrixXd c, w, v;     // filter: SolveCare(aᵀ, cᵀ, w, v)
};
ScaledLq ScaledData(const model::LpvPlant& plant, double p) {
  const Weights weights;
  const Eigen::VectorXd t = plant.state_scale;
  const Eigen::VectorXd tinv = t.cwiseInverse();
  ScaledLq d;
  d.a = t.asDiagonal() * plant.A(p) * tinv.asDiagonal();
  d.b = t.asDiagonal() * plant.B;
  const Eigen::MatrixXd qh = StateWeight(plant, weights) * tinv.asDiagonal();
  d.q = qh.transpose() * qh;
  d.r = InputWeight(plant, weights);
  d.c = plant.C * tinv.asDiagonal();
  const Eigen::MatrixXd bw = t.asDiagonal() * DisturbanceInput(plant, GammaMode::kPhysical);
  d.w = bw * bw.transpose();
  d.v = weights.sensor_noise * weights.sensor_noise *
        Eigen::MatrixXd::Identity(plant.outputs(), plant.outputs());
  return d;
}

// The γ lower bound does not depend on the Riccati method: SB02OD (the default), SB02RD alone,
// and SB02OD without balancing (the solver before balancing was added; reported where it
// is accepted) agree to ~1e-12 relative on the default problem (21 speeds).
TEST(LqRiccatiTest, LowerBoundIsTheSameForEveryMethod) {
  const model::LpvPlant& plant = DefaultPlant3();
  const Eigen::MatrixXd Bw = DisturbanceInput(plant, GammaMode::kPhysical);
  const Eigen::VectorXd t = plant.state_scale;
  const std::vector<double> speeds = Grid(plant, 21);
  const LqrLowerBound bound = PointwiseLqrBound(plant, Weights{}, Bw, speeds);
  ASSERT_TRUE(bound.ok()) << bound.status.message();
  const Eigen::MatrixXd bw_scaled = t.cwiseInverse().asDiagonal() * Bw;  // Bwᵀ P Bw = b̃ᵀ P̃ b̃
  for (model::CareMethod method :
       {model::CareMethod::kSchur, model::CareMethod::kGeneralisedSchurUnbalanced}) {
    model::CareOptions options;
    options.methods = {method};
    double gamma = -1.0;
    int accepted = 0;
    for (double p : speeds) {
      const ScaledLq d = ScaledData(plant, p);
      const model::CareResult care = model::SolveCare(d.a, d.b, d.q, d.r, options);
      if (!care.ok) continue;
      ++accepted;
      gamma = std::max(gamma, (bw_scaled.transpose() * care.P * bw_scaled).trace());
    }
    if (method == model::CareMethod::kSchur) {
      ASSERT_EQ(accepted, 21);
    }
    if (accepted < 21) {
      std::printf("SB02OD-unbalanced accepted at %d of 21 speeds\n", accepted);
      continue;
    }
    EXPECT_LT(std::abs(gamma - bound.gamma_lower_bound), 1e-10 * bound.gamma_lower_bound)
        << "method " << static_cast<int>(method);
    std::printf("γ lower bound: default %.15g, %s %.15g\n", bound.gamma_lower_bound,
                method == model::CareMethod::kSchur ? "SB02RD" : "SB02OD-unbalanced", gamma);
  }
}

// A 5-element rotor (bearings on elements 1 and 5) at 10 modes per plane: 40 states. Issue: the
// filter equation was solved (SB02OD, unbalanced) to a relative residual of ~1e-8 and rejected
// by the fixed 1e-8 threshold, after the SDP had been solved.
constexpr const char* kFiveElementRotor = R"(
name = "five-element"
[material]
youngs_modulus = 2.06e11
density = 7850.0
[shaft]
diameter = 0.010
[[element]]
length = 0.09060
radius = 5.961e-3
[[element]]
length = 0.09060
radius = 5.961e-3
[[element]]
length = 0.03480
radius = 37.388e-3
[[element]]
length = 0.09060
radius = 5.961e-3
[[element]]
length = 0.09060
radius = 5.961e-3
[bearings]
elements = [1, 5]
force_constant = 2.0e-6
bias_current = 0.5
nominal_gap = 0.4e-3
[damping]
modal_ratio = 0.005
[speed]
max = 1571.0
)";

const model::LpvPlant& FiveElementPlant() {
  static const model::LpvPlant plant = model::ReduceRotor(
      model::AssembleRotor(model::ParseRotorSpec(kFiveElementRotor, "five-element test rotor")),
      model::ReductionMethod::kModal, 10);
  return plant;
}

TEST(LqRiccatiTest, FortyStateObserverAndLqrAreAccepted) {
  const model::LpvPlant& plant = FiveElementPlant();
  ASSERT_EQ(plant.states(), 40);
  ExpectLqAtEverySpeed(plant, 21, 1e-12);
  // The figures of the acceptance test, and what SB02OD without balancing gives.
  double worst = 0.0, worst_tolerance = 0.0, worst_unbalanced = 0.0;
  model::CareOptions unbalanced;
  unbalanced.methods = {model::CareMethod::kGeneralisedSchurUnbalanced};
  for (double p : Grid(plant, 21)) {
    const ScaledLq d = ScaledData(plant, p);
    const model::CareResult care = model::SolveCare(d.a.transpose(), d.c.transpose(), d.w, d.v);
    ASSERT_TRUE(care.ok) << care.message;
    EXPECT_EQ(care.method, "SB02OD");
    EXPECT_LE(care.relative_residual, care.residual_tolerance);
    worst = std::max(worst, care.relative_residual);
    worst_tolerance = std::max(worst_tolerance, care.residual_tolerance);
    const model::CareResult plain =
        model::SolveCare(d.a.transpose(), d.c.transpose(), d.w, d.v, unbalanced);
    worst_unbalanced = std::max(worst_unbalanced, plain.relative_residual);
  }
  EXPECT_LT(worst, 1e-12);
  std::printf(
      "40-state filter equation, 21 speeds: largest relative residual %.2g (tolerance up "
      "to %.2g); SB02OD without balancing: %.2g\n",
      worst, worst_tolerance, worst_unbalanced);
}

// The reproduction of the grid failure, end to end: `gyrosyn synth --grid 101 --solver fast`
// (~4 s). Also run with Debian's reference LAPACK/BLAS in front of the library path when they
// are installed, the configuration in which the failure was first seen: the result must not
// depend on which LAPACK build is loaded.
TEST(LqRiccatiTest, SynthOn101PointGridSucceeds) {
  namespace fs = std::filesystem;
  const std::string reference_lapack =
      "/usr/lib/x86_64-linux-gnu/lapack:/usr/lib/x86_64-linux-gnu/blas";
  std::vector<std::pair<std::string, std::string>> configurations = {
      {"default LAPACK", "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1"}};
  if (fs::exists("/usr/lib/x86_64-linux-gnu/lapack/liblapack.so.3") &&
      fs::exists("/usr/lib/x86_64-linux-gnu/blas/libblas.so.3")) {
    configurations.push_back({"reference LAPACK",
                              "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "
                              "LD_LIBRARY_PATH=" +
                                  reference_lapack});
  } else {
    std::printf("reference LAPACK/BLAS not installed: only the default LAPACK is run\n");
  }
  std::vector<std::string> bounds;
  for (const auto& [name, env] : configurations) {
    cli_test::ScopedTempDir out("lq_riccati");
    const cli_test::RunResult r = cli_test::RunGyrosyn(
        "lq_riccati", "synth --grid 101 --solver fast --out '" + out.path() + "'", env);
    ASSERT_EQ(r.code, 0) << name << ":\n" << r.output;
    EXPECT_TRUE(fs::exists(fs::path(out.path()) / "gains.json")) << name;
    const std::size_t at = r.output.find("pointwise-LQR lower bound ");
    ASSERT_NE(at, std::string::npos) << name << ":\n" << r.output;
    bounds.push_back(r.output.substr(at, r.output.find(' ', at + 26) - at));
  }
  for (const std::string& b : bounds) EXPECT_EQ(b, bounds.front());
}

// γ is an upper bound over all admissible speed trajectories, frozen ones included
// (docs/synthesis.md#the-lmis).
class LowerBoundVsGammaTest
    : public ::testing::TestWithParam<std::tuple<LyapunovStructure, GammaMode>> {};

TEST_P(LowerBoundVsGammaTest, GammaIsAtLeastTheLowerBound) {
  const model::LpvPlant& plant = DefaultPlant();
  SynthesisOptions opts;
  opts.grid_points = 3;
  opts.lyapunov = std::get<0>(GetParam());
  opts.gamma_mode = std::get<1>(GetParam());
  const SynthesisResult result = SynthesiseGainScheduled(plant, opts);
  ASSERT_TRUE(result.ok()) << result.status.message();
  const LqrLowerBound bound = PointwiseLqrBound(
      plant, opts.weights, DisturbanceInput(plant, opts.gamma_mode), result.speeds);
  ASSERT_TRUE(bound.ok()) << bound.status.message();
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
