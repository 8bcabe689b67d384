// Dense state-space numerics on top of SLICOT/LAPACK (never hand-rolled Riccati/Lyapunov).
// Statuses, not exceptions, for numerical failure: check `ok` and `message`.
#pragma once

#include <complex>
#include <string>

#include <Eigen/Dense>

namespace gyrosyn::model {

/// Continuous-time algebraic Riccati equation Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0 (SLICOT SB02OD
/// or SB02MD). For the filter equation call with (Aᵀ, Cᵀ, W, V).
struct CareResult {
  bool ok = false;
  std::string message;
  Eigen::MatrixXd P;  ///< stabilising solution, symmetric
  Eigen::MatrixXd K;  ///< optimal gain K = −R⁻¹ Bᵀ P (so u = K x)
};
CareResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R);

/// Continuous Lyapunov equation A X + X Aᵀ + Q = 0 (SLICOT SB03MD).
struct LyapunovResult {
  bool ok = false;
  std::string message;
  Eigen::MatrixXd X;
};
LyapunovResult SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

/// (A, B, C, D) state-space system.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  int states() const { return static_cast<int>(A.rows()); }
};

/// Balanced truncation keeping the unstable part whole (SLICOT AB09MD, alpha = 0): the result
/// has `order` states (≥ number of unstable poles). `hsv` receives the Hankel singular values of
/// the stable part.
struct ReductionResult {
  bool ok = false;
  std::string message;
  StateSpace reduced;
  Eigen::VectorXd hsv;
};
ReductionResult BalancedTruncation(const StateSpace& sys, int order);
/// Left-coprime-factor balanced truncation (SLICOT AB09ED / AB09FD style), for unstable systems.
ReductionResult CoprimeBalancedTruncation(const StateSpace& sys, int order);

/// Eigenvalues of a real square matrix, sorted by real part descending.
Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A);
/// Largest real part of the eigenvalues of A.
double MaxRealPart(const Eigen::MatrixXd& A);

/// Frequency response H(jω) = C (jωI − A)⁻¹ B + D of one input/output pair.
std::complex<double> FrequencyResponse(const StateSpace& sys, int output, int input, double omega);

}  // namespace gyrosyn::model
