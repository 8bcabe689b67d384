// State-space numerics against analytic cases and independent (Kronecker) solves.
#include "gyrosyn/model/state_space.h"

#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>

namespace gyrosyn::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A fixed pseudo-random matrix (LCG), so tests are deterministic without <random> portability
// concerns.
MatrixXd FixedRandom(int rows, int cols, unsigned seed) {
  MatrixXd m(rows, cols);
  unsigned state = seed;
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) {
      state = state * 1664525u + 1013904223u;
      m(i, j) = (static_cast<double>(state >> 8) / 16777216.0) * 2.0 - 1.0;
    }
  }
  return m;
}

TEST(SolveCareTest, ScalarMatchesClosedForm) {
  // ẋ = a x + b u, cost q x² + r u²: 2 a P − P² b² / r + q = 0.
  const double a = 1.0, b = 2.0, q = 3.0, r = 0.5;
  const double p_exact = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  const CareResult res = SolveCare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                   MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_NEAR(res.P(0, 0), p_exact, 1e-12 * p_exact);
  EXPECT_NEAR(res.K(0, 0), -b * p_exact / r, 1e-12 * b * p_exact / r);
  EXPECT_LT(a + b * res.K(0, 0), 0.0);
}

TEST(SolveCareTest, DoubleIntegratorMatchesClosedForm) {
  // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1: P = [[√3, 1], [1, √3]], K = −[1, √3].
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const CareResult res = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_TRUE(res.ok) << res.message;
  const double s3 = std::sqrt(3.0);
  MatrixXd P(2, 2);
  P << s3, 1, 1, s3;
  EXPECT_LT((res.P - P).norm(), 1e-12);
  EXPECT_NEAR(res.K(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(res.K(0, 1), -s3, 1e-12);
}

TEST(SolveCareTest, RandomUnstableSystemResidualAndStability) {
  const int n = 8, m = 3;
  const MatrixXd A = FixedRandom(n, n, 7) + 0.5 * MatrixXd::Identity(n, n);  // unstable
  const MatrixXd B = FixedRandom(n, m, 11);
  const MatrixXd Cq = FixedRandom(2, n, 13);
  const MatrixXd Q = Cq.transpose() * Cq + 1e-3 * MatrixXd::Identity(n, n);
  MatrixXd R = FixedRandom(m, m, 17);
  R = R * R.transpose() + MatrixXd::Identity(m, m);
  ASSERT_GT(MaxRealPart(A), 0.0);
  const CareResult res = SolveCare(A, B, Q, R);
  ASSERT_TRUE(res.ok) << res.message;
  const MatrixXd residual =
      A.transpose() * res.P + res.P * A - res.P * B * R.inverse() * B.transpose() * res.P + Q;
  EXPECT_LT(residual.norm(), 1e-9 * (Q.norm() + res.P.norm()));
  EXPECT_LT((res.P - res.P.transpose()).norm(), 1e-14 * res.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(res.P).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(MaxRealPart(A + B * res.K), 0.0);
  // Filter form: (Aᵀ, Cᵀ, W, V) gives L = P Cᵀ V⁻¹ = −Kᵀ and a stable A − L C.
  const MatrixXd W = B * B.transpose() + 1e-3 * MatrixXd::Identity(n, n);
  const MatrixXd V = 0.01 * MatrixXd::Identity(2, 2);
  const CareResult filter = SolveCare(A.transpose(), Cq.transpose(), W, V);
  ASSERT_TRUE(filter.ok) << filter.message;
  const MatrixXd L = filter.P * Cq.transpose() * V.inverse();
  EXPECT_LT((L + filter.K.transpose()).norm(), 1e-9 * L.norm());
  EXPECT_LT(MaxRealPart(A - L * Cq), 0.0);
}

TEST(SolveCareTest, UnstabilisableSystemIsReportedNotThrown) {
  // The unstable mode x2 is not reachable from u.
  MatrixXd A(2, 2), B(2, 1);
  A << -1, 0, 0, 1;
  B << 1, 0;
  const CareResult res = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_FALSE(res.ok);
  EXPECT_FALSE(res.message.empty());
}

TEST(SolveCareTest, SizeMismatchIsReported) {
  const CareResult res = SolveCare(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1),
                                   MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("sizes"), std::string::npos);
}

TEST(SolveLyapunovTest, TwoByTwoMatchesKroneckerSolve) {
  MatrixXd A(2, 2), Q(2, 2);
  A << -1, 2, 0, -3;
  Q << 2, 0.5, 0.5, 1;
  const LyapunovResult res = SolveLyapunov(A, Q);
  ASSERT_TRUE(res.ok) << res.message;
  // Independent: (I ⊗ A + A ⊗ I) vec(X) = −vec(Q).
  const int n = 2;
  MatrixXd kron = MatrixXd::Zero(n * n, n * n);
  const MatrixXd I = MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) kron.block(i * n, j * n, n, n) += I(i, j) * A + A(i, j) * I;
  const VectorXd vecx = kron.lu().solve(-Eigen::Map<const VectorXd>(Q.data(), n * n));
  const MatrixXd X = Eigen::Map<const MatrixXd>(vecx.data(), n, n);
  EXPECT_LT((res.X - X).norm(), 1e-13 * X.norm());
  EXPECT_LT((A * res.X + res.X * A.transpose() + Q).norm(), 1e-13 * Q.norm());
}

TEST(SolveLyapunovTest, ControllabilityGramianOfFirstOrderSystem) {
  // ẋ = −a x + b u: Wc = b² / (2a).
  const LyapunovResult res =
      SolveLyapunov(MatrixXd::Constant(1, 1, -4.0), MatrixXd::Constant(1, 1, 9.0));
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_NEAR(res.X(0, 0), 9.0 / 8.0, 1e-15);
}

TEST(SolveLyapunovTest, SingularOperatorIsReported) {
  MatrixXd A(2, 2);
  A << 1, 0, 0, -1;  // λ = 1 and −λ = −1: A X + X Aᵀ is singular
  const LyapunovResult res = SolveLyapunov(A, MatrixXd::Identity(2, 2));
  EXPECT_FALSE(res.ok);
  EXPECT_FALSE(res.message.empty());
}

// Decoupled first-order channels: HSV_i = |b_i c_i| / (2 a_i).
StateSpace DiagonalSystem(const std::vector<double>& a, const std::vector<double>& b,
                          const std::vector<double>& c) {
  const int n = static_cast<int>(a.size());
  StateSpace sys;
  sys.A = MatrixXd::Zero(n, n);
  sys.B = MatrixXd::Zero(n, n);
  sys.C = MatrixXd::Zero(n, n);
  sys.D = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    sys.A(i, i) = a[i];
    sys.B(i, i) = b[i];
    sys.C(i, i) = c[i];
  }
  return sys;
}

TEST(BalancedTruncationTest, KnownHankelSingularValues) {
  const std::vector<double> a = {-1.0, -2.0, -5.0, -10.0};
  const std::vector<double> b = {1.0, 3.0, 1.0, 2.0};
  const std::vector<double> c = {2.0, 1.0, 0.5, 1.0};
  // HSV = 1, 0.75, 0.05, 0.1 → sorted 1, 0.75, 0.1, 0.05.
  const StateSpace sys = DiagonalSystem(a, b, c);
  const ReductionResult res = BalancedTruncation(sys, 2);
  ASSERT_TRUE(res.ok) << res.message;
  ASSERT_EQ(res.hsv.size(), 4);
  const double expected[] = {1.0, 0.75, 0.1, 0.05};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(res.hsv(i), expected[i], 1e-13) << i;
  ASSERT_EQ(res.reduced.states(), 2);
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), -1.0, 1e-12);
  EXPECT_NEAR(ev(1).real(), -2.0, 1e-12);
  // The kept channels are exact, the dropped ones vanish: error = dropped DC gains.
  for (double w : {0.0, 1.0, 7.0}) {
    EXPECT_NEAR(std::abs(FrequencyResponse(res.reduced, 0, 0, w) - FrequencyResponse(sys, 0, 0, w)),
                0.0, 1e-12);
    EXPECT_NEAR(std::abs(FrequencyResponse(res.reduced, 3, 3, w)), 0.0, 1e-12);
  }
}

TEST(BalancedTruncationTest, UnstablePartKeptWholeAndErrorBounded) {
  // Unstable poles 1 and 2 (coupled to the stable part through B and C), plus a stable chain.
  const int n = 10;
  MatrixXd A = MatrixXd::Zero(n, n);
  A(0, 0) = 1.0;
  A(1, 1) = 2.0;
  A(0, 1) = 0.5;
  for (int i = 2; i < n; ++i) A(i, i) = -static_cast<double>(i * i) / 4.0;
  for (int i = 2; i + 1 < n; ++i) A(i, i + 1) = 0.3;
  StateSpace sys;
  sys.A = A;
  sys.B = FixedRandom(n, 2, 3);
  sys.C = FixedRandom(3, n, 5);
  sys.D = MatrixXd::Zero(3, 2);
  const int order = 5;
  const ReductionResult res = BalancedTruncation(sys, order);
  ASSERT_TRUE(res.ok) << res.message;
  ASSERT_EQ(res.reduced.states(), order);
  ASSERT_EQ(res.hsv.size(), n - 2);
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), 2.0, 1e-10);
  EXPECT_NEAR(ev(1).real(), 1.0, 1e-10);
  EXPECT_LT(ev(2).real(), 0.0);
  // ‖G − G_r‖∞ ≤ 2 Σ_{i > order − nu} σ_i, checked on a frequency grid for every channel.
  const double bound = 2.0 * res.hsv.tail(res.hsv.size() - (order - 2)).sum();
  double worst = 0.0;
  for (int k = 0; k <= 200; ++k) {
    const double w = std::pow(10.0, -2.0 + 4.0 * k / 200.0);
    MatrixXd err(3, 2);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j)
        err(i, j) =
            std::abs(FrequencyResponse(sys, i, j, w) - FrequencyResponse(res.reduced, i, j, w));
    worst = std::max(worst, err.maxCoeff());
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);
}

TEST(BalancedTruncationTest, OrderBelowUnstablePartIsReported) {
  StateSpace sys = DiagonalSystem({1.0, 2.0, -1.0}, {1, 1, 1}, {1, 1, 1});
  const ReductionResult res = BalancedTruncation(sys, 1);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("unstable"), std::string::npos) << res.message;
  EXPECT_FALSE(BalancedTruncation(sys, 4).ok);  // above the full order
}

TEST(CoprimeBalancedTruncationTest, FullOrderReproducesTheSystem) {
  const int n = 6;
  MatrixXd A = FixedRandom(n, n, 21);
  A.diagonal().array() -= 0.2;
  StateSpace sys;
  sys.A = A;
  sys.B = FixedRandom(n, 2, 23);
  sys.C = FixedRandom(2, n, 29);
  ASSERT_GT(MaxRealPart(A), 0.0);
  const ReductionResult res = CoprimeBalancedTruncation(sys, n);
  ASSERT_TRUE(res.ok) << res.message;
  for (double w : {0.1, 1.0, 10.0}) {
    const auto h = FrequencyResponse(sys, 1, 0, w);
    EXPECT_LT(std::abs(FrequencyResponse(res.reduced, 1, 0, w) - h), 1e-9 * std::abs(h)) << w;
  }
  // Hankel singular values of the extended stable system [Q R]: positive, decreasing, and the
  // Hankel norm is at least that of the inner factor R (whose Hankel norm is ≤ 1 but > 0 here).
  ASSERT_EQ(res.hsv.size(), n);
  EXPECT_GT(res.hsv(n - 1), 0.0);
  for (int i = 1; i < res.hsv.size(); ++i) EXPECT_LE(res.hsv(i), res.hsv(i - 1));
}

TEST(CoprimeBalancedTruncationTest, TruncationKeepsDominantUnstableDynamics) {
  // Unstable pole 1 strongly coupled, a weak fast stable mode: truncating it moves the unstable
  // pole only slightly and leaves the low-frequency response almost unchanged.
  MatrixXd A(3, 3);
  A << 1.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, -200.0;
  StateSpace sys;
  sys.A = A;
  sys.B = (MatrixXd(3, 1) << 1.0, 1.0, 1e-3).finished();
  sys.C = (MatrixXd(1, 3) << 1.0, 1.0, 1e-3).finished();
  const ReductionResult res = CoprimeBalancedTruncation(sys, 2);
  ASSERT_TRUE(res.ok) << res.message;
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), 1.0, 1e-4);
  const auto h = FrequencyResponse(sys, 0, 0, 0.5);
  EXPECT_LT(std::abs(FrequencyResponse(res.reduced, 0, 0, 0.5) - h), 1e-4 * std::abs(h));
}

TEST(EigenvaluesTest, SortedByRealPartDescending) {
  MatrixXd A(4, 4);
  A << -1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 3, 0, 0, -3, 0;  // −1, 2, ±3j
  const Eigen::VectorXcd ev = Eigenvalues(A);
  ASSERT_EQ(ev.size(), 4);
  EXPECT_NEAR(ev(0).real(), 2.0, 1e-14);
  EXPECT_NEAR(ev(1).imag(), 3.0, 1e-14);
  EXPECT_NEAR(ev(2).imag(), -3.0, 1e-14);
  EXPECT_NEAR(ev(3).real(), -1.0, 1e-14);
  EXPECT_NEAR(MaxRealPart(A), 2.0, 1e-14);
}

TEST(FrequencyResponseTest, FirstAndSecondOrderSystems) {
  StateSpace first;
  first.A = MatrixXd::Constant(1, 1, -3.0);
  first.B = MatrixXd::Constant(1, 1, 2.0);
  first.C = MatrixXd::Constant(1, 1, 5.0);
  first.D = MatrixXd::Constant(1, 1, 0.25);
  for (double w : {0.0, 1.0, 100.0}) {
    const std::complex<double> expected = 10.0 / std::complex<double>(3.0, w) + 0.25;
    EXPECT_LT(std::abs(FrequencyResponse(first, 0, 0, w) - expected), 1e-14);
  }
  // Mass-spring-damper x'' + 2ζω x' + ω² x = u, y = x.
  const double wn = 50.0, zeta = 0.01;
  StateSpace second;
  second.A = (MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished();
  second.B = (MatrixXd(2, 1) << 0, 1).finished();
  second.C = (MatrixXd(1, 2) << 1, 0).finished();
  for (double w : {1.0, 49.0, 50.0, 200.0}) {
    const std::complex<double> s(0.0, w);
    const std::complex<double> expected = 1.0 / (s * s + 2 * zeta * wn * s + wn * wn);
    EXPECT_LT(std::abs(FrequencyResponse(second, 0, 0, w) - expected), 1e-12 * std::abs(expected));
  }
}

}  // namespace
}  // namespace gyrosyn::model
