#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

#include "barrier_internal.h"
#include "sparse_cholesky.h"

namespace gyrosyn::solvers::internal {

bool SolveFactored(const Eigen::MatrixXd& scaled_H,
                   const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>& llt,
                   const Eigen::VectorXd& scale, const Eigen::VectorXd& rhs, Eigen::VectorXd* d) {
  const Eigen::VectorXd b = rhs.cwiseProduct(scale);
  Eigen::VectorXd y = llt.solve(b);
  // Iterative refinement against the unshifted matrix: two steps, more (up to 10) while the
  // residual keeps shrinking and is not yet at rounding level (a regularised factorisation
  // converges slowly on the eigencomponents near the shift).
  const double b_norm = b.norm();
  double last = std::numeric_limits<double>::infinity();
  for (int refine = 0; refine < 10; ++refine) {
    const Eigen::VectorXd r = b - scaled_H.selfadjointView<Eigen::Lower>() * y;
    const double r_norm = r.norm();
    if (refine >= 2 && (r_norm <= 1e-15 * b_norm || r_norm > 0.5 * last)) break;
    last = r_norm;
    y += llt.solve(r);
  }
  *d = y.cwiseProduct(scale);
  return d->allFinite();
}

bool SolveEquilibrated(Eigen::MatrixXd* H, const Eigen::VectorXd& rhs, Eigen::VectorXd* d,
                       Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>* llt, Eigen::VectorXd* scale_out) {
  const Eigen::Index m = H->rows();
  Eigen::VectorXd local_scale;
  Eigen::VectorXd& scale = scale_out != nullptr ? *scale_out : local_scale;
  scale.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double h = (*H)(i, i);
    scale(i) = h > 0.0 && std::isfinite(h) ? 1.0 / std::sqrt(h) : 1.0;
  }
  for (Eigen::Index c = 0; c < m; ++c) {
    H->col(c).tail(m - c).array() *= scale.tail(m - c).array() * scale(c);
  }
  llt->compute(*H);
  double shift = 0.0;
  while (llt->info() != Eigen::Success) {
    shift = shift == 0.0 ? 1e-14 : shift * 100.0;
    if (shift > 1e-4) return false;
    const Eigen::VectorXd diagonal = H->diagonal();
    H->diagonal().array() += shift;
    llt->compute(*H);
    H->diagonal() = diagonal;
  }
  return SolveFactored(*H, *llt, scale, rhs, d);
}

}  // namespace gyrosyn::solvers::internal

namespace gyrosyn::solvers::internal {

bool SolveFactoredSparse(const Eigen::SparseMatrix<double>& scaled_H, SparseCholesky* chol,
                         const Eigen::VectorXd& scale, const Eigen::VectorXd& rhs,
                         Eigen::VectorXd* d) {
  const Eigen::VectorXd b = rhs.cwiseProduct(scale);
  Eigen::VectorXd y, correction;
  if (!chol->Solve(b, &y)) return false;
  // Same refinement as SolveFactored().
  const double b_norm = b.norm();
  double last = std::numeric_limits<double>::infinity();
  Eigen::VectorXd r(b.size());
  for (int refine = 0; refine < 10; ++refine) {
    r = b;
    r.noalias() -= scaled_H.selfadjointView<Eigen::Lower>() * y;
    const double r_norm = r.norm();
    if (refine >= 2 && (r_norm <= 1e-15 * b_norm || r_norm > 0.5 * last)) break;
    last = r_norm;
    if (!chol->Solve(r, &correction)) return false;
    y += correction;
  }
  *d = y.cwiseProduct(scale);
  return d->allFinite();
}

bool SolveEquilibratedSparse(Eigen::SparseMatrix<double>* H, const Eigen::VectorXd& rhs,
                             Eigen::VectorXd* d, SparseCholesky* chol, Eigen::VectorXd* scale) {
  const int m = static_cast<int>(H->rows());
  assert(H->isCompressed());
  scale->setOnes(m);
  const int* outer = H->outerIndexPtr();
  const int* inner = H->innerIndexPtr();
  double* values = H->valuePtr();
  for (int c = 0; c < m; ++c) {
    // Rows ascending and the diagonal present: it is the first entry of its column.
    assert(outer[c] < outer[c + 1] && inner[outer[c]] == c);
    const double h = values[outer[c]];
    (*scale)(c) = h > 0.0 && std::isfinite(h) ? 1.0 / std::sqrt(h) : 1.0;
  }
  for (int c = 0; c < m; ++c) {
    for (int p = outer[c]; p < outer[c + 1]; ++p) values[p] *= (*scale)(inner[p]) * (*scale)(c);
  }
  double shift = 0.0;
  while (!chol->Factorize(*H, shift)) {
    if (chol->failure_fatal()) return false;  // out of memory etc.: a shift does not help
    shift = shift == 0.0 ? 1e-14 : shift * 100.0;
    if (shift > 1e-4) return false;
  }
  return SolveFactoredSparse(*H, chol, *scale, rhs, d);
}

}  // namespace gyrosyn::solvers::internal

namespace gyrosyn::solvers::internal {

bool HessianFactorization::UsesSparse(LmiBarrier& barrier) {
  using Kind = NewtonLinearSolver::Kind;
  const int m = barrier.num_vars();
  status_ = "linear solver: dense";
  if (options_.kind == Kind::kDense ||
      (options_.kind == Kind::kAuto && m < options_.sparse_min_vars)) {
    return false;
  }
  const int64_t nnz = barrier.HessianNonzeros();
  const double triangle = 0.5 * m * (m + 1.0);
  if (nnz < 0) return false;
  if (options_.kind == Kind::kAuto &&
      static_cast<double>(nnz) > options_.sparse_max_density * triangle) {
    return false;
  }
  const Eigen::SparseMatrix<double>* pattern = barrier.HessianPattern();
  if (pattern == nullptr) return false;
  const bool same =
      analysed_ && Hs_.rows() == pattern->rows() && Hs_.nonZeros() == pattern->nonZeros() &&
      std::equal(pattern->outerIndexPtr(), pattern->outerIndexPtr() + pattern->cols() + 1,
                 Hs_.outerIndexPtr()) &&
      std::equal(pattern->innerIndexPtr(), pattern->innerIndexPtr() + pattern->nonZeros(),
                 Hs_.innerIndexPtr());
  if (!same) {
    Hs_ = *pattern;
    analysis_ok_ = chol_.Analyze(Hs_);
    analysed_ = true;
  }
  if (!analysis_ok_) {
    status_ = "linear solver: dense (" + chol_.message() + ")";
    return false;
  }
  if (options_.kind == Kind::kAuto &&
      chol_.factor_nonzeros() > options_.sparse_max_fill * triangle) {
    status_ = "linear solver: dense (the sparse factor would fill in)";
    return false;
  }
  std::ostringstream out;
  out << "linear solver: sparse (CHOLMOD, " << chol_.ordering() << ", nnz(H) " << nnz << ", nnz(L) "
      << static_cast<int64_t>(chol_.factor_nonzeros()) << ")";
  status_ = out.str();
  H_.resize(0, 0);  // the dense path's storage is not needed
  return true;
}

bool HessianFactorization::Evaluate(LmiBarrier& barrier, const Eigen::Ref<const Eigen::VectorXd>& x,
                                    double* value, Eigen::VectorXd* gradient) {
  factorized_ = false;
  sparse_ = UsesSparse(barrier);
  return sparse_ ? barrier.EvaluateSparse(x, 0.0, value, gradient, &Hs_)
                 : barrier.Evaluate(x, 0.0, value, gradient, &H_);
}

bool HessianFactorization::AssembleScaled(LmiBarrier& barrier,
                                          const std::vector<Eigen::MatrixXd>& G) {
  factorized_ = false;
  sparse_ = UsesSparse(barrier);
  return sparse_ ? barrier.ScaledHessianSparse(G, &Hs_) : barrier.ScaledHessian(G, &H_);
}

Eigen::VectorXd HessianFactorization::Diagonal() const {
  if (!sparse_) return H_.diagonal();
  const int m = static_cast<int>(Hs_.rows());
  Eigen::VectorXd d(m);
  for (int c = 0; c < m; ++c) d(c) = Hs_.valuePtr()[Hs_.outerIndexPtr()[c]];  // diagonal first
  return d;
}

bool HessianFactorization::FactorizeAndSolve(const Eigen::VectorXd& rhs, Eigen::VectorXd* d) {
  factorized_ = sparse_ ? SolveEquilibratedSparse(&Hs_, rhs, d, &chol_, &scale_)
                        : SolveEquilibrated(&H_, rhs, d, &llt_, &scale_);
  return factorized_;
}

bool HessianFactorization::Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* d) {
  if (!factorized_) return false;
  return sparse_ ? SolveFactoredSparse(Hs_, &chol_, scale_, rhs, d)
                 : SolveFactored(H_, llt_, scale_, rhs, d);
}

}  // namespace gyrosyn::solvers::internal
