// Internal: RAII wrapper of a CHOLMOD sparse Cholesky factorisation (symbolic analysis once,
// numeric factorisation of A + shift·I many times). Not a public header.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

namespace gyrosyn::solvers::internal {

/// Sparse LLᵀ of a symmetric positive definite matrix given by its lower triangle (compressed
/// column-major Eigen matrix, 32-bit indices). CHOLMOD's errors (not positive definite, out of
/// memory, invalid input) are reported as false plus message(), never printed or aborted on.
/// Always supernodal LLᵀ (so a failed pivot is detected, not hidden in an LDLᵀ), with CHOLMOD's
/// default ordering strategy (AMD, METIS/NESDIS if AMD fills badly). Not copyable.
class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  /// Fill-reducing ordering and symbolic factorisation of the structure of `lower`.
  bool Analyze(const Eigen::SparseMatrix<double>& lower);
  /// Numeric factorisation of lower + shift·I (the structure must be the analysed one).
  /// False (message() says why) if it is not positive definite or CHOLMOD fails.
  bool Factorize(const Eigen::SparseMatrix<double>& lower, double shift);
  /// x = (A + shift·I)⁻¹ b with the last successful factorisation.
  bool Solve(const Eigen::VectorXd& b, Eigen::VectorXd* x);

  bool analyzed() const;
  /// Predictions of the last analysis: entries of L and flops of the factorisation.
  double factor_nonzeros() const { return factor_nonzeros_; }
  double flops() const { return flops_; }
  /// Ordering chosen by the analysis: "amd", "metis", "nesdis", "natural", ...
  const std::string& ordering() const { return ordering_; }
  /// Peak memory CHOLMOD allocated so far (bytes).
  double peak_memory() const;
  const std::string& message() const { return message_; }
  /// The last failure was fatal (out of memory, invalid input, ...), not "not positive
  /// definite": retrying with a diagonal shift is pointless.
  bool failure_fatal() const { return failure_fatal_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double factor_nonzeros_ = 0.0;
  double flops_ = 0.0;
  std::string ordering_;
  std::string message_;
  bool failure_fatal_ = false;
};

}  // namespace gyrosyn::solvers::internal
