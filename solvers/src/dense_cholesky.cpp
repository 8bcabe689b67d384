#include "dense_cholesky.h"

#include <algorithm>

#include "parallel_internal.h"

namespace gyrosyn::solvers::internal {

using Eigen::Index;
using Eigen::MatrixXd;

bool DenseCholesky::Compute(const MatrixXd& a, int threads) {
  const Index n = a.rows();
  tiled_ = n >= kTiledCholeskyMinRows;
  if (!tiled_) {
    llt_.compute(a);
    return llt_.info() == Eigen::Success;
  }
  factor_ = a;
  MatrixXd& f = factor_;
  const Index t = kCholeskyTile;
  for (Index k = 0; k < n; k += t) {
    const Index b = std::min(t, n - k), rest = n - k - b;
    // Diagonal tile: L11 L11ᵀ = A11 (Eigen's LLT in place; it refuses a pivot ≤ 0, not a NaN).
    Eigen::Ref<MatrixXd> a11 = f.block(k, k, b, b);
    Eigen::LLT<Eigen::Ref<MatrixXd>, Eigen::Lower> llt11(a11);
    if (llt11.info() != Eigen::Success || !a11.diagonal().allFinite()) return false;
    if (rest == 0) break;
    const auto l11 = f.block(k, k, b, b).triangularView<Eigen::Lower>();
    // Panel: L21 = A21 L11⁻ᵀ, by tiles of rows (each row is independent).
    const int row_tiles = static_cast<int>((rest + t - 1) / t);
    RunTasks(threads, row_tiles, [&](int tile) {
      const Index r0 = k + b + tile * t, rows = std::min(t, n - r0);
      auto panel = f.block(r0, k, rows, b);
      l11.transpose().solveInPlace<Eigen::OnTheRight>(panel);
    });
    // Trailing update A22 −= L21 L21ᵀ, lower trapezoid by tiles of columns: tile c updates
    // rows [c0, n) of columns [c0, c0 + w).
    RunTasks(threads, row_tiles, [&](int tile) {
      const Index c0 = k + b + tile * t, w = std::min(t, n - c0);
      f.block(c0, c0, n - c0, w).noalias() -=
          f.block(c0, k, n - c0, b) * f.block(c0, k, w, b).transpose();
    });
  }
  return true;  // every pivot was checked with its tile
}

Eigen::VectorXd DenseCholesky::Solve(const Eigen::VectorXd& b) const {
  if (!tiled_) return llt_.solve(b);
  const auto l = factor_.triangularView<Eigen::Lower>();
  Eigen::VectorXd x = l.solve(b);
  l.transpose().solveInPlace(x);
  return x;
}

}  // namespace gyrosyn::solvers::internal
