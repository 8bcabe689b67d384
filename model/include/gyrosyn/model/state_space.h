// Dense state-space numerics on top of SLICOT/LAPACK (never hand-rolled Riccati/Lyapunov).
// Statuses, not exceptions, for numerical failure: check `ok` and `message`.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace gyrosyn::model {

/// Continuous-time algebraic Riccati equation (CARE)
///
///   Aᵀ X + X A − X G X + Q = 0,   G = B R⁻¹ Bᵀ,   R = Rᵀ > 0,
///
/// for its stabilising solution X = Xᵀ (every eigenvalue of A − G X in the open left half-plane);
/// K = −R⁻¹ Bᵀ X is the LQ gain (u = K x). For the filter equation call with (Aᵀ, Cᵀ, W, V).
///
/// How it is solved (SLICOT throughout, no hand-rolled Riccati iteration):
///  1. Balancing. The Hamiltonian [A G; Q −Aᵀ] is balanced by the symplectic diagonal similarity
///     diag(D, D⁻¹) of SLICOT MB04DD; time is rescaled by c ≈ the 1-norm of the balanced
///     Hamiltonian (its eigenvalues become O(1)) and the input weight by β ≈ ‖R‖:
///        Ã = D⁻¹ A D / c,  B̃ = D⁻¹ B / √(c β),  R̃ = R / β,  Q̃ = D Q D / c,  X = D⁻¹ X̃ D⁻¹
///     (the balanced equation is D · (the given one) · D / c, so X̃ = D X D solves it).
///     D, c and β are powers of two (c, β of four), so the maps are exact. This matters for FE
///     rotor plants, whose modes span decades of frequency: unbalanced, the QZ reordering of
///     SB02OD can fail on well-conditioned equations (INFO = 4, "roundoff changed the stability
///     of reordered eigenvalues"), and its solutions carry relative residuals up to ~1e-8 where
///     the balanced solve reaches ~1e-14.
///  2. Methods, tried in this order until one solution is accepted (step 3):
///       "SB02OD"            generalised Schur method on the extended (2n+m) pencil, balanced
///                           data (B and R enter directly, R is never inverted);
///       "SB02RD"            Schur method on the Hamiltonian with SLICOT's norm scaling,
///                           balanced data (the fallback when the QZ reordering fails);
///       "SB02OD-unbalanced" SB02OD on the data as given, in case balancing itself hurt.
///  3. Acceptance, measured on the equation as given (not the balanced one):
///       - X is finite;
///       - X is stabilising: max Re λ(A − G X) < 0. The CARE has other solutions, which solve it
///         just as well; only the stabilising one is the LQ / Kalman solution;
///       - the relative residual
///           ρ_X = ‖Aᵀ X + X A − X G X + Q‖ / (‖Aᵀ X‖ + ‖X A‖ + ‖X G X‖ + ‖Q‖)   (Frobenius)
///         is at most τ = min(√ε, kCareResidualSafety · n · ε · κ), ε the machine epsilon and
///         κ = max(1, 1/rcond), rcond SLICOT SB02RD's estimate of the reciprocal condition
///         number of this CARE at X (evaluated on the equation rescaled in time and cost by
///         powers of two, which leaves the condition number unchanged and keeps the estimator
///         away from extreme magnitudes). ρ_X compares the residual with the terms that cancel in
///         it; it is unchanged by a rescaling of time (A, Q, G → A/c, Q/c, G/c) or of the cost
///         (Q, R → αQ, αR, X → αX). Schur-type solvers are backward stable for the Hamiltonian
///         eigenproblem, not for the CARE itself, so their ρ_X is O(n ε) only up to a factor
///         that grows with the conditioning of the equation; κ allows for that (a fixed
///         threshold does not scale with n or κ). τ never exceeds √ε ≈ 1.5e-8, so an extremely
///         ill-conditioned equation (or a failed condition estimate, κ = ∞) cannot make the
///         test vacuous.
/// Failure is a status, never an exception: `ok` false, and `message` names each method tried
/// and why it failed (SLICOT INFO, or the residual / stability figures that rejected it). On
/// success `message` says which method was accepted and with which figures.
///
/// kCareResidualSafety: on the LQR and filter equations of the MBC500 plant (r = 3 on 401 speeds,
/// r = 6 on 101) and of a 5-element rotor (r = 8 and 10, 32 and 40 states, 21 speeds), balanced
/// SB02OD and SB02RD gave ρ_X ≤ 0.13 · n ε κ (ρ_X ≤ 3e-14), so 1000 leaves a margin of ~10⁴;
/// SB02OD on the unbalanced data gave up to 2.4e4 · n ε κ (ρ_X up to 1.5e-8).
inline constexpr double kCareResidualSafety = 1000.0;

struct CareResult {
  bool ok = false;
  std::string message;
  Eigen::MatrixXd P;  ///< stabilising solution X, symmetric
  Eigen::MatrixXd K;  ///< optimal gain K = −R⁻¹ Bᵀ P (so u = K x)
  // Figures of the accepted solution (or of the last rejected one when !ok):
  std::string method;                 ///< "SB02OD", "SB02RD" or "SB02OD-unbalanced"
  double relative_residual = 0.0;     ///< ρ_X
  double residual_tolerance = 0.0;    ///< τ
  double rcond = 0.0;                 ///< SB02RD reciprocal condition estimate of the CARE at X
  double closed_loop_max_real = 0.0;  ///< max Re λ(A − G X), in the inverse time unit of A
};
/// The methods of step 2 above; CareOptions::methods chooses which are tried, in which order.
enum class CareMethod {
  kGeneralisedSchur,            ///< "SB02OD", balanced
  kSchur,                       ///< "SB02RD", balanced
  kGeneralisedSchurUnbalanced,  ///< "SB02OD-unbalanced"
};
struct CareOptions {
  std::vector<CareMethod> methods = {CareMethod::kGeneralisedSchur, CareMethod::kSchur,
                                     CareMethod::kGeneralisedSchurUnbalanced};
};
CareResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const CareOptions& options = {});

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

/// The diagonal scaling D (powers of 2) of LAPACK DGEBAL('S') that makes D⁻¹ A D balanced: rows
/// and columns of comparable norm. A similarity, so every transfer function C (λI − A)⁻¹ B is
/// that of (D⁻¹ A D, D⁻¹ B, C D); FE models whose states span decades (angles and
/// displacements) have far better conditioned eigenvectors in the balanced coordinates.
Eigen::VectorXd BalancingScale(const Eigen::MatrixXd& A);

/// A = Q H Qᵀ with H upper Hessenberg (LAPACK DGEHRD + DORGHR) and, from the same reduction, the
/// eigen-decomposition A V = V D in LAPACK's real form (DHSEQR + DTREVC3, as DGEEV has it but
/// without its balancing: balance first with BalancingScale when that matters): for a complex
/// pair λ = wr ± i·wi (wi > 0 first), columns j and j+1 of V hold the real and imaginary parts
/// of the eigenvector of wr + i·wi, and D has the block [[wr, wi], [−wi, wr]]. With `eigen`
/// false only H and Q are computed.
struct HessenbergEigen {
  bool ok = false;  ///< false when the QR algorithm did not converge (H and Q are still set)
  Eigen::MatrixXd H, Q;
  Eigen::VectorXd wr, wi;
  Eigen::MatrixXd V;
};
HessenbergEigen HessenbergAndEigen(const Eigen::MatrixXd& A, bool eigen = true);

/// Frequency response H(jω) = C (jωI − A)⁻¹ B + D of one input/output pair.
std::complex<double> FrequencyResponse(const StateSpace& sys, int output, int input, double omega);

}  // namespace gyrosyn::model
