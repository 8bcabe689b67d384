// Internal helpers of the barrier method shared by the centring solvers and the driver.
#pragma once

#include <Eigen/Dense>

namespace gyrosyn::solvers::internal {

/// Solves H d = rhs for symmetric positive (semi)definite H given by its LOWER triangle.
/// Jacobi-equilibrates (D H D, D = diag(H)^−½), factorises by Cholesky with a growing diagonal
/// regularisation if needed, and applies two steps of iterative refinement. `H` is used as
/// workspace (its lower triangle is overwritten by D H D). Returns false if no factorisation
/// succeeded or the solution is not finite.
bool SolveEquilibrated(Eigen::MatrixXd* H, const Eigen::VectorXd& rhs, Eigen::VectorXd* d,
                       Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>* llt);

}  // namespace gyrosyn::solvers::internal
