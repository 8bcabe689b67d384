// The primal-dual Newton matrix's dense Cholesky (solvers/src/dense_cholesky.h): the tiled
// factorisation of large matrices solves as accurately as Eigen's LLT, gives the same bits for
// any thread count, refuses matrices that are not positive definite, and small matrices are
// Eigen's LLT exactly.
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "../solvers/src/dense_cholesky.h"

namespace gyrosyn::solvers::internal {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A symmetric positive definite matrix with condition number about 10^decades.
MatrixXd SpdMatrix(Eigen::Index n, double decades, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  MatrixXd a(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) a(i, j) = normal(rng);
  }
  const Eigen::HouseholderQR<MatrixXd> qr(a);
  const MatrixXd q = qr.householderQ();
  VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = std::pow(10.0, -decades * i / (n - 1.0));
  MatrixXd m = q * d.asDiagonal() * q.transpose();
  return 0.5 * (m + m.transpose());
}

bool SameBits(const VectorXd& a, const VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

TEST(DenseCholeskyTest, TiledFactorSolvesLikeEigensLlt) {
  // Sizes on and off the tile grid.
  for (Eigen::Index n :
       {kTiledCholeskyMinRows, kTiledCholeskyMinRows + 37, kTiledCholeskyMinRows + 200}) {
    SCOPED_TRACE(n);
    const MatrixXd a = SpdMatrix(n, 8.0, static_cast<unsigned>(n));
    std::mt19937 rng(1);
    std::normal_distribution<double> normal;
    VectorXd b(n);
    for (Eigen::Index i = 0; i < n; ++i) b(i) = normal(rng);
    DenseCholesky tiled;
    ASSERT_TRUE(tiled.Compute(a, 2));
    EXPECT_TRUE(tiled.tiled());
    const VectorXd x = tiled.Solve(b);
    const VectorXd x_llt = Eigen::LLT<MatrixXd>(a).solve(b);
    // Backward error as small as LLT's (both are backward stable), forward error within κ ε.
    const double residual = (a * x - b).norm() / (a.norm() * x.norm() + b.norm());
    const double residual_llt = (a * x_llt - b).norm() / (a.norm() * x_llt.norm() + b.norm());
    EXPECT_LT(residual, 1e-15);
    EXPECT_LT(residual, 10.0 * residual_llt + 1e-17);
    EXPECT_LT((x - x_llt).norm() / x_llt.norm(), 1e-6);
  }
}

TEST(DenseCholeskyTest, SameBitsForAnyThreadCount) {
  const Eigen::Index n = kTiledCholeskyMinRows + 100;
  const MatrixXd a = SpdMatrix(n, 6.0, 3);
  const VectorXd b = VectorXd::LinSpaced(n, -1.0, 2.0);
  DenseCholesky one;
  ASSERT_TRUE(one.Compute(a, 1));
  const VectorXd reference = one.Solve(b);
  for (int threads : {2, 3, 8}) {
    SCOPED_TRACE(threads);
    DenseCholesky many;
    ASSERT_TRUE(many.Compute(a, threads));
    EXPECT_TRUE(SameBits(many.Solve(b), reference));
  }
}

TEST(DenseCholeskyTest, RefusesMatricesThatAreNotPositiveDefinite) {
  const Eigen::Index n = kTiledCholeskyMinRows + 10;
  for (Eigen::Index bad : {Eigen::Index(0), Eigen::Index(70), n - 1}) {
    SCOPED_TRACE(bad);
    MatrixXd a = SpdMatrix(n, 2.0, 4);
    // A negative eigenvalue in the direction e_bad: the pivot there goes negative.
    a(bad, bad) -= 5.0;
    DenseCholesky c;
    EXPECT_FALSE(c.Compute(a, 2));
  }
  MatrixXd nan = SpdMatrix(n, 2.0, 5);
  nan(300, 200) = nan(200, 300) = std::nan("");
  DenseCholesky c;
  EXPECT_FALSE(c.Compute(nan, 2));
}

TEST(DenseCholeskyTest, SmallMatricesAreEigensLlt) {
  const Eigen::Index n = kTiledCholeskyMinRows - 1;
  const MatrixXd a = SpdMatrix(n, 4.0, 6);
  const VectorXd b = VectorXd::Ones(n);
  DenseCholesky c;
  ASSERT_TRUE(c.Compute(a, 2));
  EXPECT_FALSE(c.tiled());
  EXPECT_TRUE(SameBits(c.Solve(b), Eigen::LLT<MatrixXd, Eigen::Lower>(a).solve(b)));
}

}  // namespace
}  // namespace gyrosyn::solvers::internal
