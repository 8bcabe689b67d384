#include <cmath>

#include "barrier_internal.h"

namespace gyrosyn::solvers::internal {

bool SolveEquilibrated(Eigen::MatrixXd* H, const Eigen::VectorXd& rhs, Eigen::VectorXd* d,
                       Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>* llt) {
  const Eigen::Index m = H->rows();
  Eigen::VectorXd scale(m);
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
  const Eigen::VectorXd b = rhs.cwiseProduct(scale);
  Eigen::VectorXd y = llt->solve(b);
  for (int refine = 0; refine < 2; ++refine) {
    const Eigen::VectorXd r = b - H->selfadjointView<Eigen::Lower>() * y;
    y += llt->solve(r);
  }
  *d = y.cwiseProduct(scale);
  return d->allFinite();
}

}  // namespace gyrosyn::solvers::internal
