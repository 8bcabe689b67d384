// Lowest modes of a symmetric-definite pencil K φ = λ M φ (K symmetric, M SPD), internal.
// Small problems use dense LAPACK (Eigen GeneralizedSelfAdjointEigenSolver); large ones Spectra's
// SymGEigsShiftSolver with a sparse LDLᵀ shift-invert operator, never a dense decomposition.
#pragma once

#include <string>

#include <Eigen/Dense>
#include <Eigen/Sparse>

namespace gyrosyn::model::internal {

struct ModesResult {
  bool ok = false;
  std::string message;
  Eigen::VectorXd eigenvalues;   ///< λ = ω², ascending (count)
  Eigen::MatrixXd eigenvectors;  ///< (n×count), Φᵀ M Φ = I
};

struct ModesOptions {
  /// Dimension at or below which the dense solver is used (all n modes are returned then).
  int dense_limit = 400;
  /// Number of lowest modes wanted from the sparse solver.
  int count = 24;
  /// Shift σ (λ units) of the shift-invert operator; NaN = automatic (negative, from a
  /// Rayleigh-quotient estimate of the spectrum so that K − σM is positive definite when K ⪰ 0).
  double shift = std::numeric_limits<double>::quiet_NaN();
};

/// Lowest modes of (K, M). Numerical failure is a status (`ok` false + message).
ModesResult LowestModes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                        const ModesOptions& options = {});

}  // namespace gyrosyn::model::internal
