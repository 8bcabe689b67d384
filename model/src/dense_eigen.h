// Dense eigenpairs of a general real matrix by LAPACK DGEEV (balanced QR), internal to
// gyrosyn_model. Several times faster than Eigen's EigenSolver on the 100–1000-state full models.
#pragma once

#include <Eigen/Dense>

namespace gyrosyn::model::internal {

/// Eigenvalues and right eigenvectors (columns, unit 2-norm) of A. False when LAPACK fails.
bool DenseEigenpairs(const Eigen::MatrixXd& A, Eigen::VectorXcd* values, Eigen::MatrixXcd* vectors);

/// The same by shift-invert, eig((A − σI)⁻¹), λ = σ + 1/μ: eigenvalues near σ (the low modes of a
/// rotor for σ = −1 s⁻¹) stay accurate to rounding when ‖A‖ is huge (stiff supports, tiny
/// masses). Eigenvalues at infinity (μ = 0) are dropped. False when A − σI is singular or
/// LAPACK fails.
bool ShiftInvertEigenpairs(const Eigen::MatrixXd& A, double sigma, Eigen::VectorXcd* values,
                           Eigen::MatrixXcd* vectors);

}  // namespace gyrosyn::model::internal
