#include <cmath>
#include <limits>

#include "barrier_internal.h"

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
