#include "sparse_modes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Eigen/SparseCholesky>

namespace gyrosyn::model::internal {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

// y = (K − σ M)⁻¹ x by a sparse LDLᵀ factorisation (works for indefinite K − σM as long as no
// pivot vanishes). Implements Spectra's shift-invert operator concept.
class SparseShiftInvert {
 public:
  using Scalar = double;
  SparseShiftInvert(const SpMat& K, const SpMat& M) : K_(K), M_(M) {}
  Eigen::Index rows() const { return K_.rows(); }
  Eigen::Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    const SpMat shifted = K_ - sigma * M_;
    ldlt_.compute(shifted);
    ok_ = ldlt_.info() == Eigen::Success;
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = ldlt_.solve(x);
  }
  bool ok() const { return ok_; }

 private:
  const SpMat& K_;
  const SpMat& M_;
  Eigen::SimplicialLDLT<SpMat> ldlt_;
  bool ok_ = false;
};

ModesResult DenseModes(const SpMat& K, const SpMat& M) {
  ModesResult result;
  const Eigen::MatrixXd Kd = Eigen::MatrixXd(K), Md = Eigen::MatrixXd(M);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kd, Md);
  if (eig.info() != Eigen::Success) {
    result.message = "dense generalised eigensolver failed (is M positive definite?)";
    return result;
  }
  result.ok = true;
  result.eigenvalues = eig.eigenvalues();  // ascending, Φᵀ M Φ = I
  result.eigenvectors = eig.eigenvectors();
  return result;
}

}  // namespace

ModesResult LowestModes(const SpMat& K, const SpMat& M, const ModesOptions& options) {
  const int n = static_cast<int>(K.rows());
  if (n <= options.dense_limit || options.count >= n - 1) return DenseModes(K, M);

  ModesResult result;
  double sigma = options.shift;
  if (!std::isfinite(sigma)) {
    double ratio = 0.0;
    for (int i = 0; i < n; ++i) ratio = std::max(ratio, K.coeff(i, i) / M.coeff(i, i));
    sigma = -1e-10 * ratio;
  }
  SparseShiftInvert op(K, M);
  Spectra::SparseSymMatProd<double> bop(M);
  const int nev = std::max(1, options.count);
  const int ncv = std::min(n, std::max(2 * nev + 1, nev + 20));
  Spectra::SymGEigsShiftSolver<SparseShiftInvert, Spectra::SparseSymMatProd<double>,
                               Spectra::GEigsMode::ShiftInvert>
      solver(op, bop, nev, ncv, sigma);
  if (!op.ok()) {
    result.message = "sparse LDLT factorisation of K - sigma M failed";
    return result;
  }
  solver.init();
  const int nconv = static_cast<int>(
      solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge));
  if (solver.info() != Spectra::CompInfo::Successful || nconv < nev) {
    result.message = "Spectra shift-invert eigensolver did not converge (" + std::to_string(nconv) +
                     " of " + std::to_string(nev) + " modes)";
    return result;
  }
  Eigen::VectorXd values = solver.eigenvalues();
  Eigen::MatrixXd vectors = solver.eigenvectors();
  std::vector<int> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  result.eigenvalues.resize(nev);
  result.eigenvectors.resize(n, nev);
  for (int k = 0; k < nev; ++k) {
    result.eigenvalues[k] = values[order[k]];
    Eigen::VectorXd phi = vectors.col(order[k]);
    phi /= std::sqrt(phi.dot(M * phi));  // Φᵀ M Φ = I
    result.eigenvectors.col(k) = phi;
  }
  result.ok = true;
  return result;
}

}  // namespace gyrosyn::model::internal
