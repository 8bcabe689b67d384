// Distributed-mass shaft segments: convergence to the analytic free–free Euler–Bernoulli beam,
// consistency with the lumped model, exact rigid-body mass/inertia, fine sparse meshes.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../model/src/sparse_modes.h"  // internal: dense vs sparse eigensolver paths
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {
namespace {

constexpr double kE = 2.0e11, kRho = 7800.0, kL = 1.0, kD = 0.01;
// β_n L of the free–free beam: roots of cos βL cosh βL = 1.
constexpr double kBetaL[] = {4.730040745, 7.853204624, 10.99560784, 14.13716549};

double AnalyticFreeFree(int mode) {
  const double EI = kE * M_PI * std::pow(kD, 4) / 64.0, rhoA = kRho * M_PI * kD * kD / 4.0;
  return kBetaL[mode] * kBetaL[mode] * std::sqrt(EI / (rhoA * std::pow(kL, 4)));
}

RotorSpec UniformShaft(int elements) {
  RotorSpec spec;
  spec.source = "uniform-shaft";
  spec.youngs_modulus = kE;
  spec.density = kRho;
  spec.shaft_segments.push_back({kL, kD, elements, "euler-bernoulli"});
  spec.bearing_elements = {1, elements + 1};
  spec.force_constant = 2.0e-6;
  spec.bias_current = 2.0;
  spec.nominal_gap = 0.5e-3;
  spec.modal_damping = 0.01;
  spec.max_speed = 1000.0;
  return spec;
}

double MaxRelativeError(const RotorModel& rotor) {
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    worst = std::max(worst, std::abs(rotor.free_free[i + 2] / AnalyticFreeFree(i) - 1.0));
  }
  return worst;
}

TEST(ShaftSegmentTest, UniformBeamMatchesAnalyticFreeFree) {
  const RotorModel rotor = AssembleRotor(UniformShaft(60));
  ASSERT_EQ(rotor.nodes, 61);
  EXPECT_LT(rotor.free_free[0], 1e-3 * rotor.free_free[2]);
  EXPECT_LT(rotor.free_free[1], 1e-3 * rotor.free_free[2]);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(rotor.free_free[i + 2], AnalyticFreeFree(i), 5e-3 * AnalyticFreeFree(i)) << i;
  }
}

TEST(ShaftSegmentTest, RefinementConverges) {
  double previous = 1.0;
  for (int elements : {2, 4, 8, 16}) {
    const double err = MaxRelativeError(AssembleRotor(UniformShaft(elements)));
    EXPECT_LT(err, previous) << elements << " elements";
    previous = err;
  }
  EXPECT_LT(previous, 5e-3);
}

// Rigid-body checks that hold exactly for cubic shape functions: translation sees the total
// mass, a rigid tilt (w = x, θ = 1) sees the polar moment ρ Ip L in Jp.
TEST(ShaftSegmentTest, RigidBodyMassAndPolarInertiaAreExact) {
  const RotorModel rotor = AssembleRotor(UniformShaft(7));
  const int N = rotor.dofs_per_plane;
  Eigen::VectorXd translation = Eigen::VectorXd::Zero(N), tilt = translation;
  for (int i = 0; i < rotor.nodes; ++i) {
    translation[2 * i] = 1.0;
    tilt[2 * i] = rotor.node_positions[i];
    tilt[2 * i + 1] = 1.0;
  }
  const double mass = kRho * M_PI * kD * kD / 4.0 * kL;
  EXPECT_NEAR(translation.dot(rotor.M * translation), mass, 1e-12 * mass);
  EXPECT_NEAR(rotor.total_mass, mass, 1e-12 * mass);
  const double polar = kRho * M_PI * std::pow(kD, 4) / 32.0 * kL;
  EXPECT_NEAR(tilt.dot(rotor.Jp * tilt), polar, 1e-12 * polar);
  EXPECT_LT((rotor.K0 * translation).norm(), 1e-6);
  EXPECT_LT((rotor.K0 * tilt).norm(), 1e-6);
  EXPECT_NEAR(rotor.node_positions[rotor.nodes - 1] - rotor.node_positions[0], kL, 1e-12);
}

// The lumped model (docs/rotors.md) and the distributed segments describe the same beam: a fine
// chain of lumped slices (radius d/2, massless shaft of diameter d) converges to the same
// frequencies as the segment mesh.
TEST(ShaftSegmentTest, LumpedChainAgreesWithSegments) {
  RotorSpec lumped = UniformShaft(1);
  lumped.shaft_segments.clear();
  lumped.shaft_diameter = kD;
  const int n = 150;
  for (int k = 0; k < n; ++k) lumped.elements.push_back({kL / n, kD / 2.0, std::nullopt});
  lumped.bearing_elements = {1, n};
  const RotorModel a = AssembleRotor(lumped);
  const RotorModel b = AssembleRotor(UniformShaft(40));
  EXPECT_NEAR(a.total_mass, b.total_mass, 1e-12);
  for (int i = 2; i < 6; ++i) {
    EXPECT_NEAR(a.free_free[i], b.free_free[i], 5e-3 * b.free_free[i]) << i;
  }
}

// Lumped elements followed by a segment share the last lumped node.
TEST(ShaftSegmentTest, SegmentsContinueTheLumpedChain) {
  RotorSpec spec = UniformShaft(10);
  spec.shaft_diameter = kD;
  spec.elements = {{0.02, 0.04, std::nullopt}, {0.02, 0.04, std::nullopt}};
  spec.bearing_elements = {1, 12};
  const RotorModel rotor = AssembleRotor(spec);
  EXPECT_EQ(rotor.nodes, 12);
  EXPECT_NEAR(rotor.node_positions[1], 0.03, 1e-15);
  EXPECT_NEAR(rotor.node_positions[11], 0.03 + kL, 1e-12);
  const double disks = 2 * kRho * M_PI * 0.04 * 0.04 * 0.02;
  EXPECT_NEAR(rotor.total_mass, disks + kRho * M_PI * kD * kD / 4.0 * kL, 1e-12);
  // Coupling between node 2 (lumped) and node 3 (segment) comes from the segment element only.
  const Eigen::MatrixXd M(rotor.M);
  EXPECT_NE(M(2, 4), 0.0);
  EXPECT_EQ(M(0, 4), 0.0);
  // The full model is well defined and has the AMB instabilities.
  const LpvPlant plant = FullModel(rotor);
  Eigen::EigenSolver<Eigen::MatrixXd> eig(plant.A(0.0), false);
  EXPECT_GT(eig.eigenvalues().real().maxCoeff(), 1.0);
}

// A mesh of a few thousand nodes goes through the sparse shift-invert path (Spectra + sparse
// LDLᵀ) and still gives the analytic frequencies and mass-orthonormal damping modes.
TEST(ShaftSegmentTest, FineMeshUsesSparseModes) {
  const RotorModel rotor = AssembleRotor(UniformShaft(3000));
  ASSERT_EQ(rotor.nodes, 3001);
  EXPECT_EQ(rotor.M.rows(), 6002);
  ASSERT_EQ(rotor.free_free.size(), 24);
  EXPECT_LT(rotor.M.nonZeros(), 20 * 6002);  // banded, stored sparse
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(rotor.free_free[i + 2], AnalyticFreeFree(i), 5e-3 * AnalyticFreeFree(i)) << i;
  }
  for (int i = 1; i < rotor.free_free.size(); ++i) {
    EXPECT_GE(rotor.free_free[i], rotor.free_free[i - 1]);
  }
  const Eigen::MatrixXd& Phi = rotor.damping_modes;
  ASSERT_EQ(Phi.cols(), 22);  // the two rigid modes are undamped
  const Eigen::MatrixXd gram = Phi.transpose() * (rotor.M * Phi);
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(22, 22)).norm(), 1e-8);
  // Same frequencies as a converged dense-path mesh (cubic elements converge as h⁴). The
  // tolerance is set by round-off: K0 of a 3000-element mesh has entries ~ EI/a³ ≈ 1e13 times the
  // modal stiffness, so its low eigenvalues carry relative errors of order 1e-5.
  const RotorModel coarse = AssembleRotor(UniformShaft(150));
  for (int i = 2; i < 12; ++i) {
    EXPECT_NEAR(rotor.free_free[i], coarse.free_free[i], 1e-4 * coarse.free_free[i]) << i;
  }
  EXPECT_NEAR(rotor.damping_coeffs[0], 2 * 0.01 * rotor.free_free[2], 1e-12 * rotor.free_free[2]);
}

// The sparse shift-invert path and the dense LAPACK path agree on eigenvalues and on the
// eigenvectors (up to sign; the rigid pair as a subspace).
TEST(ShaftSegmentTest, SparseAndDenseModesAgree) {
  const RotorModel rotor = AssembleRotor(UniformShaft(220));
  internal::ModesOptions dense, sparse;
  dense.dense_limit = 1 << 30;
  sparse.dense_limit = 0;
  sparse.count = 12;
  const internal::ModesResult d = internal::LowestModes(rotor.K0, rotor.M, dense);
  const internal::ModesResult s = internal::LowestModes(rotor.K0, rotor.M, sparse);
  ASSERT_TRUE(d.ok) << d.message;
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.eigenvalues.size(), 12);
  const double scale = d.eigenvalues[11];
  for (int i = 0; i < 12; ++i) {
    EXPECT_NEAR(s.eigenvalues[i], d.eigenvalues[i], 1e-9 * scale) << i;
  }
  const Eigen::MatrixXd overlap =
      d.eigenvectors.leftCols(12).transpose() * (rotor.M * s.eigenvectors);
  EXPECT_NEAR(overlap.topLeftCorner(2, 2).norm(), std::sqrt(2.0), 1e-8);  // rigid subspace
  for (int i = 2; i < 12; ++i) EXPECT_NEAR(std::abs(overlap(i, i)), 1.0, 1e-8) << i;
  // Automatic shift (no estimate given) converges too.
  sparse.shift = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(internal::LowestModes(rotor.K0, rotor.M, sparse).ok);
}

RotorSpec Shaft(double length, double diameter, int elements, const std::string& theory) {
  RotorSpec spec = UniformShaft(elements);
  spec.shaft_segments = {{length, diameter, elements, theory}};
  spec.bias_current = 50.0;  // heavy stubby shafts need a large bias (I_v < b)
  return spec;
}

// Timoshenko segments: exact rigid-body properties for any shear parameter, the Euler–Bernoulli
// limit for slender shafts, lower frequencies (growing shear effect with mode number) for stubby
// ones, and mesh convergence.
TEST(ShaftSegmentTest, TimoshenkoRigidBodyPropertiesAreExact) {
  const double L = 0.5, d = 0.1;
  const RotorModel rotor = AssembleRotor(Shaft(L, d, 5, "timoshenko"));
  const int N = rotor.dofs_per_plane;
  Eigen::VectorXd translation = Eigen::VectorXd::Zero(N), tilt = translation;
  for (int i = 0; i < rotor.nodes; ++i) {
    translation[2 * i] = 1.0;
    tilt[2 * i] = rotor.node_positions[i];
    tilt[2 * i + 1] = 1.0;
  }
  const double mass = kRho * M_PI * d * d / 4.0 * L;
  EXPECT_NEAR(translation.dot(rotor.M * translation), mass, 1e-12 * mass);
  const double polar = kRho * M_PI * std::pow(d, 4) / 32.0 * L;
  EXPECT_NEAR(tilt.dot(rotor.Jp * tilt), polar, 1e-12 * polar);
  const double Kscale = Eigen::MatrixXd(rotor.K0).norm();
  EXPECT_LT((rotor.K0 * translation).norm(), 1e-12 * Kscale);
  EXPECT_LT((rotor.K0 * tilt).norm(), 1e-12 * Kscale);
  const Eigen::MatrixXd M(rotor.M);
  EXPECT_LT((M - M.transpose()).norm(), 1e-15 * M.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
}

TEST(ShaftSegmentTest, TimoshenkoSlenderLimitAndShearSoftening) {
  const RotorModel eb = AssembleRotor(Shaft(kL, kD, 40, "euler-bernoulli"));
  const RotorModel ts = AssembleRotor(Shaft(kL, kD, 40, "timoshenko"));
  for (int i = 2; i < 6; ++i) {
    EXPECT_LT(ts.free_free[i], eb.free_free[i]);
    // Shear correction ~ ½ (β r_g)² E/(κG): below 0.2 % for the 4th mode at L/d = 100.
    EXPECT_NEAR(ts.free_free[i], eb.free_free[i], 3e-3 * eb.free_free[i]) << i;
  }
  // Stubby shaft, L/d = 5: shear lowers the frequencies markedly, more for higher modes.
  const RotorModel eb5 = AssembleRotor(Shaft(0.5, 0.1, 40, "euler-bernoulli"));
  const RotorModel ts5 = AssembleRotor(Shaft(0.5, 0.1, 40, "timoshenko"));
  double previous = 1.0;
  for (int i = 2; i < 6; ++i) {
    const double ratio = ts5.free_free[i] / eb5.free_free[i];
    EXPECT_LT(ratio, previous) << i;
    previous = ratio;
  }
  EXPECT_LT(previous, 0.9);
  // Mesh convergence: monotone from above (consistent mass), second order in h.
  const RotorModel m20 = AssembleRotor(Shaft(0.5, 0.1, 20, "timoshenko"));
  const RotorModel m80 = AssembleRotor(Shaft(0.5, 0.1, 80, "timoshenko"));
  for (int i = 2; i < 6; ++i) {
    const double d1 = m20.free_free[i] - ts5.free_free[i], d2 = ts5.free_free[i] - m80.free_free[i];
    EXPECT_GT(d2, 0.0) << i;
    EXPECT_NEAR(d1 / d2, 4.0, 0.5) << i;
    EXPECT_LT(d2, 2e-3 * m80.free_free[i]) << i;
  }
}

}  // namespace
}  // namespace gyrosyn::model
