#include "dense_eigen.h"

#include <vector>

#include "slicot_decls.h"

namespace gyrosyn::model::internal {

bool DenseEigenpairs(const Eigen::MatrixXd& A, Eigen::VectorXcd* values,
                     Eigen::MatrixXcd* vectors) {
  const int n = static_cast<int>(A.rows());
  values->resize(n);
  vectors->resize(n, n);
  if (n == 0) return true;
  Eigen::MatrixXd a = A, vr(n, n);
  Eigen::VectorXd wr(n), wi(n);
  double vl = 0.0, query = 0.0;
  const int one = 1;
  int info = 0, lwork = -1;
  dgeev_("N", "V", &n, a.data(), &n, wr.data(), wi.data(), &vl, &one, vr.data(), &n, &query, &lwork,
         &info, 1, 1);
  if (info != 0) return false;
  lwork = static_cast<int>(query);
  std::vector<double> work(static_cast<size_t>(lwork));
  dgeev_("N", "V", &n, a.data(), &n, wr.data(), wi.data(), &vl, &one, vr.data(), &n, work.data(),
         &lwork, &info, 1, 1);
  if (info != 0) return false;
  // Complex pairs: columns j, j+1 hold Re and Im of the eigenvector of wr + i wi (wi > 0).
  for (int j = 0; j < n; ++j) {
    (*values)[j] = std::complex<double>(wr[j], wi[j]);
    if (wi[j] == 0.0) {
      vectors->col(j) = vr.col(j).cast<std::complex<double>>();
    } else if (wi[j] > 0.0 && j + 1 < n) {
      const Eigen::VectorXcd v =
          vr.col(j).cast<std::complex<double>>() + std::complex<double>(0.0, 1.0) * vr.col(j + 1);
      (*values)[j + 1] = std::complex<double>(wr[j + 1], wi[j + 1]);
      vectors->col(j) = v;
      vectors->col(j + 1) = v.conjugate();
      ++j;
    }
  }
  return true;
}

bool ShiftInvertEigenpairs(const Eigen::MatrixXd& A, double sigma, Eigen::VectorXcd* values,
                           Eigen::MatrixXcd* vectors) {
  Eigen::MatrixXd shifted = A;
  shifted.diagonal().array() -= sigma;
  const Eigen::MatrixXd inverse = Eigen::PartialPivLU<Eigen::MatrixXd>(shifted).inverse();
  if (!inverse.allFinite()) return false;
  Eigen::VectorXcd mu;
  Eigen::MatrixXcd v;
  if (!DenseEigenpairs(inverse, &mu, &v)) return false;
  std::vector<int> keep;
  for (int i = 0; i < mu.size(); ++i)
    if (std::abs(mu[i]) > 0.0) keep.push_back(i);
  values->resize(static_cast<int>(keep.size()));
  vectors->resize(A.rows(), static_cast<int>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j) {
    (*values)[j] = sigma + 1.0 / mu[keep[j]];
    vectors->col(j) = v.col(keep[j]);
  }
  return true;
}

}  // namespace gyrosyn::model::internal
