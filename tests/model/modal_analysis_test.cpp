// Modal analysis of the uncontrolled rotor: whirl measurement (node of largest orbit, slopes when
// there is no displacement), mode orbits, Campbell/modes-at-speed consistency, critical speeds
// (closed form for the Jeffcott rotor, orders 1 and 2, backward crossings excluded), the
// undamped critical-speed map (closed form for a disk on a massless shaft on springs), the sparse
// Arnoldi path against the dense one, and option validation.
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/campbell.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {
namespace {

using cd = std::complex<double>;
const cd kJ(0.0, 1.0);
constexpr double kE = 2.1e11;

TEST(WhirlTest, MeasuredAtTheNodeOfLargestOrbit) {
  // Two nodes: node 1 small and whirling h → v, node 2 large and whirling v → h.
  Eigen::VectorXcd h(4), v(4);
  h << 0.1, 0.0, 1.0, 0.0;
  v << -0.1 * kJ, 0.0, 1.0 * kJ, 0.0;
  const WhirlMeasure m = MeasureWhirl(h, v);
  EXPECT_EQ(m.node, 1);
  EXPECT_FALSE(m.from_slopes);
  EXPECT_NEAR(m.whirl_hv, -1.0, 1e-15);
  EXPECT_EQ(ClassifyWhirl(m.whirl_hv), Whirl::kForward);  // v → h is the spin sense
  EXPECT_EQ(ClassifyWhirl(-m.whirl_hv), Whirl::kBackward);
  EXPECT_EQ(ClassifyWhirl(+1.0, 0.05, +1), Whirl::kForward);
  // Elliptical orbit, axes 1 and 0.5: whirl_hv = −2·0.5/(1 + 0.25) = −0.8.
  h << 0.0, 0.0, 1.0, 0.0;
  v << 0.0, 0.0, 0.5 * kJ, 0.0;
  EXPECT_NEAR(MeasureWhirl(h, v).whirl_hv, -0.8, 1e-15);
  // A straight line (h and v in phase) is planar.
  v << 0.0, 0.0, 0.7, 0.0;
  EXPECT_NEAR(MeasureWhirl(h, v).whirl_hv, 0.0, 1e-15);
  EXPECT_EQ(ClassifyWhirl(0.0), Whirl::kPlanar);
  EXPECT_EQ(ClassifyWhirl(0.04), Whirl::kPlanar);
  // No displacement at all (pure tilt): the slopes decide.
  h << 0.0, 1.0, 0.0, 0.2;
  v << 0.0, -kJ, 0.0, -0.2 * kJ;
  const WhirlMeasure tilt = MeasureWhirl(h, v);
  EXPECT_TRUE(tilt.from_slopes);
  EXPECT_EQ(tilt.node, 0);
  EXPECT_NEAR(tilt.whirl_hv, 1.0, 1e-15);
}

RotorMode ModeFrom(const Eigen::VectorXcd& h, const Eigen::VectorXcd& v) {
  RotorMode m;
  m.shape_h = h;
  m.shape_v = v;
  m.orbit = MeasureWhirl(h, v);
  return m;
}

TEST(WhirlTest, OrbitsAndTheirSigns) {
  // Three nodes: circular orbit of radius 1, an antiphase ellipse (2 × 1), nothing.
  Eigen::VectorXcd h(6), v(6);
  h << 1.0, 0.0, -2.0, 0.0, 0.0, 0.0;
  v << kJ, 0.0, -kJ, 0.0, 0.0, 0.0;
  const std::vector<NodeOrbit> o = ModeOrbits(ModeFrom(h, v));
  ASSERT_EQ(o.size(), 3u);
  EXPECT_NEAR(o[0].major, 1.0, 1e-15);
  EXPECT_NEAR(o[0].minor, 1.0, 1e-15);
  EXPECT_NEAR(o[1].major, 2.0, 1e-15);
  EXPECT_NEAR(o[1].minor, 1.0, 1e-15);
  EXPECT_GT(o[1].signed_major, 0.0);  // node 2 has the largest orbit: the reference
  EXPECT_LT(o[0].signed_major, 0.0);  // node 1 in antiphase to it
  EXPECT_EQ(o[2].major, 0.0);
}

// A disk on a massless shaft between two springs (see rotordynamics_validation_test.cpp).
std::string DiskOnSprings(double L, double d, double m, double Ip, double Id, double k,
                          double k_v = 0.0) {
  char text[2048];
  std::snprintf(text, sizeof text, R"(
name = "disk-on-springs"
[material]
youngs_modulus = 2.1e11
density = 7800.0
[shaft]
diameter = %.17g
[[element]]
length = %.17g
radius = 1e-3
mass = 1e-7
[[element]]
length = %.17g
radius = 1e-3
mass = 1e-7
[[element]]
length = %.17g
radius = 1e-3
mass = 1e-7
[[disk]]
node = 2
mass = %.17g
polar_inertia = %.17g
diametral_inertia = %.17g
[[support]]
node = 1
k_h = %.17g
k_v = %.17g
[[support]]
node = 3
k_h = %.17g
k_v = %.17g
[damping]
modal_ratio = 0.0
[speed]
max = 3000.0
)",
                d, L / 2, L / 2, L / 2, m, Ip, Id, k, k_v > 0 ? k_v : k, k, k_v > 0 ? k_v : k);
  return text;
}

struct Jeffcott {
  double L = 0.8, d = 0.03, m = 20.0, Ip = 0.05, Id = 0.15, ks = 1e9;
  double EI() const { return kE * M_PI * std::pow(d, 4) / 64.0; }
  double kt() const { return 1.0 / (std::pow(L, 3) / (48 * EI()) + 1.0 / (2 * ks)); }
  double kth() const { return 1.0 / (L / (12 * EI()) + 2.0 / (ks * L * L)); }
  RotorModel Rotor() const {
    return AssembleRotor(ParseRotorSpec(DiskOnSprings(L, d, m, Ip, Id, ks), "jeffcott.toml"));
  }
};

// Forward synchronous whirl of the Jeffcott rotor: translation at p = √(k_t/m) (no gyroscopic
// effect), the conical mode at K − ω²Id + pωIp = 0 with ω = k·p:
//   order 1: p = √(kθ/(Id − Ip)) (exists for Id > Ip);  order 2: p = √(kθ/(4Id − 2Ip)).
// The backward conical branch crosses ω = p at √(kθ/(Id + Ip)): not a critical speed.
TEST(CriticalSpeedTest, JeffcottRotorClosedForm) {
  const Jeffcott j;
  const RotorModel rotor = j.Rotor();
  const double p_t = std::sqrt(j.kt() / j.m);
  const double p_c1 = std::sqrt(j.kth() / (j.Id - j.Ip));
  const double p_c2 = std::sqrt(j.kth() / (4 * j.Id - 2 * j.Ip));
  ASSERT_LT(p_c1, 3000.0);
  CriticalSpeedOptions options;
  options.orders = {1, 2};
  options.speeds = 31;
  const std::vector<CriticalSpeed> found = ComputeCriticalSpeeds(rotor, options);
  std::vector<double> expected1{p_t, p_c1}, expected2{p_t / 2, p_c2};
  std::sort(expected1.begin(), expected1.end());
  std::sort(expected2.begin(), expected2.end());
  std::vector<CriticalSpeed> order1, order2;
  for (const CriticalSpeed& c : found) (c.order == 1 ? order1 : order2).push_back(c);
  ASSERT_EQ(order1.size(), 2u);
  ASSERT_EQ(order2.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(order1[i].speed / expected1[i], 1.0, 1e-7) << i;
    EXPECT_NEAR(order2[i].speed / expected2[i], 1.0, 1e-7) << i;
    EXPECT_NEAR(order1[i].frequency, order1[i].speed, 1e-9 * order1[i].speed);
    EXPECT_NEAR(order2[i].frequency, 2 * order2[i].speed, 1e-9 * order2[i].speed);
  }
  // The conical crossing is a forward whirl.
  const CriticalSpeed& conical =
      std::abs(order1[0].speed - p_c1) < std::abs(order1[1].speed - p_c1) ? order1[0] : order1[1];
  EXPECT_EQ(conical.whirl, Whirl::kForward);
  EXPECT_NEAR(conical.whirl_hv, -1.0, 1e-6);
  for (const CriticalSpeed& c : found) {
    EXPECT_GT(std::abs(c.speed / std::sqrt(j.kth() / (j.Id + j.Ip)) - 1.0), 1e-3)
        << "backward crossing listed";
  }
  // Only up to max_speed.
  options.orders = {1};
  options.max_speed = 0.5 * std::min(p_t, p_c1);
  EXPECT_TRUE(ComputeCriticalSpeeds(rotor, options).empty());
}

// A thin disk (Ip > Id) has no forward conical critical speed: the forward branch rises faster
// than ω = p.
TEST(CriticalSpeedTest, ThinDiskHasNoForwardConicalCriticalSpeed) {
  Jeffcott j;
  j.Ip = 0.3;
  j.Id = 0.16;
  const std::vector<CriticalSpeed> found = ComputeCriticalSpeeds(j.Rotor());
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].speed / std::sqrt(j.kt() / j.m), 1.0, 1e-7);
}

// Anisotropic supports split the translational mode into two planar modes, both driven by an
// unbalance: two critical speeds.
TEST(CriticalSpeedTest, AnisotropicSupportsGiveTwoTranslationalCriticalSpeeds) {
  const double L = 0.8, d = 0.03, m = 20.0;
  const double kh = 2e5, kv = 5e5;
  const RotorModel rotor =
      AssembleRotor(ParseRotorSpec(DiskOnSprings(L, d, m, 0.01, 0.3, kh, kv), "aniso.toml"));
  const double EI = kE * M_PI * std::pow(d, 4) / 64.0;
  auto kt = [&](double k) { return 1.0 / (std::pow(L, 3) / (48 * EI) + 1.0 / (2 * k)); };
  const std::vector<CriticalSpeed> found = ComputeCriticalSpeeds(rotor);
  std::vector<double> translation;
  for (const CriticalSpeed& c : found) {
    if (c.speed < 300.0) translation.push_back(c.speed);
  }
  ASSERT_EQ(translation.size(), 2u);
  EXPECT_NEAR(translation[0] / std::sqrt(kt(kh) / m), 1.0, 1e-6);
  EXPECT_NEAR(translation[1] / std::sqrt(kt(kv) / m), 1.0, 1e-6);
}

TEST(CriticalSpeedMapTest, DiskOnAMasslessShaftClosedForm) {
  const Jeffcott j;
  const RotorModel rotor = j.Rotor();
  CriticalSpeedMapOptions options;
  options.k_min = 1e4;
  options.k_max = 1e10;
  options.points = 13;
  options.count = 2;
  const CriticalSpeedMap map = ComputeCriticalSpeedMap(rotor, options);
  EXPECT_EQ(map.nodes, (std::vector<int>{1, 3}));
  EXPECT_EQ(map.actual_stiffness, j.ks);
  ASSERT_EQ(map.stiffness.size(), 13u);
  EXPECT_NEAR(map.stiffness.front(), 1e4, 1e-6);
  EXPECT_NEAR(map.stiffness.back(), 1e10, 1e-2);
  for (size_t i = 0; i < map.stiffness.size(); ++i) {
    const double k = map.stiffness[i];
    const double kt = 1.0 / (std::pow(j.L, 3) / (48 * j.EI()) + 1.0 / (2 * k));
    const double kth = 1.0 / (j.L / (12 * j.EI()) + 2.0 / (k * j.L * j.L));
    std::vector<double> expected{std::sqrt(kt / j.m), std::sqrt(kth / (j.Id - j.Ip))};
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(map.speeds[i].size(), 2u) << k;
    for (int n = 0; n < 2; ++n) {
      // The 1e-7 kg end elements add modes far above these; the two lowest match to 1e-6.
      EXPECT_NEAR(map.speeds[i][n] / expected[n], 1.0, 1e-6) << "k = " << k << " n = " << n;
    }
  }
  // On a rotor with AMBs the springs replace the AMBs; a single node is refused.
  const RotorModel amb = AssembleRotor(DefaultRotorSpec());
  EXPECT_EQ(ComputeCriticalSpeedMap(amb).nodes, (std::vector<int>{1, 3}));
  EXPECT_EQ(ComputeCriticalSpeedMap(amb).actual_stiffness, 0.0);
  RotorSpec one = DefaultRotorSpec();
  one.bearing_elements = {2};
  EXPECT_THROW(ComputeCriticalSpeedMap(AssembleRotor(one)), std::invalid_argument);
  CriticalSpeedMapOptions bad;
  bad.k_min = 10.0;
  EXPECT_THROW(ComputeCriticalSpeedMap(amb, bad), std::invalid_argument);
  bad.k_max = 5.0;
  EXPECT_THROW(ComputeCriticalSpeedMap(amb, bad), std::invalid_argument);
}

// The Campbell CSV labels and modes_at_speed agree mode by mode.
TEST(ModesAtSpeedTest, CampbellAndModesAtSpeedLabelAlike) {
  const Jeffcott j;
  const RotorModel rotor = j.Rotor();
  CampbellOptions co;
  co.speeds = 3;
  co.max_frequency = 3000.0;
  const CampbellDiagram diagram = ComputeCampbell(rotor, co);
  for (size_t k = 0; k < diagram.speeds.size(); ++k) {
    ModesAtSpeedOptions mo;
    mo.max_frequency = 3000.0;
    const std::vector<RotorMode> modes = ModesAtSpeed(rotor, diagram.speeds[k], mo);
    int compared = 0;
    for (const CampbellMode& c : diagram.modes[k]) {
      if (c.frequency < 1.0 || c.kind == WhirlKind::kRigid) continue;
      for (const RotorMode& m : modes) {
        if (std::abs(m.damped_frequency - c.frequency) > 1e-7 * c.frequency) continue;
        ++compared;
        const Whirl w = c.kind == WhirlKind::kForward    ? Whirl::kForward
                        : c.kind == WhirlKind::kBackward ? Whirl::kBackward
                                                         : Whirl::kPlanar;
        // The translational pair is a double frequency: any member's label is valid, so only
        // distinct frequencies are compared.
        int same = 0;
        for (const RotorMode& o : modes)
          same += std::abs(o.damped_frequency - c.frequency) <= 1e-7 * c.frequency ? 1 : 0;
        if (same == 1) EXPECT_EQ(m.whirl, w) << diagram.speeds[k] << " " << c.frequency;
        EXPECT_NEAR(m.orbit.whirl_hv, c.whirl_hv, same == 1 ? 1e-6 : 2.0);
      }
    }
    EXPECT_GE(compared, 4) << diagram.speeds[k];
  }
  // At p = 0 the planes decouple: every mode is planar, one per plane for a double frequency.
  for (const RotorMode& m : ModesAtSpeed(rotor, 0.0)) {
    EXPECT_EQ(m.whirl, Whirl::kPlanar) << m.frequency;
    EXPECT_TRUE(m.shape_h.cwiseAbs().maxCoeff() == 0.0 || m.shape_v.cwiseAbs().maxCoeff() == 0.0);
  }
  for (const CampbellMode& c : diagram.modes[0]) {
    if (c.frequency > 1.0) EXPECT_EQ(c.kind, WhirlKind::kPlanar);
  }
}

RotorSpec SupportedShaft(int elements, double zeta) {
  RotorSpec spec;
  spec.source = "supported-shaft";
  spec.youngs_modulus = kE;
  spec.shear_modulus = 8.1e10;
  spec.density = 7800.0;
  spec.shaft_segments.push_back({1.2, 0.05, elements, "timoshenko"});
  const int n = elements + 1;
  spec.disks.push_back(DiskFromGeometry(1 + (n - 1) / 3, 0.05, 0.05, 0.3, 7800.0));
  SupportSpec s;
  s.k_h = 2e6, s.k_v = 3e6, s.c_h = 300.0, s.c_v = 300.0;
  s.node = 1;
  spec.supports.push_back(s);
  s.node = n, s.k_hv = -1e5, s.k_vh = 1e5;
  spec.supports.push_back(s);
  spec.modal_damping = zeta;
  spec.max_speed = 1000.0;
  return spec;
}

// The Arnoldi path (sparse LU + Woodbury for the modal damping) and the dense path give the same
// modes of the same rotor.
TEST(ModesAtSpeedTest, ArnoldiAndDenseSolversAgree) {
  const RotorModel rotor = AssembleRotor(SupportedShaft(30, 0.01));
  ModesAtSpeedOptions dense, arnoldi;
  dense.count = arnoldi.count = 10;
  dense.solver = ModalSolver::kDense;
  arnoldi.solver = ModalSolver::kArnoldi;
  for (double p : {0.0, 800.0}) {
    const std::vector<RotorMode> a = ModesAtSpeed(rotor, p, arnoldi);
    const std::vector<RotorMode> b = ModesAtSpeed(rotor, p, dense);
    ASSERT_EQ(a.size(), 10u);
    ASSERT_EQ(b.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      EXPECT_NEAR(std::abs(a[i].eigenvalue - b[i].eigenvalue), 0.0, 1e-9 * b[i].frequency)
          << p << " " << i;
      EXPECT_EQ(a[i].whirl, b[i].whirl) << p << " " << i;
      // Same shape up to the normalisation (phase and scale are fixed the same way).
      EXPECT_LT((a[i].shape_h - b[i].shape_h).norm() + (a[i].shape_v - b[i].shape_v).norm(), 1e-6)
          << p << " " << i;
    }
  }
}

// A fine mesh (> kDenseModalNodes nodes) takes the Arnoldi path automatically and converges to
// the coarser dense solution (Timoshenko elements converge as h²; modal damping off so that
// both meshes have the same damping: the supports').
TEST(ModesAtSpeedTest, FineMeshUsesArnoldiAndConverges) {
  const RotorModel fine = AssembleRotor(SupportedShaft(300, 0.0));
  const RotorModel coarse = AssembleRotor(SupportedShaft(60, 0.0));
  ASSERT_GT(fine.nodes, kDenseModalNodes);
  ModesAtSpeedOptions options;
  options.count = 8;
  const std::vector<RotorMode> a = ModesAtSpeed(fine, 800.0, options);
  const std::vector<RotorMode> b = ModesAtSpeed(coarse, 800.0, options);
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(a[i].frequency / b[i].frequency, 1.0, 3e-4) << i;
    EXPECT_NEAR(a[i].damping_ratio, b[i].damping_ratio, 3e-4 + 1e-3 * b[i].damping_ratio) << i;
    EXPECT_EQ(a[i].whirl, b[i].whirl) << i;
    EXPECT_EQ(a[i].shape_h.size(), 2 * fine.nodes);
  }
  // Ascending |λ|, and the max_frequency form returns exactly the modes below the bound.
  for (int i = 1; i < 8; ++i) EXPECT_GE(a[i].frequency, a[i - 1].frequency);
  ModesAtSpeedOptions below;
  below.max_frequency = 0.5 * (a[5].frequency + a[6].frequency);
  const std::vector<RotorMode> c = ModesAtSpeed(fine, 800.0, below);
  ASSERT_EQ(c.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(c[i].frequency, a[i].frequency, 1e-9 * a[i].frequency);
}

TEST(ModesAtSpeedTest, FreeRotorRigidBodyZerosAreExcluded) {
  RotorSpec spec;
  spec.source = "free";
  spec.youngs_modulus = kE;
  spec.density = 7800.0;
  spec.shaft_segments.push_back({1.0, 0.05, 20, "euler-bernoulli"});
  spec.max_speed = 500.0;
  const RotorModel rotor = AssembleRotor(spec);
  for (double p : {0.0, 500.0}) {
    const std::vector<RotorMode> modes = ModesAtSpeed(rotor, p);
    ASSERT_FALSE(modes.empty());
    // The first flexible free–free frequency (no supports) is the lowest mode; at p > 0 the
    // rigid tilt's nutation (ω = p Ip/Id of the whole shaft) appears below it.
    EXPECT_GT(modes.front().frequency, 1e-3) << p;
    if (p == 0.0)
      EXPECT_NEAR(modes.front().frequency, rotor.free_free[2], 1e-6 * rotor.free_free[2]);
  }
}

TEST(ModesAtSpeedTest, RejectsBadArguments) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  EXPECT_THROW(ModesAtSpeed(rotor, -1.0), std::invalid_argument);
  EXPECT_THROW(ModesAtSpeed(rotor, std::nan("")), std::invalid_argument);
  ModesAtSpeedOptions bad;
  bad.count = 0;
  EXPECT_THROW(ModesAtSpeed(rotor, 0.0, bad), std::invalid_argument);
  CriticalSpeedOptions co;
  co.orders = {0};
  EXPECT_THROW(ComputeCriticalSpeeds(rotor, co), std::invalid_argument);
  co.orders = {1};
  co.speeds = 1;
  EXPECT_THROW(ComputeCriticalSpeeds(rotor, co), std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::model
