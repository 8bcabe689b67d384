// Plane reductions and the LPV plant (docs/model.md) on the MBC500 stand-in (docs/rotors.md).
#include "gyrosyn/model/reduction.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/model/bode.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::model {
namespace {

using Eigen::MatrixXd;

const RotorModel& Rotor() {
  static const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  return rotor;
}

const LpvPlant& Full() {
  static const LpvPlant full = FullModel(Rotor());
  return full;
}

// docs/rotors.md: open-loop unstable poles at p = 0, s⁻¹, descending.
constexpr double kUnstablePoles[] = {440.156, 378.013, 249.544, 211.366};

// Largest distance of eigenvalues of `a` to their nearest (unused) eigenvalue of `b`, relative
// to |λ|. Greedy matching, so a double eigenvalue cannot absorb two distinct ones.
double EigenvalueMismatch(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  EXPECT_EQ(a.size(), b.size());
  std::vector<bool> used(b.size(), false);
  double worst = 0.0;
  for (int i = 0; i < a.size(); ++i) {
    int best = -1;
    double dist = 0.0;
    for (int j = 0; j < b.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(a(i) - b(j));
      if (best < 0 || d < dist) best = j, dist = d;
    }
    if (best < 0) return 1e300;
    used[best] = true;
    worst = std::max(worst, dist / std::max(1.0, std::abs(a(i))));
  }
  return worst;
}

std::complex<double> Response(const MatrixXd& A, const MatrixXd& b, const MatrixXd& c,
                              double omega) {
  Eigen::MatrixXcd m = -A.cast<std::complex<double>>();
  m.diagonal().array() += std::complex<double>(0.0, omega);
  return (c.cast<std::complex<double>>() * m.partialPivLu().solve(b.cast<std::complex<double>>()))(
      0, 0);
}

TEST(ReductionMethodTest, ParseAndToStringRoundTrip) {
  for (auto m : {ReductionMethod::kModal, ReductionMethod::kBalanced, ReductionMethod::kCoprime})
    EXPECT_EQ(ParseReductionMethod(ToString(m)), m);
  EXPECT_THROW(ParseReductionMethod("svd"), std::invalid_argument);
  try {
    ParseReductionMethod("Modal");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("modal, balanced, coprime"), std::string::npos);
  }
}

TEST(ModalPlaneTest, MassNormalisedModesOfTheAmbStiffness) {
  const RotorModel& rotor = Rotor();
  const int dofs = rotor.dofs_per_plane;
  for (int plane : {0, 1}) {
    const PlaneModel p = ModalPlane(rotor, plane, dofs);
    const MatrixXd phi = p.Cz.rightCols(dofs);  // Cz = [0, Φ]
    const MatrixXd M(rotor.M), K(plane == 0 ? rotor.Kh : rotor.Kv);
    EXPECT_LT((phi.transpose() * M * phi - MatrixXd::Identity(dofs, dofs)).norm(), 1e-12);
    const MatrixXd omega = phi.transpose() * K * phi;
    EXPECT_LT((omega - MatrixXd(p.omega2.asDiagonal())).norm(),
              1e-9 * p.omega2.cwiseAbs().maxCoeff());
    for (int i = 1; i < dofs; ++i) EXPECT_LT(p.omega2(i - 1), p.omega2(i));
    // The two rigid-body modes are made unstable by the AMB negative stiffness.
    EXPECT_LT(p.omega2(1), 0.0);
    EXPECT_GT(p.omega2(2), 0.0);
    // Deterministic sign: the first component of largest magnitude is positive.
    for (int j = 0; j < dofs; ++j) {
      int imax = 0;
      phi.col(j).cwiseAbs().maxCoeff(&imax);
      for (int i = 0; i < dofs; ++i) {
        if (std::abs(phi(i, j)) >= (1.0 - 1e-6) * std::abs(phi(imax, j))) {
          EXPECT_GT(phi(i, j), 0.0) << "mode " << j;
          break;
        }
      }
    }
    // Plane structure: Bu = [0; Φᵀ F], Cy = [Cq Φ, 0], Cyv = [0, Cq Φ].
    EXPECT_LT((p.Bu.bottomRows(dofs) - phi.transpose() * rotor.F).norm(), 1e-12 * rotor.F.norm());
    EXPECT_EQ(p.Bu.topRows(dofs).norm(), 0.0);
    EXPECT_LT((p.Cy.leftCols(dofs) - rotor.Cq * phi).norm(), 1e-14);
    EXPECT_LT((p.Cyv.rightCols(dofs) - rotor.Cq * phi).norm(), 1e-14);
  }
  // Unstable rigid-body poles of each plane (docs/rotors.md): horizontal 378/211, vertical 440/249
  // (kx_v > kx_h). ω² alone is undamped; the plane poles include the projected damping.
  const Eigen::VectorXcd h = Eigenvalues(ModalPlane(rotor, 0, 3).A);
  const Eigen::VectorXcd v = Eigenvalues(ModalPlane(rotor, 1, 3).A);
  EXPECT_NEAR(h(0).real(), kUnstablePoles[1], 1e-3);
  EXPECT_NEAR(h(1).real(), kUnstablePoles[3], 1e-3);
  EXPECT_NEAR(v(0).real(), kUnstablePoles[0], 1e-3);
  EXPECT_NEAR(v(1).real(), kUnstablePoles[2], 1e-3);
  EXPECT_LT(h(2).real(), 0.0);
  EXPECT_LT(v(2).real(), 0.0);
}

TEST(ModalReductionTest, AllModesIsASimilarityTransformOfTheFullModel) {
  const RotorModel& rotor = Rotor();
  const LpvPlant& full = Full();
  const int r = rotor.dofs_per_plane;
  const LpvPlant red = ReduceRotor(rotor, ReductionMethod::kModal, r);
  ASSERT_EQ(red.states(), full.states());
  for (double p : {0.0, 628.0, 1571.0}) {
    EXPECT_LT(EigenvalueMismatch(Eigenvalues(red.A(p)), Eigenvalues(full.A(p))), 1e-8) << p;
    // Transfer functions of every channel: currents and unbalance → displacements, velocities.
    for (double w : {30.0, 700.0, 1042.0, 3000.0}) {
      for (int i = 0; i < full.inputs(); ++i) {
        for (int o = 0; o < full.outputs(); ++o) {
          const auto hf = Response(full.A(p), full.B.col(i), full.C.row(o), w);
          const auto hr = Response(red.A(p), red.B.col(i), red.C.row(o), w);
          EXPECT_LT(std::abs(hf - hr), 1e-8 * std::abs(hf) + 1e-18) << p << " " << w;
          const auto vf = Response(full.A(p), full.B.col(i), full.Cv.row(o), w);
          const auto vr = Response(red.A(p), red.B.col(i), red.Cv.row(o), w);
          EXPECT_LT(std::abs(vf - vr), 1e-8 * std::abs(vf) + 1e-18);
        }
      }
      for (int d = 0; d < 2; ++d) {
        const auto hf = Response(full.A(p), full.Bd.col(d), full.C.row(2 * d), w);
        const auto hr = Response(red.A(p), red.Bd.col(d), red.C.row(2 * d), w);
        EXPECT_LT(std::abs(hf - hr), 1e-8 * std::abs(hf) + 1e-18);
      }
    }
    // Markov parameters C A^k B, k = 0..3.
    MatrixXd Af = MatrixXd::Identity(full.states(), full.states());
    MatrixXd Ar = MatrixXd::Identity(red.states(), red.states());
    for (int k = 0; k < 4; ++k) {
      const MatrixXd mf = full.C * Af * full.B, mr = red.C * Ar * red.B;
      EXPECT_LT((mf - mr).norm(), 1e-8 * std::max(mf.norm(), 1e-300)) << "k = " << k;
      Af = full.A(p) * Af;
      Ar = red.A(p) * Ar;
    }
  }
}

TEST(ModalReductionTest, PlantLayoutScalingAndPositionStates) {
  const RotorModel& rotor = Rotor();
  const int r = 3;
  const LpvPlant red = ReduceRotor(rotor, ReductionMethod::kModal, r);
  EXPECT_EQ(red.method, "modal");
  EXPECT_EQ(red.modes_per_plane, r);
  EXPECT_EQ(red.states(), 4 * r);
  EXPECT_EQ(red.inputs(), 4);
  EXPECT_EQ(red.outputs(), 4);
  EXPECT_EQ(red.Cv.rows(), 4);
  EXPECT_EQ(red.Bd.cols(), 2);
  EXPECT_DOUBLE_EQ(red.pmax, 1571.0);
  EXPECT_NEAR(red.ki, 25.0, 1e-9);
  const std::vector<int> positions = {0, 1, 2, 6, 7, 8};
  EXPECT_EQ(red.position_states, positions);
  const PlaneModel h = ModalPlane(rotor, 0, r);
  for (int i = 0; i < r; ++i) {
    EXPECT_NEAR(red.state_scale(i), std::sqrt(std::abs(h.omega2(i))), 1e-9);
    EXPECT_EQ(red.state_scale(r + i), 1.0);
  }
  // A1 acts only on velocities (rows and columns of ξ̇), docs/synthesis.md.
  for (int s : positions) {
    EXPECT_EQ(red.A1.row(s).norm(), 0.0);
    EXPECT_EQ(red.A1.col(s).norm(), 0.0);
  }
  // Gyro blocks are antisymmetric between the planes: A1_vh = −A1_hvᵀ (identical planes' Φ up to
  // the AMB stiffness would make them equal; here only their signs are checked via Jp ⪰ 0).
  EXPECT_GT(red.A1.norm(), 0.0);
  EXPECT_EQ(red.A1.topLeftCorner(2 * r, 2 * r).norm(), 0.0);
  EXPECT_EQ(red.A1.bottomRightCorner(2 * r, 2 * r).norm(), 0.0);
}

TEST(ModalReductionTest, ThreeModesKeepTheUnstablePolesAtRest) {
  const LpvPlant red = ReduceRotor(Rotor(), ReductionMethod::kModal, 3);
  const Eigen::VectorXcd ev = Eigenvalues(red.A(0.0));
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(ev(i).real(), kUnstablePoles[i], 1e-3) << i;
    EXPECT_EQ(ev(i).imag(), 0.0);
  }
  EXPECT_LT(ev(4).real(), 0.0);
}

TEST(ModalReductionTest, BandErrorAtSixHundredTwentyEight) {
  // Measured 1.63e-3 (r = 3, p = 628 rad/s): the retained rigid-body and first bending modes are
  // exact; the error is the static contribution of the truncated modes. Bound with ~3x margin.
  const LpvPlant red = ReduceRotor(Rotor(), ReductionMethod::kModal, 3);
  const BodeComparison bode = CompareBode(Full(), {red}, 628.0);
  ASSERT_EQ(bode.curves.size(), 2u);
  EXPECT_LT(bode.curves[1].band_error, 5e-3);
  EXPECT_GT(bode.curves[1].band_error, 0.0);
  // Without the first bending mode (r = 2) the resonance near 1000 rad/s is missing entirely.
  const LpvPlant r2 = ReduceRotor(Rotor(), ReductionMethod::kModal, 2);
  EXPECT_GT(CompareBode(Full(), {r2}, 628.0).curves[1].band_error, 0.5);
}

class BalancedReductionTest : public ::testing::TestWithParam<ReductionMethod> {};

TEST_P(BalancedReductionTest, FullOrderReproducesTheFullModelAtEverySpeed) {
  // 2r = 4n per plane: the truncation is a similarity transform, so this checks the factored gyro
  // reconnection A1 = [[0, B̃w,h C̃z,v], [−B̃w,v C̃z,h, 0]] / pmax.
  const RotorModel& rotor = Rotor();
  const LpvPlant red = ReduceRotor(rotor, GetParam(), rotor.dofs_per_plane);
  ASSERT_EQ(red.states(), Full().states());
  EXPECT_EQ(red.method, ToString(GetParam()));
  for (double p : {0.0, 628.0, 1571.0}) {
    EXPECT_LT(EigenvalueMismatch(Eigenvalues(red.A(p)), Eigenvalues(Full().A(p))), 1e-8) << p;
    for (double w : {50.0, 1042.0}) {
      const auto hf = Response(Full().A(p), Full().B.col(1), Full().C.row(0), w);
      const auto hr = Response(red.A(p), red.B.col(1), red.C.row(0), w);
      EXPECT_LT(std::abs(hf - hr), 1e-7 * std::abs(hf)) << p << " " << w;
      const auto vf = Response(Full().A(p), Full().Bd.col(0), Full().Cv.row(0), w);
      const auto vr = Response(red.A(p), red.Bd.col(0), red.Cv.row(0), w);
      EXPECT_LT(std::abs(vf - vr), 1e-7 * std::abs(vf)) << p << " " << w;
    }
  }
}

TEST_P(BalancedReductionTest, ThreeModesKeepUnstablePolesAndMatchTheBode) {
  const LpvPlant red = ReduceRotor(Rotor(), GetParam(), 3);
  ASSERT_EQ(red.states(), 12);
  EXPECT_TRUE(red.position_states.empty());
  EXPECT_EQ(red.state_scale.size(), 12);
  const Eigen::VectorXcd ev = Eigenvalues(red.A(0.0));
  // balanced (AB09MD) keeps the unstable part whole: exact to rounding. coprime (AB09FD) only
  // approximates it: measured |Δλ| ≤ 0.023 s⁻¹ (5e-5 relative); bound 1e-3 relative.
  const double tol = GetParam() == ReductionMethod::kBalanced ? 1e-3 : 1e-3 * kUnstablePoles[0];
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(ev(i).real(), kUnstablePoles[i], tol) << i;
  EXPECT_LT(ev(4).real(), 0.0);
  // Band errors at p = 628 rad/s, measured 6.9e-3 (balanced) and 7.4e-3 (coprime) vs 1.6e-3 for
  // modal: the balanced truncation does not match the static gain of the truncated modes.
  const LpvPlant modal = ReduceRotor(Rotor(), ReductionMethod::kModal, 3);
  const BodeComparison bode = CompareBode(Full(), {red, modal}, 628.0);
  EXPECT_LT(bode.curves[1].band_error, 2e-2);
  EXPECT_LT(bode.curves[1].band_error, 10.0 * bode.curves[2].band_error);
}

INSTANTIATE_TEST_SUITE_P(Methods, BalancedReductionTest,
                         ::testing::Values(ReductionMethod::kBalanced, ReductionMethod::kCoprime),
                         [](const auto& info) { return ToString(info.param); });

TEST(ConventionalReductionTest, KeepsUnstablePolesAndApproximatesAtFixedSpeed) {
  const double p = 628.0;
  const LpvPlant conv = ReduceConventional(Rotor(), p, 12);
  EXPECT_EQ(conv.method, "conventional");
  ASSERT_EQ(conv.states(), 12);
  EXPECT_EQ(conv.A1.norm(), 0.0);
  EXPECT_EQ(conv.inputs(), 4);
  EXPECT_EQ(conv.outputs(), 4);
  const Eigen::VectorXcd ev = Eigenvalues(conv.A0), evf = Eigenvalues(Full().A(p));
  for (int i = 0; i < 4; ++i) {
    ASSERT_GT(evf(i).real(), 0.0);
    EXPECT_LT(std::abs(ev(i) - evf(i)), 1e-8 * std::abs(evf(i))) << i;
  }
  EXPECT_LT(ev(4).real(), 0.0);
  // Measured band errors at 628 rad/s: 5.4e-2 with 12 states (it must drop part of the split
  // first bending mode), 7.5e-4 with 16.
  EXPECT_LT(CompareBode(Full(), {conv}, p).curves[1].band_error, 0.1);
  const LpvPlant conv16 = ReduceConventional(Rotor(), p, 16);
  EXPECT_LT(CompareBode(Full(), {conv16}, p).curves[1].band_error, 3e-3);
  // Full order: exact, including the projected unbalance input and velocity output.
  const LpvPlant conv24 = ReduceConventional(Rotor(), p, 24);
  for (double w : {100.0, 1042.0}) {
    const auto hf = Response(Full().A(p), Full().Bd.col(0), Full().Cv.row(0), w);
    const auto hr = Response(conv24.A0, conv24.Bd.col(0), conv24.Cv.row(0), w);
    EXPECT_LT(std::abs(hf - hr), 1e-7 * std::abs(hf)) << w;
  }
}

TEST(ReductionInputTest, BadArgumentsAreRejected) {
  const RotorModel& rotor = Rotor();
  for (int r : {0, -1, rotor.dofs_per_plane + 1}) {
    for (auto m :
         {ReductionMethod::kModal, ReductionMethod::kBalanced, ReductionMethod::kCoprime}) {
      try {
        ReduceRotor(rotor, m, r);
        FAIL() << "expected std::invalid_argument for r = " << r;
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("modes_per_plane"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_THROW(ModalPlane(rotor, 2, 3), std::invalid_argument);
  EXPECT_THROW(ReduceConventional(rotor, -1.0, 12), std::invalid_argument);
  EXPECT_THROW(ReduceConventional(rotor, std::nan(""), 12), std::invalid_argument);
  EXPECT_THROW(ReduceConventional(rotor, 628.0, 3), std::invalid_argument);  // < 4 unstable
  EXPECT_THROW(ReduceConventional(rotor, 628.0, 25), std::invalid_argument);
}

TEST(ReductionInputTest, ReproducibleResults) {
  const LpvPlant a = ReduceRotor(Rotor(), ReductionMethod::kModal, 3);
  const LpvPlant b = ReduceRotor(Rotor(), ReductionMethod::kModal, 3);
  EXPECT_EQ((a.A0 - b.A0).norm(), 0.0);
  EXPECT_EQ((a.B - b.B).norm(), 0.0);
  const LpvPlant c = ReduceRotor(Rotor(), ReductionMethod::kBalanced, 3);
  const LpvPlant d = ReduceRotor(Rotor(), ReductionMethod::kBalanced, 3);
  EXPECT_EQ((c.A1 - d.A1).norm(), 0.0);
}

TEST(BodeTest, GridAndBandError) {
  const std::vector<double> w = LogFrequencyGrid(10.0, 1e4, 4);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w.front(), 10.0);
  EXPECT_EQ(w.back(), 1e4);
  EXPECT_NEAR(w[1], 100.0, 1e-9);
  EXPECT_THROW(LogFrequencyGrid(0.0, 10.0, 5), std::invalid_argument);
  EXPECT_THROW(LogFrequencyGrid(10.0, 1.0, 5), std::invalid_argument);
  const std::vector<std::complex<double>> h = {{1.0, 0.0}, {0.0, 4.0}, {-2.0, 0.0}};
  const std::vector<std::complex<double>> hr = {{1.0, 0.0}, {0.0, 3.0}, {-2.0, 0.5}};
  EXPECT_DOUBLE_EQ(BandError(h, h), 0.0);
  EXPECT_DOUBLE_EQ(BandError(h, hr), 0.25);
  // The full model against itself, and the plotted grid.
  const BodeComparison bode = CompareBode(Full(), {Full()}, 628.0);
  EXPECT_EQ(bode.omega.size(), 500u);
  EXPECT_EQ(bode.curves[0].name, "full");
  EXPECT_EQ(bode.curves[1].band_error, 0.0);
  EXPECT_THROW(CompareBode(Full(), {}, -5.0), std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::model
