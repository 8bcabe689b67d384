// Internal helpers of the barrier method shared by the centring solvers and the driver.
#pragma once

#include <Eigen/Dense>

namespace gyrosyn::solvers::internal {

/// Solves H d = rhs for symmetric positive (semi)definite H given by its LOWER triangle.
/// Jacobi-equilibrates (D H D, D = diag(H)^−½), factorises by Cholesky with a growing diagonal
/// regularisation if needed, and applies two steps of iterative refinement. `H` is used as
/// workspace (its lower triangle is overwritten by D H D). Returns false if no factorisation
/// succeeded or the solution is not finite. If `scale` is non-null it receives D, so that
/// SolveFactored() can solve further systems with the same H, *llt and D.
bool SolveEquilibrated(Eigen::MatrixXd* H, const Eigen::VectorXd& rhs, Eigen::VectorXd* d,
                       Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>* llt,
                       Eigen::VectorXd* scale = nullptr);

/// Solves H d = rhs again after a successful SolveEquilibrated(H, ..., llt, scale) (H holds
/// D H D in its lower triangle), with two steps of iterative refinement.
bool SolveFactored(const Eigen::MatrixXd& scaled_H,
                   const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>& llt,
                   const Eigen::VectorXd& scale, const Eigen::VectorXd& rhs, Eigen::VectorXd* d);

}  // namespace gyrosyn::solvers::internal
