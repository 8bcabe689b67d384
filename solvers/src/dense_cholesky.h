// Internal: the dense Cholesky factorisation of the primal-dual Newton (Schur complement) matrix,
// on several threads for large matrices.
//
// Below kTiledCholeskyMinRows rows it is Eigen's LLT. From there on it is a blocked right-looking
// factorisation whose panel solve and trailing update are cut into tiles of kCholeskyTile rows
// or columns; the tiles are fixed by the matrix size alone and each is computed by one call, so
// the factor is the same bit for bit whatever the thread count (the threads only decide who
// computes a tile, never how).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Dense>

namespace gyrosyn::solvers::internal {

// From 768 rows: the r = 6/41 synthesis (802 rows) is tiled. SDPLIB control7 (666 rows) keeps
// Eigen's LLT: its primal-dual end game is ill-conditioned (the Newton matrix singular to
// working precision, the method stalls and hands over to the barrier method), and with the
// tiled factor's other rounding it stalled at ⟨X,Y⟩ 2.3e-5 instead of 9.9e-6, after which the
// barrier fallback took 105 iterations instead of 28 (4.9 s against 2.1 s).
inline constexpr Eigen::Index kTiledCholeskyMinRows = 768;
inline constexpr Eigen::Index kCholeskyTile = 96;

class DenseCholesky {
 public:
  /// Factorises the symmetric matrix a (its lower triangle is read) as L Lᵀ. False if a is not
  /// positive definite to working precision (a pivot ≤ 0 or not finite).
  bool Compute(const Eigen::MatrixXd& a, int threads);
  /// x = A⁻¹ b with the last successful factorisation.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const;
  /// Whether the last Compute used the tiled factorisation (else Eigen's LLT).
  bool tiled() const { return tiled_; }

 private:
  bool tiled_ = false;
  Eigen::MatrixXd factor_;  // tiled: L in the lower triangle (the strict upper one is scratch)
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
};

}  // namespace gyrosyn::solvers::internal
