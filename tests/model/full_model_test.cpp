// Full FE state-space model (docs/model.md): oracle poles, structure of A0/A1/B/C, analytic cases.
#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {
namespace {

std::vector<std::complex<double>> Poles(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> eig(A, false);
  std::vector<std::complex<double>> p(eig.eigenvalues().data(),
                                      eig.eigenvalues().data() + eig.eigenvalues().size());
  std::sort(p.begin(), p.end(), [](auto a, auto b) { return a.real() < b.real(); });
  return p;
}

std::vector<double> UnstableRealPoles(const Eigen::MatrixXd& A) {
  std::vector<double> r;
  for (auto p : Poles(A))
    if (p.real() > 1e-6) r.push_back(p.real());
  return r;
}

TEST(FullModelTest, DefaultRotorUnstablePolesAtRest) {
  const LpvPlant plant = FullModel(AssembleRotor(DefaultRotorSpec()));
  ASSERT_EQ(plant.states(), 24);
  const std::vector<double> unstable = UnstableRealPoles(plant.A(0.0));
  const double oracle[] = {211.366, 249.544, 378.013, 440.156};
  ASSERT_EQ(unstable.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(unstable[i], oracle[i], 1e-3) << i;
  for (auto p : Poles(plant.A(0.0))) {
    if (p.real() > 1e-6) EXPECT_LT(std::abs(p.imag()), 1e-6) << "unstable poles are real at p=0";
  }
}

TEST(FullModelTest, DimensionsAndMetadata) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  const LpvPlant plant = FullModel(rotor);
  EXPECT_EQ(plant.inputs(), 4);
  EXPECT_EQ(plant.outputs(), 4);
  EXPECT_EQ(plant.Cv.rows(), 4);
  EXPECT_EQ(plant.Bd.cols(), 2);
  EXPECT_EQ(plant.method, "full");
  EXPECT_EQ(plant.modes_per_plane, 0);
  EXPECT_DOUBLE_EQ(plant.pmax, 1571.0);
  EXPECT_DOUBLE_EQ(plant.ki, 25.0);
  EXPECT_EQ(plant.state_scale, Eigen::VectorXd::Ones(24));
}

TEST(FullModelTest, BlockStructure) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  const LpvPlant plant = FullModel(rotor);
  const int N = 6, nq = 12;
  const Eigen::MatrixXd M(rotor.M);
  const Eigen::MatrixXd Minv = M.inverse();
  // Kinematic rows, A1 only in the velocity/velocity cross-plane blocks.
  EXPECT_EQ(plant.A0.topLeftCorner(nq, nq).norm(), 0.0);
  EXPECT_EQ((plant.A0.topRightCorner(nq, nq) - Eigen::MatrixXd::Identity(nq, nq)).norm(), 0.0);
  EXPECT_EQ(plant.A1.topRows(nq).norm(), 0.0);
  EXPECT_EQ(plant.A1.bottomLeftCorner(nq, nq).norm(), 0.0);
  EXPECT_EQ(plant.A1.block(nq, nq, N, N).norm(), 0.0);
  EXPECT_EQ(plant.A1.block(nq + N, nq + N, N, N).norm(), 0.0);
  // docs/model.md: horizontal receives +p Jp q̇_v, vertical −p Jp q̇_h; M·A1 is skew-symmetric.
  const Eigen::MatrixXd Jp(rotor.Jp);
  EXPECT_LT((plant.A1.block(nq, nq + N, N, N) - Minv * Jp).norm(), 1e-12);
  EXPECT_LT((plant.A1.block(nq + N, nq, N, N) + Minv * Jp).norm(), 1e-12);
  Eigen::MatrixXd Mbig = Eigen::MatrixXd::Zero(nq, nq);
  Mbig.topLeftCorner(N, N) = M;
  Mbig.bottomRightCorner(N, N) = M;
  const Eigen::MatrixXd G = Mbig * plant.A1.bottomRightCorner(nq, nq);
  EXPECT_LT((G + G.transpose()).norm(), 1e-12 * G.norm());
  EXPECT_GT(G.norm(), 0.0);
  // Stiffness and damping blocks.
  EXPECT_LT((plant.A0.block(nq, 0, N, N) + Minv * Eigen::MatrixXd(rotor.Kh)).norm(),
            1e-9 * plant.A0.norm());
  EXPECT_LT((plant.A0.block(nq + N, N, N, N) + Minv * Eigen::MatrixXd(rotor.Kv)).norm(),
            1e-9 * plant.A0.norm());
  EXPECT_EQ(plant.A0.block(nq, N, N, N).norm(), 0.0);  // no stiffness coupling between planes
  EXPECT_LT((plant.A0.block(nq, nq, N, N) + Minv * rotor.DampingDense()).norm(), 1e-9);
  // B: currents enter the velocity rows of their own plane only.
  EXPECT_EQ(plant.B.topRows(nq).norm(), 0.0);
  EXPECT_LT((plant.B.block(nq, 0, N, 2) - Minv * rotor.F).norm(), 1e-12);
  EXPECT_EQ(plant.B.block(nq, 2, N, 2).norm(), 0.0);
  EXPECT_LT((plant.B.block(nq + N, 2, N, 2) - Minv * rotor.F).norm(), 1e-12);
  // C reads displacements, Cv the same DOFs' velocities: y = [h1, h3, v1, v3].
  EXPECT_EQ(plant.C(0, 0), 1.0);
  EXPECT_EQ(plant.C(1, 4), 1.0);
  EXPECT_EQ(plant.C(2, N), 1.0);
  EXPECT_EQ(plant.C(3, N + 4), 1.0);
  EXPECT_EQ(plant.C.sum(), 4.0);
  EXPECT_EQ(plant.Cv(0, nq), 1.0);
  EXPECT_EQ(plant.Cv(3, nq + N + 4), 1.0);
  EXPECT_EQ(plant.Cv.sum(), 4.0);
  // Unbalance force at node 2: M⁻¹ e_3 in each plane's velocity rows.
  EXPECT_NEAR(plant.Bd(nq + 2, 0), Minv(2, 2), 1e-12);
  EXPECT_NEAR(plant.Bd(nq + N + 2, 1), Minv(2, 2), 1e-12);
  EXPECT_EQ(plant.Bd.topRows(nq).norm(), 0.0);
}

// One free disk (a single lumped element, one bearing): the tilt DOFs have no stiffness, so at
// speed p they show the gyroscopic nutation ω = p Jp / Jd (forward) and a zero pole; the
// translation has the AMB poles ±sqrt(kx/m).
TEST(FullModelTest, SingleDiskNutationAndAmbPoles) {
  const char text[] = R"(
[material]
youngs_modulus = 2.0e11
density = 7850.0
[[element]]
length = 0.02
radius = 0.05
[bearings]
elements = [1]
force_constant = 2.0e-6
bias_current = 2.0
nominal_gap = 0.5e-3
[damping]
modal_ratio = 0.0
[speed]
max = 1000.0
)";
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(text, "disk.toml"));
  ASSERT_EQ(rotor.nodes, 1);
  const double m = 7850.0 * M_PI * 0.05 * 0.05 * 0.02;
  const double jd = m * (3 * 0.05 * 0.05 + 0.02 * 0.02) / 12.0, jp = m * 0.05 * 0.05 / 2.0;
  const LpvPlant plant = FullModel(rotor);
  const double p = 800.0;
  std::vector<double> freqs, reals;
  for (auto s : Poles(plant.A(p))) {
    if (std::abs(s.imag()) > 1e-6) freqs.push_back(std::abs(s.imag()));
    reals.push_back(s.real());
  }
  ASSERT_EQ(freqs.size(), 2u);  // the conjugate nutation pair
  EXPECT_NEAR(freqs[0], p * jp / jd, 1e-9 * p * jp / jd);
  std::sort(reals.begin(), reals.end());
  EXPECT_NEAR(reals.back(), std::sqrt(rotor.bearings.kx_v / m), 1e-9 * reals.back());
  EXPECT_NEAR(reals.front(), -std::sqrt(rotor.bearings.kx_v / m), 1e-9 * reals.back());
}

// Two-mass rotor on two AMBs, undamped: at p = 0 the plane decouples into the symmetric
// translation m ẅ = kx w (poles ±sqrt(kx/m)), the symmetric tilt Jd θ̈ = −(2EI/a) θ, and the
// antisymmetric pair det(K' − λ diag(m, Jd)) = 0 with K' = EI/a³[[24, 12a], [12a, 6a²]] − diag(kx,
// 0).
TEST(FullModelTest, TwoMassRotorPolesMatchClosedForm) {
  const char text[] = R"(
[material]
youngs_modulus = 2.0e11
density = 8000.0
[shaft]
diameter = 0.01
[[element]]
length = 0.1
radius = 0.02
[[element]]
length = 0.1
radius = 0.02
[bearings]
elements = [1, 2]
force_constant = 2.0e-6
bias_current = 1.0
nominal_gap = 0.5e-3
[damping]
modal_ratio = 0.0
[speed]
max = 1000.0
)";
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(text, "two.toml"));
  const double m = 8000.0 * M_PI * 0.02 * 0.02 * 0.1;
  const double jd = m * (3 * 0.02 * 0.02 + 0.1 * 0.1) / 12.0;
  const double EI = 2.0e11 * M_PI * std::pow(0.01, 4) / 64.0, a = 0.1;
  const double kx = rotor.bearings.kx_h;
  // Antisymmetric: λ² roots of (k11 − λm)(k22 − λJd) − k12² = 0.
  const double k11 = 24 * EI / (a * a * a) - kx, k12 = 12 * EI / (a * a), k22 = 6 * EI / a;
  const double qa = m * jd, qb = -(k11 * jd + k22 * m), qc = k11 * k22 - k12 * k12;
  const double disc = std::sqrt(qb * qb - 4 * qa * qc);
  const double l1 = (-qb - disc) / (2 * qa), l2 = (-qb + disc) / (2 * qa);
  std::vector<double> expected_unstable = {std::sqrt(kx / m)};
  std::vector<double> expected_freq = {std::sqrt(2 * EI / (a * jd))};
  (l1 < 0 ? expected_unstable : expected_freq).push_back(std::sqrt(std::abs(l1)));
  (l2 < 0 ? expected_unstable : expected_freq).push_back(std::sqrt(std::abs(l2)));
  std::sort(expected_unstable.begin(), expected_unstable.end());
  std::sort(expected_freq.begin(), expected_freq.end());

  const LpvPlant plant = FullModel(rotor);
  std::vector<double> unstable, freq;
  const int N = rotor.dofs_per_plane;
  // Horizontal plane only: rows/cols [q_h; q̇_h].
  Eigen::MatrixXd Ah(2 * N, 2 * N);
  Ah << plant.A0.block(0, 0, N, N), plant.A0.block(0, 2 * N, N, N), plant.A0.block(2 * N, 0, N, N),
      plant.A0.block(2 * N, 2 * N, N, N);
  for (auto s : Poles(Ah)) {
    if (s.real() > 1e-6) unstable.push_back(s.real());
    if (s.imag() > 1e-6) freq.push_back(s.imag());
  }
  std::sort(unstable.begin(), unstable.end());
  std::sort(freq.begin(), freq.end());
  ASSERT_EQ(unstable.size(), expected_unstable.size());
  ASSERT_EQ(freq.size(), expected_freq.size());
  for (size_t i = 0; i < unstable.size(); ++i) {
    EXPECT_NEAR(unstable[i], expected_unstable[i], 1e-8 * expected_unstable[i]);
  }
  for (size_t i = 0; i < freq.size(); ++i) {
    EXPECT_NEAR(freq[i], expected_freq[i], 1e-8 * expected_freq[i]);
  }
}

// Gyroscopic splitting: each flexible mode pair splits into backward/forward whirl whose gap
// grows with p; at p = 0 the planes only differ by the AMB stiffness.
TEST(FullModelTest, ForwardBackwardSplitGrowsWithSpeed) {
  const LpvPlant plant = FullModel(AssembleRotor(DefaultRotorSpec()));
  auto split_near = [&](double p, double omega) {
    std::vector<double> f;
    for (auto s : Poles(plant.A(p)))
      if (s.imag() > 1.0 && std::abs(s.imag() - omega) < 0.45 * omega) f.push_back(s.imag());
    std::sort(f.begin(), f.end());
    EXPECT_GE(f.size(), 2u);
    return f.size() >= 2 ? f.back() - f.front() : 0.0;
  };
  double previous = -1.0;
  // The second flexible mode (free–free 2306 rad/s) tilts the disk: strong gyroscopic split.
  for (double p : {0.0, 400.0, 800.0, 1200.0, 1571.0}) {
    const double split = split_near(p, 2306.0);
    EXPECT_GT(split, previous) << "p = " << p;
    previous = split;
  }
  EXPECT_GT(previous, 500.0);
}

}  // namespace
}  // namespace gyrosyn::model
