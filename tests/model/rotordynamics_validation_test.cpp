// Validation of the rotor model against independent references (docs/rotors.md, "Validation"):
//  (a) uniform beams, free–free and pinned–pinned, slender and stubby: the "euler-bernoulli"
//      segments against the exact Rayleigh beam (Euler–Bernoulli bending + rotary inertia, which
//      the consistent element includes), the "timoshenko" segments against the exact Timoshenko
//      beam (closed form for pinned–pinned; the exact frequency equation of the free–free beam,
//      solved here by bisection). The stubby shaft shows the shear correction.
//  (b) Jeffcott rotor: rigid disk at mid-span of a massless shaft on (stiff) supports, with and
//      without gyroscopics, forward/backward whirl against the closed form.
//  (c) rigid rotor on isotropic springs: cylindrical and conical modes and the gyroscopic
//      splitting of the conical pair against the closed form.
//  (d) mesh convergence towards (a) and towards a disk on a distributed (Rayleigh) shaft, whose
//      exact frequency equation is solved here; documented rates h² (Timoshenko) and h⁴ (cubic
//      Euler–Bernoulli with consistent mass).
//  (e) the two-disk rotor of Friswell, Penny, Garvey & Lees, "Dynamics of Rotating Machines",
//      Cambridge University Press 2010, Example 5.9.1 (p. 206; isotropic bearings) and 5.9.2
//      (p. 208; anisotropic bearings), natural frequencies at 0 and 4000 rev/min within 0.5 %.
#include <algorithm>
#include <cmath>
#include <complex>
#include <fstream>
#include <functional>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::model {
namespace {

constexpr double kE = 2.1e11, kG = 8.1e10, kRho = 7800.0;

// ---------------------------------------------------------------------------------------------
// Exact beam references.

struct Beam {
  double length, diameter;
  bool shear;  // Timoshenko (true) or Rayleigh (false: κG → ∞)
  double A() const { return M_PI * diameter * diameter / 4.0; }
  double I() const { return M_PI * std::pow(diameter, 4) / 64.0; }
  double kGA() const {
    const double nu = kE / (2.0 * kG) - 1.0;
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu) * kG * A();
  }
  double InvKGA() const { return shear ? 1.0 / kGA() : 0.0; }
};

// Roots of the characteristic equation of the beam at frequency ω,
//   EI s⁴ + ω² (ρI + ρA EI/(κGA)) s² + ρAω² (ρIω²/(κGA) − 1) = 0:  s² = a² > 0 and −b² < 0.
void CharacteristicRoots(const Beam& beam, double w, double* a, double* b) {
  const double EI = kE * beam.I(), rA = kRho * beam.A(), rI = kRho * beam.I();
  const double q2 = EI, q1 = w * w * (rI + rA * EI * beam.InvKGA());
  const double q0 = rA * w * w * (rI * w * w * beam.InvKGA() - 1.0);
  const double disc = std::sqrt(q1 * q1 - 4.0 * q2 * q0);
  *a = std::sqrt((-q1 + disc) / (2.0 * q2));
  *b = std::sqrt((q1 + disc) / (2.0 * q2));
}

// Free–free frequency determinant: w = C1 cosh ax + C2 sinh ax + C3 cos bx + C4 sin bx; rows:
// bending moment and shear force at both ends.
//  Timoshenko: θ from κGA(w'' − θ') + ρAω² w = 0 (θ = ca sinh ax for w = cosh ax, …), moment
//    EIθ', shear κGA(w' − θ).
//  Rayleigh (κG → ∞, θ = w'): moment EI w'', shear EI w''' + ρIω² w' (the natural boundary terms
//    of ∫(ρA ω² w² + ρI ω² w'² − EI w''²) dx).
double FreeFreeDeterminant(const Beam& beam, double w) {
  double a, b;
  CharacteristicRoots(beam, w, &a, &b);
  const double L = beam.length;
  const double ch = std::cosh(a * L), sh = std::sinh(a * L), c = std::cos(b * L),
               s = std::sin(b * L);
  Eigen::Matrix4d m;
  if (beam.shear) {
    const double r = kRho * beam.A() * w * w * beam.InvKGA();
    const double ca = a + r / a, cb = -b + r / b;          // θ = ca sinh(ax) for w = cosh(ax), …
    m << ca * a, 0, cb * b, 0,                             //
        0, a - ca, 0, b + cb,                              //
        ca * a * ch, ca * a * sh, cb * b * c, cb * b * s,  //
        (a - ca) * sh, (a - ca) * ch, -(b + cb) * s, (b + cb) * c;
  } else {
    const double EI = kE * beam.I(), rI = kRho * beam.I();
    const double va = EI * a * a * a + rI * w * w * a, vb = EI * b * b * b - rI * w * w * b;
    m << a * a, 0, -b * b, 0,                            //
        0, va, 0, -vb,                                   //
        a * a * ch, a * a * sh, -b * b * c, -b * b * s,  //
        va * sh, va * ch, vb * s, -vb * c;
  }
  return m.determinant();
}

// The first `count` roots of f on (lo, hi) by scanning and bisection.
std::vector<double> Roots(const std::function<double(double)>& f, double lo, double hi, int count,
                          int steps = 20000) {
  std::vector<double> roots;
  double x0 = lo, f0 = f(x0);
  for (int i = 1; i <= steps && static_cast<int>(roots.size()) < count; ++i) {
    const double x1 = lo + (hi - lo) * i / steps, f1 = f(x1);
    if ((f0 < 0.0) != (f1 < 0.0)) {
      double l = x0, h = x1, fl = f0;
      for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (l + h), fm = f(m);
        if ((fm < 0.0) == (fl < 0.0)) {
          l = m, fl = fm;
        } else {
          h = m;
        }
      }
      roots.push_back(0.5 * (l + h));
    }
    x0 = x1, f0 = f1;
  }
  return roots;
}

std::vector<double> ExactFreeFree(const Beam& beam, int count) {
  // Scan in ω up to a bound well above the count-th Euler–Bernoulli frequency.
  const double EI = kE * beam.I(), rA = kRho * beam.A();
  const double top = std::pow((count + 1.5) * M_PI / beam.length, 2) * std::sqrt(EI / rA);
  return Roots([&](double w) { return FreeFreeDeterminant(beam, w); }, 1e-6 * top, top, count);
}

// Pinned–pinned, mode n: w = sin(kx), k = nπ/L. Timoshenko:
//   ρ²I/(κG) ω⁴ − (ρA + ρIk² + EIk²ρ/(κG)) ω² + EIk⁴ = 0 (lower root); Rayleigh: ρ/(κG) → 0.
double ExactPinnedPinned(const Beam& beam, int n) {
  const double k = n * M_PI / beam.length;
  const double EI = kE * beam.I(), rA = kRho * beam.A(), rI = kRho * beam.I();
  const double c2 = rA * rI * beam.InvKGA();  // ρ²I/(κG) = ρAρI/(κGA)
  const double c1 = rA + rI * k * k + EI * k * k * rA * beam.InvKGA();
  const double c0 = EI * std::pow(k, 4);
  if (c2 == 0.0) return std::sqrt(c0 / c1);
  return std::sqrt((c1 - std::sqrt(c1 * c1 - 4.0 * c2 * c0)) / (2.0 * c2));
}

// ---------------------------------------------------------------------------------------------
// FE models.

RotorSpec ShaftSpec(const Beam& beam, int elements) {
  RotorSpec spec;
  spec.source = "validation-shaft";
  spec.youngs_modulus = kE;
  spec.shear_modulus = kG;
  spec.density = kRho;
  spec.shaft_segments.push_back(
      {beam.length, beam.diameter, elements, beam.shear ? "timoshenko" : "euler-bernoulli"});
  spec.modal_damping = 0.0;
  spec.max_speed = 1000.0;
  return spec;
}

// Lowest frequencies of (K0, M) with the displacement DOFs of `pinned` (0-based nodes) removed.
std::vector<double> ConstrainedFrequencies(const RotorModel& rotor, const std::vector<int>& pinned,
                                           int count) {
  std::vector<int> keep;
  for (int i = 0; i < rotor.dofs_per_plane; ++i) {
    bool fixed = false;
    for (int node : pinned) fixed = fixed || i == 2 * node;
    if (!fixed) keep.push_back(i);
  }
  const Eigen::MatrixXd K(rotor.K0), M(rotor.M);
  const int n = static_cast<int>(keep.size());
  Eigen::MatrixXd Kc(n, n), Mc(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Kc(i, j) = K(keep[i], keep[j]), Mc(i, j) = M(keep[i], keep[j]);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kc, Mc);
  std::vector<double> w;
  for (int i = 0; i < count; ++i) w.push_back(std::sqrt(eig.eigenvalues()[i]));
  return w;
}

std::vector<double> FreeFreeFlexible(const RotorModel& rotor, int count) {
  std::vector<double> w;
  for (int i = 2; i < 2 + count; ++i) w.push_back(rotor.free_free[i]);
  return w;
}

const Beam kSlender{1.0, 0.02, false}, kStubby{0.5, 0.1, false};

Beam WithShear(Beam b) {
  b.shear = true;
  return b;
}

// (a) Euler–Bernoulli (Rayleigh) segments, free–free and pinned–pinned, slender and stubby.
TEST(BeamValidationTest, EulerBernoulliSegmentsMatchTheExactRayleighBeam) {
  for (const Beam& beam : {kSlender, kStubby}) {
    // Cubic elements converge as h⁴ (test MeshConvergenceRates): 80 elements, measured worst
    // error 7e-7 (mode 4).
    const RotorModel rotor = AssembleRotor(ShaftSpec(beam, 80));
    const std::vector<double> ff = FreeFreeFlexible(rotor, 4), ref = ExactFreeFree(beam, 4);
    ASSERT_EQ(ref.size(), 4u);
    const std::vector<double> pp = ConstrainedFrequencies(rotor, {0, 80}, 4);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(ff[i] / ref[i], 1.0, 2e-6)
          << "free-free mode " << i + 1 << " L/d " << beam.length / beam.diameter;
      EXPECT_NEAR(pp[i] / ExactPinnedPinned(beam, i + 1), 1.0, 2e-6)
          << "pinned-pinned mode " << i + 1;
    }
  }
}

// (a) Timoshenko segments: exact Timoshenko beam; the shear correction shows on the stubby shaft.
TEST(BeamValidationTest, TimoshenkoSegmentsMatchTheExactTimoshenkoBeam) {
  for (const Beam& base : {kSlender, kStubby}) {
    const Beam beam = WithShear(base);
    // The Timoshenko element converges as h² (test MeshConvergenceRates): 160 elements.
    const RotorModel rotor = AssembleRotor(ShaftSpec(beam, 160));
    const std::vector<double> ff = FreeFreeFlexible(rotor, 3), ref = ExactFreeFree(beam, 3);
    ASSERT_EQ(ref.size(), 3u);
    const std::vector<double> pp = ConstrainedFrequencies(rotor, {0, 160}, 3);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(ff[i] / ref[i], 1.0, 2e-4) << "free-free mode " << i + 1;
      EXPECT_NEAR(pp[i] / ExactPinnedPinned(beam, i + 1), 1.0, 2e-4)
          << "pinned-pinned mode " << i + 1;
    }
  }
  // The correction itself: at L/d = 5 shear lowers the third free–free and pinned–pinned
  // frequencies by several per cent against the Rayleigh beam; at L/d = 50 by < 0.5 %.
  const double stubby = ExactFreeFree(WithShear(kStubby), 3)[2] / ExactFreeFree(kStubby, 3)[2];
  EXPECT_LT(stubby, 0.93);
  EXPECT_LT(ExactPinnedPinned(WithShear(kStubby), 3) / ExactPinnedPinned(kStubby, 3), 0.93);
  EXPECT_GT(ExactFreeFree(WithShear(kSlender), 3)[2] / ExactFreeFree(kSlender, 3)[2], 0.995);
  const RotorModel eb = AssembleRotor(ShaftSpec(kStubby, 80));
  const RotorModel ts = AssembleRotor(ShaftSpec(WithShear(kStubby), 80));
  EXPECT_LT(ts.free_free[4] / eb.free_free[4], 0.93);
}

// The shear coefficient is the solid-circle κ = 6(1+ν)/(7+6ν) with ν = E/(2G) − 1: a different
// G changes the FE frequencies exactly as the exact beam predicts.
TEST(BeamValidationTest, ShearCoefficientFollowsPoissonRatio) {
  const Beam beam = WithShear(kStubby);
  RotorSpec spec = ShaftSpec(beam, 80);
  const double reference = ExactPinnedPinned(beam, 2);
  const double w = ConstrainedFrequencies(AssembleRotor(spec), {0, 80}, 2)[1];
  EXPECT_NEAR(w / reference, 1.0, 2e-4);
  // Without shear_modulus the default is G = E / 2.6 (ν = 0.3).
  spec.shear_modulus = 0.0;
  const double w_default = ConstrainedFrequencies(AssembleRotor(spec), {0, 80}, 2)[1];
  spec.shear_modulus = kE / 2.6;
  EXPECT_NEAR(ConstrainedFrequencies(AssembleRotor(spec), {0, 80}, 2)[1], w_default, 1e-9 * w);
  EXPECT_NE(w_default, w);
}

// (d) Mesh convergence towards (a): Euler–Bernoulli cubic elements converge as h⁴ (error ratio
// 16 per halving), the Timoshenko element as h² (ratio 4; its shear strain is constant per
// element). Measured ratios at 4 → 8 → 16 elements are asserted within a band.
TEST(BeamValidationTest, MeshConvergenceRates) {
  auto error = [](const Beam& beam, int elements, int mode) {
    const RotorModel rotor = AssembleRotor(ShaftSpec(beam, elements));
    const double fe = ConstrainedFrequencies(rotor, {0, elements}, mode)[mode - 1];
    return fe / ExactPinnedPinned(beam, mode) - 1.0;
  };
  for (int mode : {1, 2}) {
    const double e4 = error(kStubby, 4, mode), e8 = error(kStubby, 8, mode),
                 e16 = error(kStubby, 16, mode);
    EXPECT_GT(e8, 0.0);  // consistent mass: from above
    EXPECT_NEAR(std::log2(e4 / e8), 4.0, 0.4) << "EB mode " << mode;
    EXPECT_NEAR(std::log2(e8 / e16), 4.0, 0.3) << "EB mode " << mode;
    const Beam t = WithShear(kStubby);
    const double t8 = error(t, 8, mode), t16 = error(t, 16, mode), t32 = error(t, 32, mode);
    EXPECT_GT(t16, 0.0);
    EXPECT_NEAR(std::log2(t8 / t16), 2.0, 0.3) << "Timoshenko mode " << mode;
    EXPECT_NEAR(std::log2(t16 / t32), 2.0, 0.2) << "Timoshenko mode " << mode;
  }
}

// ---------------------------------------------------------------------------------------------
// (b) Jeffcott rotor and (c) rigid rotor on springs, as rotor files.

// Three lumped elements of length L/2 (beams of length L/2 between their centres) with tiny
// masses, a disk at the middle node and supports at the ends.
std::string DiskOnSprings(double L, double shaft_d, double m, double Ip, double Id, double k) {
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
max = 2000.0
)",
                shaft_d, L / 2, L / 2, L / 2, m, Ip, Id, k, k, k, k);
  return text;
}

std::vector<double> Frequencies(const std::vector<RotorMode>& modes) {
  std::vector<double> w;
  for (const RotorMode& m : modes) w.push_back(m.frequency);
  return w;
}

// The mode nearest to ω (rad/s) among `modes`.
const RotorMode& Nearest(const std::vector<RotorMode>& modes, double w) {
  size_t best = 0;
  for (size_t i = 1; i < modes.size(); ++i)
    if (std::abs(modes[i].frequency - w) < std::abs(modes[best].frequency - w)) best = i;
  return modes[best];
}

TEST(JeffcottTest, DiskAtMidSpanOfAMasslessShaftWithAndWithoutGyroscopics) {
  const double L = 0.8, d = 0.03, m = 20.0, Ip = 0.10, Id = 0.06, ks = 1e9;
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(DiskOnSprings(L, d, m, Ip, Id, ks), "j"));
  const double EI = kE * M_PI * std::pow(d, 4) / 64.0;
  // Shaft (pinned–pinned, load at mid-span) in series with the supports.
  const double kt = 1.0 / (std::pow(L, 3) / (48 * EI) + 1.0 / (2 * ks));
  const double kth = 1.0 / (L / (12 * EI) + 2.0 / (ks * L * L));
  const double w_t = std::sqrt(kt / m);
  for (double p : {0.0, 500.0, 2000.0}) {
    ModesAtSpeedOptions options;
    options.count = 4;
    const std::vector<RotorMode> modes = ModesAtSpeed(rotor, p, options);
    ASSERT_EQ(modes.size(), 4u);
    const double root = std::sqrt(p * p * Ip * Ip + 4 * Id * kth);
    const double w_f = (p * Ip + root) / (2 * Id), w_b = (-p * Ip + root) / (2 * Id);
    std::vector<double> expected{w_t, w_t, w_f, w_b};
    std::sort(expected.begin(), expected.end());
    const std::vector<double> got = Frequencies(modes);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i] / expected[i], 1.0, 1e-7) << p << " " << i;
    if (p > 0.0) {
      EXPECT_EQ(Nearest(modes, w_f).whirl, Whirl::kForward) << p;
      EXPECT_EQ(Nearest(modes, w_b).whirl, Whirl::kBackward) << p;
      EXPECT_NEAR(Nearest(modes, w_f).orbit.whirl_hv, -1.0, 1e-6);
      EXPECT_NEAR(Nearest(modes, w_b).orbit.whirl_hv, 1.0, 1e-6);
    }
  }
}

TEST(RigidRotorTest, CylindricalAndConicalModesOnIsotropicSprings) {
  // Rigid shaft (d = 0.3 m over 0.4 m) on soft springs k at ±a = ±0.2 m.
  const double L = 0.4, a = L / 2, m = 30.0, Ip = 0.4, Id = 0.3, k = 2e5;
  const RotorModel rotor =
      AssembleRotor(ParseRotorSpec(DiskOnSprings(L, 0.3, m, Ip, Id, k), "rigid"));
  // Shaft compliance in series (exact for the massless beams): ≈ 1e-6 relative here.
  const double EI = kE * M_PI * std::pow(0.3, 4) / 64.0;
  const double kc = 1.0 / (1.0 / (2 * k) + std::pow(L, 3) / (48 * EI));
  const double kth = 1.0 / (2.0 / (k * L * L) + L / (12 * EI));
  EXPECT_NEAR(kth / (2 * k * a * a), 1.0, 1e-4);
  for (double p : {0.0, 300.0, 1500.0}) {
    const std::vector<RotorMode> modes = ModesAtSpeed(rotor, p, ModesAtSpeedOptions{});
    const double w_c = std::sqrt(kc / m);
    const double root = std::sqrt(p * p * Ip * Ip + 4 * Id * kth);
    const double w_f = (p * Ip + root) / (2 * Id), w_b = (-p * Ip + root) / (2 * Id);
    // Residual model error: the 1e-7 kg end elements (3e-9 of the rotor mass) and rounding.
    EXPECT_NEAR(Nearest(modes, w_c).frequency / w_c, 1.0, 1e-7) << p;
    EXPECT_NEAR(Nearest(modes, w_f).frequency / w_f, 1.0, 1e-7) << p;
    EXPECT_NEAR(Nearest(modes, w_b).frequency / w_b, 1.0, 1e-7) << p;
    if (p > 0.0) {
      // Gyroscopic splitting of the conical pair: ω_f − ω_b = p Ip / Id exactly.
      EXPECT_NEAR(Nearest(modes, w_f).frequency - Nearest(modes, w_b).frequency, p * Ip / Id,
                  1e-7 * w_f);
      EXPECT_EQ(Nearest(modes, w_f).whirl, Whirl::kForward);
      EXPECT_EQ(Nearest(modes, w_b).whirl, Whirl::kBackward);
    }
  }
  // Asymmetric springs (k and 3k) couple the modes: at p = 0 the 2×2 problem
  //   [[4k, 2ka], [2ka, 4ka²]] x = ω² diag(m, Id) x  (translation, tilt; k1 = k at −a, k2 = 3k).
  std::string text = DiskOnSprings(L, 0.3, m, Ip, Id, k);
  const std::string last = "node = 3\nk_h = " + [&] {
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", k);
    return std::string(b);
  }();
  const size_t at = text.find(last);
  ASSERT_NE(at, std::string::npos);
  char repl[256];
  std::snprintf(repl, sizeof repl, "node = 3\nk_h = %.17g", 3 * k);
  text.replace(at, last.size(), repl);
  const size_t kv = text.find("k_v", at);
  const size_t eol = text.find('\n', kv);
  std::snprintf(repl, sizeof repl, "k_v = %.17g", 3 * k);
  text.replace(kv, eol - kv, repl);
  const RotorModel asym = AssembleRotor(ParseRotorSpec(text, "asym"));
  Eigen::Matrix2d K, M;
  K << 4 * k, 2 * k * a, 2 * k * a, 4 * k * a * a;
  M << m, 0, 0, Id;
  const Eigen::Vector2d w2 =
      Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d>(K, M).eigenvalues();
  const std::vector<RotorMode> modes = ModesAtSpeed(asym, 0.0, ModesAtSpeedOptions{});
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(Nearest(modes, std::sqrt(w2[i])).frequency / std::sqrt(w2[i]), 1.0, 2e-5) << i;
  }
}

// ---------------------------------------------------------------------------------------------
// (d) towards (b): a rigid disk at mid-span of a uniform pinned–pinned Rayleigh shaft (distributed
// mass, rotary and polar inertia), forward whirl at speed p. Exact: on the half shaft
// 0 ≤ x ≤ c = L/2, w = A sin βx + B sinh αx (pinned at 0) with the characteristic equation
// EI s⁴ + ρI_f ω² s² − ρAω² = 0, ρI_f = ρI (1 − 2p/ω) (forward whirl, ρIp = 2ρI); at x = c
//   symmetric:     w'(c) = 0,  EI w'''(c) + (m/2) ω² w(c) = 0,
//   antisymmetric: w(c) = 0,   (Id − p Ip/ω)/2 · ω² w'(c) − EI w''(c) = 0.
double DiskShaftDeterminant(double w, double p, bool symmetric, double L, double d, double m,
                            double Ip, double Id) {
  const double A = M_PI * d * d / 4, I = M_PI * std::pow(d, 4) / 64, EI = kE * I;
  const double rIf = kRho * I * (1.0 - 2.0 * p / w), rA = kRho * A;
  const double q1 = rIf * w * w, q0 = -rA * w * w;
  const double disc = std::sqrt(q1 * q1 - 4 * EI * q0);
  const double alpha = std::sqrt((-q1 + disc) / (2 * EI)), beta = std::sqrt((q1 + disc) / (2 * EI));
  const double c = L / 2;
  const double sb = std::sin(beta * c), cb = std::cos(beta * c);
  const double sa = std::sinh(alpha * c) / std::cosh(alpha * c), ca = 1.0;  // B scaled by cosh
  Eigen::Matrix2d mat;
  if (symmetric) {
    mat << beta * cb, alpha * ca,  //
        EI * (-std::pow(beta, 3) * cb) + 0.5 * m * w * w * sb,
        EI * std::pow(alpha, 3) * ca + 0.5 * m * w * w * sa;
  } else {
    const double J = 0.5 * (Id - p * Ip / w);
    mat << sb, sa,  //
        J * w * w * beta * cb + EI * beta * beta * sb,
        J * w * w * alpha * ca - EI * alpha * alpha * sa;
  }
  return mat.determinant();
}

// Forward whirl frequencies of the FE model with the end displacements pinned: the roots ω > 0
// of det(K + pωJp − ω²M) = 0. K + pωJp ≻ 0, so the k-th one is the fixed point ω² = μ_k(ω) of
// the symmetric-definite problem (K + pωJp) φ = μ M φ (a contraction here; iterated to 1e-14).
std::vector<double> FeForwardWhirl(const RotorModel& rotor, double p, int count) {
  const int ends[] = {0, 2 * (rotor.nodes - 1)};
  std::vector<int> keep;
  for (int i = 0; i < rotor.dofs_per_plane; ++i)
    if (i != ends[0] && i != ends[1]) keep.push_back(i);
  const int n = static_cast<int>(keep.size());
  const Eigen::MatrixXd K(rotor.K0), M(rotor.M), J(rotor.Jp);
  Eigen::MatrixXd Kc(n, n), Mc(n, n), Jc(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      Kc(i, j) = K(keep[i], keep[j]);
      Mc(i, j) = M(keep[i], keep[j]);
      Jc(i, j) = J(keep[i], keep[j]);
    }
  std::vector<double> w;
  for (int k = 0; k < count; ++k) {
    double omega = 0.0;
    for (int it = 0; it < 200; ++it) {
      const Eigen::MatrixXd Kw = Kc + p * omega * Jc;
      const double next = std::sqrt(
          Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd>(Kw, Mc, Eigen::EigenvaluesOnly)
              .eigenvalues()[k]);
      const bool done = std::abs(next - omega) <= 1e-14 * next;
      omega = next;
      if (done) break;
    }
    w.push_back(omega);
  }
  return w;
}

TEST(DiskOnShaftConvergenceTest, ConvergesAsHToTheFourthTowardsTheExactSolution) {
  const double L = 1.0, d = 0.04, m = 8.0, Ip = 0.06, Id = 0.035;
  for (double p : {0.0, 800.0}) {
    // Exact: lowest symmetric (translational) and antisymmetric (conical) forward roots.
    auto sym = [&](double w) { return DiskShaftDeterminant(w, p, true, L, d, m, Ip, Id); };
    auto anti = [&](double w) { return DiskShaftDeterminant(w, p, false, L, d, m, Ip, Id); };
    const double w_sym = Roots(sym, 1.0, 3000.0, 1)[0];
    const double w_anti = Roots(anti, 1.0 + 2 * p, 6000.0, 1)[0];
    std::vector<double> exact{w_sym, w_anti};
    std::sort(exact.begin(), exact.end());
    std::vector<double> errors;
    for (int elements : {4, 8, 16}) {
      RotorSpec spec;
      spec.source = "disk-on-shaft";
      spec.youngs_modulus = kE;
      spec.density = kRho;
      spec.shaft_segments.push_back({L, d, elements, "euler-bernoulli"});
      spec.disks.push_back({elements / 2 + 1, m, Ip, Id});
      spec.max_speed = 1000.0;
      const std::vector<double> fe = FeForwardWhirl(AssembleRotor(spec), p, 2);
      ASSERT_EQ(fe.size(), 2u);
      double worst = 0.0;
      for (int i = 0; i < 2; ++i) worst = std::max(worst, std::abs(fe[i] / exact[i] - 1.0));
      errors.push_back(worst);
    }
    // Measured worst errors at 4 / 8 / 16 elements: 2.2e-3 / 1.4e-4 / 9.0e-6 (p = 0) and
    // 3.0e-3 / 2.0e-4 / 1.3e-5 (p = 800 rad/s).
    EXPECT_LT(errors[2], 3e-5) << p << ": " << errors[0] << " " << errors[1] << " " << errors[2];
    EXPECT_NEAR(std::log2(errors[0] / errors[1]), 4.0, 0.5) << p;
    EXPECT_NEAR(std::log2(errors[1] / errors[2]), 4.0, 0.5) << p;
  }
}

// ---------------------------------------------------------------------------------------------
// (e) Friswell et al. (2010), Examples 5.9.1 and 5.9.2: a 1.5 m steel shaft of 50 mm diameter
// (E = 211 GN/m², G = 81.2 GN/m², ρ = 7810 kg/m³) modelled with six Timoshenko elements, disks of
// 70 mm thickness and 280 mm / 350 mm diameter keyed to the shaft at 0.5 m and 1.0 m, bearings at
// the ends, no damping. Natural frequencies (rad/s) at 0 and 4000 rev/min as tabulated in the
// book; we read them through the validation page of the open-source ROSS package
// (petrobras/ross, docs/validation.ipynb and ross/tests/test_examples.py), which states that its
// values agree with the book to the book's rounding — the book itself was not available to us.
std::string FriswellRotor(double kh, double kv) {
  char text[1536];
  std::snprintf(text, sizeof text, R"(
name = "friswell-5.9"
[material]
youngs_modulus = 2.11e11
density = 7810.0
shear_modulus = 8.12e10
[[shaft_segment]]
length = 1.5
diameter = 0.05
elements = 6
theory = "timoshenko"
[[disk]]
node = 3
width = 0.07
inner_diameter = 0.05
outer_diameter = 0.28
[[disk]]
node = 5
width = 0.07
inner_diameter = 0.05
outer_diameter = 0.35
[[support]]
node = 1
k_h = %.17g
k_v = %.17g
[[support]]
node = 7
k_h = %.17g
k_v = %.17g
[damping]
modal_ratio = 0.0
[speed]
max = 418.87902047863906
)",
                kh, kv, kh, kv);
  return text;
}

void ExpectFrequencies(const RotorModel& rotor, double p, const std::vector<double>& book,
                       const char* what) {
  ModesAtSpeedOptions options;
  options.count = static_cast<int>(book.size());
  const std::vector<double> got = Frequencies(ModesAtSpeed(rotor, p, options));
  ASSERT_EQ(got.size(), book.size());
  for (size_t i = 0; i < book.size(); ++i) {
    EXPECT_NEAR(got[i] / book[i], 1.0, 5e-3) << what << " mode " << i + 1 << ": " << got[i];
    // Measured agreement is far tighter than the 0.5 % asked for: within the book's rounding.
    EXPECT_NEAR(got[i], book[i], 0.006 + 1e-5 * book[i]) << what << " mode " << i + 1;
  }
}

// The shipped compressor with every element split into `factor` (node references moved to the
// same positions, as benchmarks/industrial.py's refine_mesh does).
std::string RefinedCompressorToml(int factor) {
  std::ifstream in(std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto node = [factor](const std::string& i) {
    return std::to_string(factor * (std::stoi(i) - 1) + 1);
  };
  std::string out;
  std::istringstream lines(text);
  std::smatch m;
  const std::regex elements(R"(^elements = (\d+)(.*))"), ref(R"(^(node|element) = (\d+)(.*))"),
      list(R"(^elements = \[(\d+), (\d+)\](.*))");
  for (std::string line; std::getline(lines, line);) {
    if (std::regex_match(line, m, elements)) {
      line = "elements = " + std::to_string(factor * std::stoi(m[1].str())) + m[2].str();
    } else if (std::regex_match(line, m, ref)) {
      line = m[1].str() + " = " + node(m[2].str()) + m[3].str();
    } else if (std::regex_match(line, m, list)) {
      line = "elements = [" + node(m[1].str()) + ", " + node(m[2].str()) + "]" + m[3].str();
    }
    out += line + "\n";
  }
  return out;
}

// Modal damping on a fine mesh: the free shaft's two rigid-body modes are the two lowest, every
// other mode is damped. With 156 Timoshenko elements the highest free–free frequency exceeds
// 3.7e6 rad/s, and the old rule (rigid below 1e-3 of it) left the first bending mode, 3719 rad/s,
// undamped: the design plant's first flexible pole had Re −0.233 instead of −ζω = −11.39 s⁻¹.
TEST(MeshRefinementTest, TheFirstBendingModeKeepsItsDampingOnAFineMesh) {
  const RotorModel coarse = AssembleRotor(
      LoadRotorSpec(std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml"));
  const RotorModel fine = AssembleRotor(ParseRotorSpec(RefinedCompressorToml(4), "fine.toml"));
  ASSERT_EQ(fine.nodes, 157);
  ASSERT_EQ(fine.free_free.size(), fine.dofs_per_plane);  // every mode (dense below 200 nodes)
  EXPECT_GT(fine.free_free.maxCoeff(), 1e3 * fine.free_free[2]);  // the case the old rule broke
  EXPECT_EQ(coarse.damping_coeffs.size(), coarse.dofs_per_plane - 2);
  EXPECT_EQ(fine.damping_coeffs.size(), fine.dofs_per_plane - 2);
  EXPECT_NEAR(fine.free_free[2], coarse.free_free[2], 1e-4 * coarse.free_free[2]);
  EXPECT_NEAR(fine.damping_coeffs[0], 2.0 * 0.003 * fine.free_free[2],
              1e-9 * fine.damping_coeffs[0]);
  // The design plant's poles at p = 0 agree between the meshes: the first bending pair too.
  auto first_bending = [](const RotorModel& rotor) {
    const Eigen::VectorXcd e = Eigenvalues(ReduceRotor(rotor, ReductionMethod::kModal, 3).A(0.0));
    std::complex<double> best(0.0, 0.0);
    for (Eigen::Index i = 0; i < e.size(); ++i) {
      if (e(i).imag() > 1000.0 && (best.imag() == 0.0 || e(i).imag() < best.imag())) best = e(i);
    }
    return best;
  };
  const std::complex<double> a = first_bending(coarse), b = first_bending(fine);
  ASSERT_GT(a.imag(), 3000.0);
  // ζ = 0.003 on the free–free mode; the bearings shift it a little (−11.39 s⁻¹ at 3718 rad/s).
  EXPECT_LT(a.real(), -0.5 * 0.003 * a.imag());
  EXPECT_GT(a.real(), -2.0 * 0.003 * a.imag());
  EXPECT_NEAR(b.real(), a.real(), 1e-3 * std::abs(a.real()));
  EXPECT_NEAR(b.imag(), a.imag(), 1e-4 * a.imag());
}

TEST(FriswellExampleTest, Example591IsotropicBearings) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(FriswellRotor(1e6, 1e6), "5.9.1"));
  const double rpm4000 = 4000.0 * M_PI / 30.0;
  ExpectFrequencies(rotor, 0.0, {86.66, 86.66, 274.31, 274.31, 716.78, 716.78}, "0 rev/min");
  ExpectFrequencies(rotor, rpm4000, {85.39, 87.80, 251.78, 294.71, 600.18}, "4000 rev/min");
  // Whirl at 4000 rev/min: each pair splits into a backward (lower) and a forward (higher) mode.
  ModesAtSpeedOptions options;
  options.count = 6;
  const std::vector<RotorMode> modes = ModesAtSpeed(rotor, rpm4000, options);
  for (int pair = 0; pair < 3; ++pair) {
    EXPECT_EQ(modes[2 * pair].whirl, Whirl::kBackward) << pair;
    EXPECT_EQ(modes[2 * pair + 1].whirl, Whirl::kForward) << pair;
  }
}

TEST(FriswellExampleTest, Example592AnisotropicBearings) {
  // k_x = 1 MN/m, k_y = 0.8 MN/m: the book's x is our h, y our v.
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(FriswellRotor(1e6, 8e5), "5.9.2"));
  ExpectFrequencies(rotor, 0.0, {82.65, 86.66, 254.52, 274.31, 679.49, 716.79}, "0 rev/min");
  ExpectFrequencies(rotor, 4000.0 * M_PI / 30.0, {82.33, 86.86, 239.64, 287.25, 583.49},
                    "4000 rev/min");
}

}  // namespace
}  // namespace gyrosyn::model
