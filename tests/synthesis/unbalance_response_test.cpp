#include "gyrosyn/simulation/unbalance_response.h"

#include <cmath>
#include <complex>

#include <gtest/gtest.h>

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
      const cd fv = cd(0, -1) * fh;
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
