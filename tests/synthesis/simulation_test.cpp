#include "gyrosyn/simulation/run_up.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>
#include <boost/numeric/odeint.hpp>

#include "gyrosyn/model/state_space.h"
#include "gyrosyn/simulation/unbalance_response.h"
#include "simulation_test_util.h"

namespace gyrosyn::synthesis {
namespace {

using testing::DefaultFullModel;
using testing::DefaultRotor;
using testing::DesignPlant;
using testing::LqDesignTable;
using testing::ZeroGainTable;

const GainTable& Table() {
  static const GainTable table =
      LqDesignTable(DesignPlant(), {0.0, 392.75, 785.5, 1178.25, 1571.0});
  return table;
}

Unbalance DefaultUnbalance() { return RotorUnbalance(DefaultRotor()); }

TEST(Simulation, RotorUnbalanceIsTheSpecValue) {
  const Unbalance u = DefaultUnbalance();
  EXPECT_DOUBLE_EQ(u.magnitude, 2.0e-6);
  EXPECT_DOUBLE_EQ(u.phase, 0.0);
}

TEST(Simulation, ZeroUnbalanceAndZeroStateStaysExactlyZero) {
  RunUpOptions o;
  o.p0 = 900.0;
  o.p1 = 1000.0;
  o.output_samples = 50;
  for (const GainTable& table : {Table(), ZeroGainTable(Table())}) {
    for (const ObserverController& c :
         {GainScheduledController(table), ConventionalController(table)}) {
      const RunUpResult r = SimulateRunUp(DefaultFullModel(), Unbalance{}, c, o);
      EXPECT_FALSE(r.diverged) << c.name;
      EXPECT_EQ(r.peak_displacement, 0.0) << c.name;
      EXPECT_EQ(r.peak_current, 0.0) << c.name;
      EXPECT_EQ(r.series.y.cwiseAbs().maxCoeff(), 0.0) << c.name;
      EXPECT_EQ(r.series.u.cwiseAbs().maxCoeff(), 0.0) << c.name;
      EXPECT_GT(r.steps, 1000);
      EXPECT_NEAR(r.series.p.back(), 1000.0, 1e-9);
    }
  }
}

// Starting on the steady-state orbit of the frequency-domain solution, the time simulation at a
// frozen speed must stay on it: y(t) = Re{Y e^{jpt}} at every sample.
TEST(Simulation, FrozenSpeedStartedOnTheSteadyStateStaysOnIt) {
  const double p = 700.0;
  const ObserverController c = GainScheduledController(Table());
  const UnbalanceResponsePoint ss =
      FrozenUnbalanceResponseAt(DefaultFullModel(), DefaultUnbalance(), c, p);
  ASSERT_TRUE(ss.stable);
  const Eigen::MatrixXd acl = LoopMatrix(DefaultFullModel(), c, p);
  const int n = DefaultFullModel().states();
  // Recover the full steady state [x; x̂] = Re{Z}: Z = (jp − Acl)⁻¹ [Bd F; 0].
  using cd = std::complex<double>;
  const cd fh = DefaultUnbalance().magnitude * p * p;
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(acl.rows());
  rhs.head(n) = DefaultFullModel().Bd.col(0).cast<cd>() * fh +
                DefaultFullModel().Bd.col(1).cast<cd>() * (cd(0, 1) * fh);
  Eigen::MatrixXcd m = -acl.cast<cd>();
  m.diagonal().array() += cd(0, p);
  const Eigen::VectorXcd z = m.partialPivLu().solve(rhs);

  RunUpOptions o;
  o.p0 = p;
  o.acceleration = 0.0;
  o.duration = 0.5;
  o.output_samples = 777;
  o.initial_state = z.head(n).real();
  o.initial_estimate = z.tail(acl.rows() - n).real();
  const RunUpResult r = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, o);
  ASSERT_FALSE(r.diverged);
  const double amp = ss.y_amplitude.maxCoeff();
  double worst = 0.0;
  for (int k = 0; k < r.series.rows(); ++k) {
    const double t = r.series.t[k];
    for (int i = 0; i < ss.y.size(); ++i) {
      const double expected = (ss.y(i) * std::polar(1.0, p * t)).real();
      worst = std::max(worst, std::abs(r.series.y(k, i) - expected));
    }
    for (int i = 0; i < ss.u.size(); ++i) {
      const double expected = (ss.u(i) * std::polar(1.0, p * t)).real();
      EXPECT_NEAR(r.series.u(k, i), expected, 1e-6 * ss.u_amplitude.maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-6 * amp);
  EXPECT_EQ(r.discretisations, 1);  // constant speed: one exponential
}

// From rest at a frozen speed the response converges to the frequency-domain amplitude.
TEST(Simulation, FrozenSpeedConvergesToFrequencyDomainAmplitude) {
  for (const double p : {300.0, 1042.0}) {
    for (const ObserverController& c :
         {GainScheduledController(Table()), ConventionalController(Table())}) {
      const UnbalanceResponsePoint ss =
          FrozenUnbalanceResponseAt(DefaultFullModel(), DefaultUnbalance(), c, p);
      ASSERT_TRUE(ss.stable) << c.name << " at p = " << p;
      const double decay = -ss.max_real;  // slowest closed-loop decay rate, s⁻¹
      RunUpOptions o;
      o.p0 = p;
      o.acceleration = 0.0;
      o.duration = std::clamp(25.0 / decay, 0.3, 6.0);
      o.output_samples = 500;
      o.samples_per_revolution = 64;  // sampled peak within 0.12 % of the true one
      const RunUpResult r = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, o);
      ASSERT_FALSE(r.diverged);
      // Envelope over the last 5 % of the run (many revolutions).
      const int rows = r.series.rows();
      for (int i = 0; i < ss.y.size(); ++i) {
        const double sim = r.series.y_envelope.col(i).tail(rows / 20).maxCoeff();
        EXPECT_NEAR(sim, ss.y_amplitude(i), 0.01 * ss.y_amplitude(i))
            << c.name << " p = " << p << " sensor " << i << " (T = " << o.duration << " s)";
      }
    }
  }
}

// The ṗ term and the exponential integrator against Boost.Odeint (dopri5, tight tolerances) on
// the exact time-varying ODE, at low speed and high acceleration where ṗ ~ p².
TEST(Simulation, MatchesAdaptiveRungeKuttaIncludingSpeedDerivativeTerm) {
  const model::LpvPlant& full = DefaultFullModel();
  const ObserverController c = ConventionalController(Table());  // loop affine in p
  const Eigen::MatrixXd a0 = LoopMatrix(full, c, 0.0);
  const Eigen::MatrixXd a1 = LoopMatrix(full, c, 1.0) - a0;
  const int n = full.states(), nz = static_cast<int>(a0.rows());
  const double U = DefaultUnbalance().magnitude, p0 = 20.0, alpha = 2000.0, T = 0.1;

  RunUpOptions o;
  o.p0 = p0;
  o.p1 = p0 + alpha * T;
  o.acceleration = alpha;
  o.output_samples = 101;
  o.max_step = 2e-4;
  o.speed_step = 0.25;
  const RunUpResult r = SimulateRunUp(full, DefaultUnbalance(), c, o);
  ASSERT_FALSE(r.diverged);

  using State = std::vector<double>;
  auto rhs = [&](const State& x, State& dx, double t) {
    const double p = p0 + alpha * t, phi = p0 * t + 0.5 * alpha * t * t;
    Eigen::Map<const Eigen::VectorXd> z(x.data(), nz);
    Eigen::Map<Eigen::VectorXd> dz(dx.data(), nz);
    dz.noalias() = (a0 + p * a1) * z;
    const double fh = U * (p * p * std::cos(phi) + alpha * std::sin(phi));
    const double fv = -U * (p * p * std::sin(phi) - alpha * std::cos(phi));
    dz.head(n) += full.Bd.col(0) * fh + full.Bd.col(1) * fv;
  };
  namespace odeint = boost::numeric::odeint;
  auto stepper = odeint::make_dense_output(1e-12, 1e-9, odeint::runge_kutta_dopri5<State>());
  State x(nz, 0.0);
  double worst = 0.0, amp = 0.0;
  double t_prev = 0.0;
  for (int k = 1; k < r.series.rows(); ++k) {
    const double t = r.series.t[k];
    odeint::integrate_adaptive(stepper, rhs, x, t_prev, t, 1e-6);
    t_prev = t;
    Eigen::Map<const Eigen::VectorXd> z(x.data(), nz);
    const Eigen::VectorXd y = full.C * z.head(n);
    worst = std::max(worst, (y - r.series.y.row(k).transpose()).cwiseAbs().maxCoeff());
    amp = std::max(amp, y.cwiseAbs().maxCoeff());
  }
  ASSERT_GT(amp, 0.0);
  EXPECT_LT(worst, 2e-3 * amp);

  // Without the ṗ terms the answer is visibly different: the term matters here.
  double worst_without = 0.0;
  {
    const double alpha_free = alpha;
    auto rhs_no_pdot = [&](const State& x, State& dx, double t) {
      const double p = p0 + alpha_free * t, phi = p0 * t + 0.5 * alpha_free * t * t;
      Eigen::Map<const Eigen::VectorXd> z(x.data(), nz);
      Eigen::Map<Eigen::VectorXd> dz(dx.data(), nz);
      dz.noalias() = (a0 + p * a1) * z;
      dz.head(n) += U * p * p * (full.Bd.col(0) * std::cos(phi) - full.Bd.col(1) * std::sin(phi));
    };
    State xw(nz, 0.0);
    auto st = odeint::make_dense_output(1e-12, 1e-9, odeint::runge_kutta_dopri5<State>());
    t_prev = 0.0;
    for (int k = 1; k < r.series.rows(); ++k) {
      const double t = r.series.t[k];
      odeint::integrate_adaptive(st, rhs_no_pdot, xw, t_prev, t, 1e-6);
      t_prev = t;
      Eigen::Map<const Eigen::VectorXd> z(xw.data(), nz);
      const Eigen::VectorXd y = full.C * z.head(n);
      worst_without =
          std::max(worst_without, (y - r.series.y.row(k).transpose()).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_GT(worst_without, 20 * worst);
}

// An extreme acceleration makes the run last 1e-47 s: the output rows are still due by their own
// spacing (an absolute time slack made the row counter overflow and the run loop forever).
TEST(Simulation, ExtremeAccelerationFinishesWithOrderedRows) {
  RunUpOptions o;
  o.acceleration = 1e50;
  o.output_samples = 100;
  const RunUpResult r =
      SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), GainScheduledController(Table()), o);
  ASSERT_FALSE(r.series.t.empty());
  EXPECT_LE(r.series.t.size(), 101u);
  for (size_t k = 1; k < r.series.t.size(); ++k) EXPECT_GT(r.series.t[k], r.series.t[k - 1]);
  EXPECT_NEAR(r.series.p.back(), o.p1 > 0 ? o.p1 : DefaultFullModel().pmax, 1e-6);
}

TEST(Simulation, TwoStepSizesAgreeWithinOnePercentInPeakAmplitude) {
  RunUpOptions coarse;
  coarse.p0 = 900.0;
  coarse.p1 = 1200.0;
  coarse.output_samples = 200;
  RunUpOptions fine = coarse;
  fine.speed_step = 0.25;
  fine.samples_per_revolution = 160;
  for (const ObserverController& c :
       {GainScheduledController(Table()), ConventionalController(Table())}) {
    const RunUpResult a = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, coarse);
    const RunUpResult b = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, fine);
    ASSERT_FALSE(a.diverged);
    ASSERT_FALSE(b.diverged);
    EXPECT_GT(b.discretisations, 3 * a.discretisations);
    EXPECT_NEAR(a.peak_displacement, b.peak_displacement, 0.01 * b.peak_displacement) << c.name;
    EXPECT_NEAR(a.peak_speed, b.peak_speed, 2.0) << c.name;
    EXPECT_NEAR(a.peak_current, b.peak_current, 0.01 * b.peak_current) << c.name;
  }
}

// The verdict of a run (diverged or not) agrees with the frozen-speed eigenvalue check.
TEST(Simulation, DivergenceVerdictAgreesWithFrozenEigenvalues) {
  const std::vector<double> grid = UniformSpeeds(0.0, 400.0, 41);
  struct Case {
    ObserverController controller;
    bool expect_stable;
  };
  const GainTable zero = ZeroGainTable(Table());
  const std::vector<Case> cases = {{GainScheduledController(Table()), true},
                                   {ConventionalController(Table()), true},
                                   {GainScheduledController(zero), false},
                                   {ConventionalController(zero), false}};
  RunUpOptions o;
  o.p0 = 0.0;
  o.p1 = 400.0;
  o.acceleration = 100.0;
  o.output_samples = 100;
  for (const Case& k : cases) {
    const UnbalanceResponse fr =
        FrozenUnbalanceResponse(DefaultFullModel(), DefaultUnbalance(), k.controller, grid);
    const RunUpResult r = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), k.controller, o);
    EXPECT_EQ(fr.all_stable, k.expect_stable) << k.controller.name;
    EXPECT_EQ(!r.diverged, fr.all_stable) << k.controller.name << ": " << r.message;
    if (r.diverged) {
      EXPECT_LT(r.diverged_time,
                1.0);  // open-loop poles of ~200–440 s⁻¹ (docs/model.md#shipped-rotors)
      EXPECT_NEAR(r.diverged_speed, o.p0 + o.acceleration * r.diverged_time, 1e-9);
      EXPECT_NE(r.message.find("diverged at t = "), std::string::npos);
      EXPECT_NEAR(r.final_time, r.diverged_time, 1e-12);
    }
  }
}

TEST(Simulation, CurrentLimitSaturatesAndIsReported) {
  RunUpOptions o;
  o.p0 = 950.0;
  o.p1 = 1100.0;
  o.output_samples = 100;
  const ObserverController c = GainScheduledController(Table());
  const RunUpResult free_run = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, o);
  ASSERT_FALSE(free_run.diverged);
  ASSERT_GT(free_run.peak_current, 0.0);
  EXPECT_EQ(free_run.saturated_steps, 0);

  // A limit above the peak never acts: bit-identical trajectory.
  RunUpOptions loose = o;
  loose.current_limit = 2.0 * free_run.peak_current;
  const RunUpResult a = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, loose);
  EXPECT_EQ(a.saturated_steps, 0);
  EXPECT_EQ(a.peak_displacement, free_run.peak_displacement);

  // A limit at half the peak acts, is counted, and bounds the applied current.
  RunUpOptions tight = o;
  tight.current_limit = 0.5 * free_run.peak_current;
  const RunUpResult b = SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), c, tight);
  EXPECT_GT(b.saturated_steps, 0);
  EXPECT_GT(b.saturated_seconds, 0.0);
  EXPECT_GE(b.first_saturation_time, 0.0);
  EXPECT_LE(b.peak_current, tight.current_limit * (1 + 1e-12));
  EXPECT_LE(b.series.u.cwiseAbs().maxCoeff(), tight.current_limit * (1 + 1e-12));
  EXPECT_NE(b.peak_displacement, free_run.peak_displacement);
}

TEST(Simulation, PeakWindowAndSeriesShape) {
  RunUpOptions o;
  o.p0 = 800.0;
  o.p1 = 1000.0;
  o.output_samples = 300;
  o.window_lo = 850.0;
  o.window_hi = 900.0;
  const RunUpResult r =
      SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), GainScheduledController(Table()), o);
  ASSERT_FALSE(r.diverged);
  EXPECT_NEAR(r.series.rows(), 300, 1);
  EXPECT_EQ(r.series.t.front(), 0.0);
  EXPECT_NEAR(r.series.t.back(), 200.0 / 26.1, 1e-9);
  EXPECT_EQ(r.series.y.rows(), r.series.rows());
  EXPECT_EQ(r.series.y.cols(), 4);
  EXPECT_EQ(r.series.u.cols(), 4);
  EXPECT_GE(r.window_peak_speed, 850.0);
  EXPECT_LE(r.window_peak_speed, 900.0);
  EXPECT_LE(r.window_peak_displacement, r.peak_displacement);
  EXPECT_DOUBLE_EQ(r.series.y_envelope.col(0).maxCoeff(), r.peak_displacement);
  EXPECT_DOUBLE_EQ(r.peak_sensor(0), r.peak_displacement);
  for (int k = 1; k < r.series.rows(); ++k) {
    EXPECT_GT(r.series.t[k], r.series.t[k - 1]);
    EXPECT_GE(r.series.y_envelope(k, 0), std::abs(r.series.y(k, 0)));
  }
}

TEST(Simulation, ProgressIsReportedMonotonically) {
  RunUpOptions o;
  o.p0 = 100.0;
  o.p1 = 200.0;
  std::vector<double> seen;
  o.progress = [&](double f) { seen.push_back(f); };
  SimulateRunUp(DefaultFullModel(), DefaultUnbalance(), ConventionalController(Table()), o);
  ASSERT_GE(seen.size(), 50u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
}

TEST(Simulation, InvalidOptionsAndMismatchedControllersThrow) {
  const ObserverController c = GainScheduledController(Table());
  const Unbalance u = DefaultUnbalance();
  auto run = [&](RunUpOptions o) { SimulateRunUp(DefaultFullModel(), u, c, o); };
  RunUpOptions o;
  o.acceleration = -1.0;
  EXPECT_THROW(run(o), std::invalid_argument);
  o = RunUpOptions{};
  o.p0 = 500.0;
  o.p1 = 400.0;
  EXPECT_THROW(run(o), std::invalid_argument);
  o = RunUpOptions{};
  o.acceleration = 0.0;  // constant speed needs a duration
  EXPECT_THROW(run(o), std::invalid_argument);
  o = RunUpOptions{};
  o.initial_state = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(run(o), std::invalid_argument);
  o = RunUpOptions{};
  o.monitor_output = 4;
  EXPECT_THROW(run(o), std::invalid_argument);
  try {
    o = RunUpOptions{};
    o.acceleration = -2.0;
    run(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("acceleration"), std::string::npos) << e.what();
  }

  ObserverController bad = c;
  bad.K.back() = Eigen::MatrixXd::Zero(3, c.design.states());
  EXPECT_THROW(SimulateRunUp(DefaultFullModel(), u, bad, RunUpOptions{}), std::invalid_argument);
  // A design plant with a different number of sensors (another rotor).
  ObserverController other = c;
  other.design.C = Eigen::MatrixXd::Zero(6, c.design.states());
  for (auto& l : other.L) l = Eigen::MatrixXd::Zero(c.design.states(), 6);
  try {
    SimulateRunUp(DefaultFullModel(), u, other, RunUpOptions{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors"), std::string::npos) << e.what();
  }
  GainTable no_lq = Table();
  no_lq.lq.K.resize(0, 0);
  EXPECT_THROW(ConventionalController(no_lq), std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::synthesis
