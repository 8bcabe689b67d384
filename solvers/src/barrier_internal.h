// Internal helpers of the barrier method shared by the centring solvers and the driver.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "gyrosyn/solvers/barrier.h"
#include "sparse_cholesky.h"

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

/// SolveEquilibrated() for a sparse H (compressed lower triangle with the structure `chol` was
/// analysed for): the same Jacobi equilibration (H's values are overwritten by D H D), growing
/// diagonal shift 1e-14·100^k ≤ 1e-4 on factorisation failure (passed to CHOLMOD, not added to
/// H) and iterative refinement against the unshifted D H D. Returns false if no factorisation
/// succeeded or the solution is not finite; `scale` receives D for SolveFactoredSparse().
bool SolveEquilibratedSparse(Eigen::SparseMatrix<double>* H, const Eigen::VectorXd& rhs,
                             Eigen::VectorXd* d, SparseCholesky* chol, Eigen::VectorXd* scale);

/// SolveFactored() for the sparse path (after a successful SolveEquilibratedSparse()).
bool SolveFactoredSparse(const Eigen::SparseMatrix<double>& scaled_H, SparseCholesky* chol,
                         const Eigen::VectorXd& scale, const Eigen::VectorXd& rhs,
                         Eigen::VectorXd* d);

/// The Newton-system linear algebra of NewtonCentering, for anyone who needs H⁻¹ at a point
/// (centrings, the driver's initial t and certificate): evaluates φ, ∇φ, ∇²φ and solves with
/// ∇²φ, densely (SolveEquilibrated) or sparsely (SolveEquilibratedSparse) as `options` and the
/// barrier's Hessian structure decide (see NewtonLinearSolver). The decision and CHOLMOD's
/// symbolic analysis are made once per Hessian structure (a new barrier with the same structure
/// reuses them). On the sparse path no m × m matrix is ever allocated.
class HessianFactorization {
 public:
  explicit HessianFactorization(const NewtonLinearSolver& options = {}) : options_(options) {}

  /// Decides (and caches) the path for `barrier`: true = sparse. Evaluate() calls it.
  bool UsesSparse(LmiBarrier& barrier);
  /// φ, ∇φ and the Hessian at x (shift 0); false outside the domain.
  bool Evaluate(LmiBarrier& barrier, const Eigen::Ref<const Eigen::VectorXd>& x, double* value,
                Eigen::VectorXd* gradient);
  /// Factorises the Hessian of the last successful Evaluate and solves H d = rhs. False if no
  /// factorisation succeeded or d is not finite.
  bool FactorizeAndSolve(const Eigen::VectorXd& rhs, Eigen::VectorXd* d);
  /// H d = rhs again with the factorisation of the last successful FactorizeAndSolve.
  bool Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* d);
  /// Instead of Evaluate: the primal-dual Newton matrix M(G) of `barrier` (ScaledHessian or
  /// ScaledHessianSparse, on the path UsesSparse() picks) as H; false if the barrier does not
  /// provide it. FactorizeAndSolve and Solve then work with M.
  bool AssembleScaled(LmiBarrier& barrier, const std::vector<Eigen::MatrixXd>& G);
  /// Diagonal of the matrix of the last Evaluate/AssembleScaled (before FactorizeAndSolve).
  Eigen::VectorXd Diagonal() const;

  /// Path of the last Evaluate, and a description: "linear solver: dense" or "linear solver:
  /// sparse (CHOLMOD, <ordering>, nnz(H) …, nnz(L) …)" (with the reason when sparse was refused).
  bool sparse() const { return sparse_; }
  const std::string& status() const { return status_; }
  /// CHOLMOD's peak allocation so far (bytes; 0 on the dense path).
  double sparse_peak_memory() const { return chol_.peak_memory(); }

 private:
  NewtonLinearSolver options_;
  bool sparse_ = false;
  bool factorized_ = false;
  std::string status_;
  Eigen::VectorXd scale_;
  // Dense path.
  Eigen::MatrixXd H_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  // Sparse path.
  Eigen::SparseMatrix<double> Hs_;
  SparseCholesky chol_;
  bool analysed_ = false;     // Hs_ has the structure chol_ analysed
  bool analysis_ok_ = false;  // ... and the analysis succeeded
};

}  // namespace gyrosyn::solvers::internal
