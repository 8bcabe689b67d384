#include "gyrosyn/simulation/unbalance_response.h"

#include <cmath>
#include <complex>
#include <string>

#include <gtest/gtest.h>

#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/state_space.h"
#include "simulation_test_util.h"

namespace gyrosyn::synthesis {
namespace {

using testing::DefaultFullModel;
using testing::DefaultRotor;
using testing::DesignPlant;
using testing::LqDesignTable;
using testing::ZeroGainTable;
using cd = std::complex<double>;

const GainTable& Table() {
  static const GainTable table = LqDesignTable(DesignPlant(), {0.0, 523.0, 1047.0, 1571.0});
  return table;
}

TEST(UnbalanceResponse, UniformSpeedsHasExactEnds) {
  const auto s = UniformSpeeds(100.0, 1571.0, 7);
  ASSERT_EQ(s.size(), 7u);
  EXPECT_EQ(s.front(), 100.0);
  EXPECT_EQ(s.back(), 1571.0);
  EXPECT_NEAR(s[1] - s[0], (1571.0 - 100.0) / 6, 1e-12);
  EXPECT_THROW(UniformSpeeds(0.0, 1.0, 1), std::invalid_argument);
}

// Independent route: the loop as a 2-input state-space system and model::FrequencyResponse.
TEST(UnbalanceResponse, MatchesClosedLoopTransferFunctions) {
  const model::LpvPlant& full = DefaultFullModel();
  const Unbalance u{2.0e-6, 0.7};
  for (const ObserverController& c :
       {GainScheduledController(Table()), ConventionalController(Table())}) {
    for (double p : {150.0, 800.0, 1300.0}) {
      const UnbalanceResponsePoint pt = FrozenUnbalanceResponseAt(full, u, c, p);
      const Eigen::MatrixXd acl = LoopMatrix(full, c, p);
      const int n = full.states(), nz = static_cast<int>(acl.rows());
      Eigen::MatrixXd K, L;
      double pobs = 0.0;
      c.At(p, &K, &L, &pobs);
      model::StateSpace sys;
      sys.A = acl;
      sys.B = Eigen::MatrixXd::Zero(nz, 2);
      sys.B.topRows(n) = full.Bd;
      sys.C = Eigen::MatrixXd::Zero(full.outputs() + full.inputs(), nz);
      sys.C.topLeftCorner(full.outputs(), n) = full.C;
      sys.C.bottomRightCorner(full.inputs(), nz - n) = K;
      sys.D = Eigen::MatrixXd::Zero(sys.C.rows(), 2);
      const cd fh = u.magnitude * p * p * std::polar(1.0, u.phase);
      const cd fv = cd(0, 1) * fh;
      for (int i = 0; i < full.outputs(); ++i) {
        const cd expected = model::FrequencyResponse(sys, i, 0, p) * fh +
                            model::FrequencyResponse(sys, i, 1, p) * fv;
        EXPECT_NEAR(std::abs(pt.y(i) - expected), 0.0, 1e-9 * std::abs(expected))
            << c.name << " p = " << p << " sensor " << i;
      }
      for (int i = 0; i < full.inputs(); ++i) {
        const int row = full.outputs() + i;
        const cd expected = model::FrequencyResponse(sys, row, 0, p) * fh +
                            model::FrequencyResponse(sys, row, 1, p) * fv;
        EXPECT_NEAR(std::abs(pt.u(i) - expected), 0.0, 1e-9 * std::abs(expected));
      }
      EXPECT_NEAR(pt.max_real, model::MaxRealPart(acl), 1e-12 * std::abs(pt.max_real) + 1e-12);
    }
  }
}

TEST(UnbalanceResponse, LinearInMagnitudeAndPhaseOnlyRotates) {
  const ObserverController c = GainScheduledController(Table());
  const double p = 1000.0;
  const UnbalanceResponsePoint a =
      FrozenUnbalanceResponseAt(DefaultFullModel(), {1.0e-6, 0.0}, c, p);
  const UnbalanceResponsePoint b =
      FrozenUnbalanceResponseAt(DefaultFullModel(), {3.0e-6, 1.2}, c, p);
  for (int i = 0; i < a.y.size(); ++i) {
    const cd expected = 3.0 * a.y(i) * std::polar(1.0, 1.2);
    EXPECT_NEAR(std::abs(b.y(i) - expected), 0.0, 1e-12 * std::abs(expected));
    EXPECT_NEAR(b.y_amplitude(i), 3.0 * a.y_amplitude(i), 1e-12 * b.y_amplitude(i));
  }
  const UnbalanceResponsePoint zero = FrozenUnbalanceResponseAt(DefaultFullModel(), {}, c, p);
  EXPECT_EQ(zero.y_amplitude.maxCoeff(), 0.0);
  EXPECT_EQ(zero.u_amplitude.maxCoeff(), 0.0);
}

// The force grows as p²: at low speed (far below every mode) the displacement follows U p²/k,
// so doubling p roughly quadruples the amplitude.
TEST(UnbalanceResponse, LowSpeedAmplitudeGrowsWithSpeedSquared) {
  const ObserverController c = ConventionalController(Table());
  const Unbalance u = RotorUnbalance(DefaultRotor());
  const auto a = FrozenUnbalanceResponseAt(DefaultFullModel(), u, c, 5.0);
  const auto b = FrozenUnbalanceResponseAt(DefaultFullModel(), u, c, 10.0);
  EXPECT_NEAR(b.y_amplitude(0) / a.y_amplitude(0), 4.0, 0.05);
}

TEST(UnbalanceResponse, FlagsUnstableFrozenLoops) {
  const std::vector<double> grid = UniformSpeeds(0.0, 1571.0, 12);
  const Unbalance u = RotorUnbalance(DefaultRotor());
  const UnbalanceResponse open = FrozenUnbalanceResponse(
      DefaultFullModel(), u, GainScheduledController(ZeroGainTable(Table())), grid);
  EXPECT_FALSE(open.all_stable);
  EXPECT_EQ(open.unstable_speeds, grid);
  EXPECT_EQ(open.peak_displacement, 0.0);  // no stable point, no steady state
  for (const auto& pt : open.points) {
    EXPECT_FALSE(pt.stable);
    EXPECT_GT(pt.max_real, 100.0);  // AMB negative stiffness: poles 211–440 s⁻¹ at p = 0
  }

  const UnbalanceResponse gs =
      FrozenUnbalanceResponse(DefaultFullModel(), u, GainScheduledController(Table()), grid);
  EXPECT_TRUE(gs.all_stable);
  EXPECT_TRUE(gs.unstable_speeds.empty());
  EXPECT_GT(gs.peak_displacement, 0.0);
  EXPECT_GT(gs.peak_current, 0.0);
  ASSERT_EQ(gs.points.size(), grid.size());
  double best = 0.0;
  for (const auto& pt : gs.points) {
    EXPECT_LT(pt.max_real, 0.0);
    best = std::max(best, pt.y_amplitude(0));
  }
  EXPECT_EQ(gs.peak_displacement, best);
}

// The unbalance turns with the spin (v → h) and so drives the forward whirl. A rotor with clearly
// split branches on stiff, damped passive supports at the bearing nodes, so the uncontrolled
// rotor is stable and the zero-gain loop is the bare rotor (plus the decoupled observer): the
// response must peak at the forward critical speed of model::ComputeCriticalSpeeds, well away
// from the backward crossing. The same loop driven by the mirrored force (turning h → v) must
// peak at the backward crossing instead, so the check tells the two directions apart.
TEST(UnbalanceResponse, PeaksAtTheForwardCriticalSpeedNotTheBackwardOne) {
  // An overhung disk (Jp = 2 Jd) on a shaft between two stiff, damped supports (also the AMB
  // nodes): its first mode couples translation and tilt, so the gyroscopic moment splits it
  // into a rising forward and a falling backward branch.
  const std::string text = R"(name = "overhung"
[material]
youngs_modulus = 2.06e11
density = 7850.0
[shaft]
diameter = 0.010
[[element]]
length = 0.05
radius = 0.01
[[element]]
length = 0.20
radius = 0.01
[[element]]
length = 0.10
radius = 0.01
[[element]]
length = 0.02
radius = 0.06
[bearings]
elements = [1, 3]
force_constant = 2.0e-6
bias_current = 1.0
nominal_gap = 0.4e-3
[damping]
modal_ratio = 0.01
[speed]
max = 1571.0
acceleration = 26.1
[unbalance]
element = 4
magnitude = 2.0e-6
phase = 0.0
[[support]]
node = 1
k_h = 2.0e6
k_v = 2.0e6
c_h = 60.0
c_v = 60.0
[[support]]
node = 3
k_h = 2.0e6
k_v = 2.0e6
c_h = 60.0
c_v = 60.0
)";
  const model::RotorModel rotor = model::AssembleRotor(model::ParseRotorSpec(text, "split.toml"));
  const model::LpvPlant full = model::FullModel(rotor);
  const model::LpvPlant plant = model::ReduceRotor(rotor, model::ReductionMethod::kModal, 3);
  const ObserverController c =
      GainScheduledController(ZeroGainTable(LqDesignTable(plant, {0.0, 800.0, 1571.0})));
  const Unbalance u = RotorUnbalance(rotor);
  // Up to 600 rad/s: the overhung mode's forward (≈ 359 rad/s) and backward (≈ 253 rad/s)
  // crossings; the support-dominated mode near 814 rad/s hardly splits and is left out.
  const std::vector<double> grid = UniformSpeeds(20.0, 600.0, 300);
  const UnbalanceResponse r = FrozenUnbalanceResponse(full, u, c, grid);
  ASSERT_TRUE(r.all_stable);

  // Forward (and planar) critical speeds of the rotor: ω_forward(p) = p.
  model::CriticalSpeedOptions co;
  co.max_speed = grid.back();
  const std::vector<model::CriticalSpeed> forward = model::ComputeCriticalSpeeds(rotor, co);
  ASSERT_FALSE(forward.empty());
  // Backward crossings: Im λ(p) − p changes sign on a backward-whirling mode.
  std::vector<double> backward;
  double prev_gap = 0.0;
  for (int k = 0; k < static_cast<int>(grid.size()); k += 3) {
    const double p = grid[k];
    model::ModesAtSpeedOptions o;
    o.count = 8;
    o.shapes = false;
    double gap = 1e300;  // backward mode nearest to ω = p
    for (const model::RotorMode& m : model::ModesAtSpeed(rotor, p, o)) {
      if (m.whirl != model::Whirl::kBackward) continue;
      if (std::abs(m.damped_frequency - p) < std::abs(gap)) gap = m.damped_frequency - p;
    }
    if (k > 0 && gap < 1e299 && prev_gap < 1e299 && (gap < 0) != (prev_gap < 0) &&
        std::abs(gap) < 100.0) {
      backward.push_back(p);
    }
    prev_gap = gap;
  }
  ASSERT_FALSE(backward.empty()) << "the test rotor must have a backward crossing";

  double nearest_forward = 1e300;
  for (const auto& cs : forward) {
    if (std::abs(cs.speed - r.peak_speed) < std::abs(nearest_forward - r.peak_speed))
      nearest_forward = cs.speed;
  }
  const double dp = grid[1] - grid[0];
  EXPECT_NEAR(r.peak_speed, nearest_forward, 2.0 * dp);
  for (double b : backward) EXPECT_GT(std::abs(b - r.peak_speed), 0.1 * b);

  // Mirrored force (turning h → v): F_v = −j F_h.
  double mirrored_peak = 0.0, mirrored_speed = 0.0;
  const int n = full.states();
  for (double p : grid) {
    const Eigen::MatrixXd acl = LoopMatrix(full, c, p);
    const cd fh = u.magnitude * p * p * std::polar(1.0, u.phase);
    Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(acl.rows());
    rhs.head(n) = full.Bd.col(0).cast<cd>() * fh + full.Bd.col(1).cast<cd>() * (cd(0, -1) * fh);
    Eigen::MatrixXcd m = -acl.cast<cd>();
    m.diagonal().array() += cd(0, p);
    const double a = std::abs((full.C.cast<cd>() * m.partialPivLu().solve(rhs).head(n))(0));
    if (a > mirrored_peak) {
      mirrored_peak = a;
      mirrored_speed = p;
    }
  }
  double nearest_backward = backward.front();
  for (double b : backward)
    if (std::abs(b - mirrored_speed) < std::abs(nearest_backward - mirrored_speed))
      nearest_backward = b;
  EXPECT_NEAR(mirrored_speed, nearest_backward, 0.03 * nearest_backward);
}

TEST(UnbalanceResponse, RejectsMismatchedController) {
  ObserverController c = GainScheduledController(Table());
  c.K.front() = Eigen::MatrixXd::Zero(2, 2);
  EXPECT_THROW(FrozenUnbalanceResponse(DefaultFullModel(), {}, c, {100.0}), std::invalid_argument);
  EXPECT_THROW(
      FrozenUnbalanceResponse(DefaultFullModel(), {}, GainScheduledController(Table()), {100.0}, 9),
      std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::synthesis
