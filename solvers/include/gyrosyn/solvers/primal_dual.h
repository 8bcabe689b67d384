// Primal-dual interior-point method (Nesterov–Todd direction, Mehrotra predictor-corrector) for
// the LMIs of an LmiBarrier whose Newton matrix can be assembled for an arbitrary per-block
// scaling (e.g. StructuredLmiBarrier::ScaledHessian).
//
// Problem (SDPA convention, as everywhere in solvers/):
//   primal  minimise cᵀx  subject to  F_j(x) = F_j(0) + Σ_i x_i L_ij ⪰ 0,
//   dual    maximise −Σ_j tr(F_j(0) Y_j)  subject to  Σ_j tr(L_ij Y_j) = c_i,  Y_j ⪰ 0.
// Iterates (x, X_j ≻ 0, Y_j ≻ 0) need not be feasible: the slack X_j is a variable with residual
// R_j = F_j(x) − X_j (a full primal step removes it), and r = c − A*(Y). With the NT scaling
// G_j (G X G = Y) every iteration solves one m × m system M Δx = rhs, M_ik = Σ_j tr(L_ij G_j
// L_kj G_j) — the barrier Hessian with F⁻¹ replaced by G — twice (predictor, corrector) with
// one Cholesky factorisation. 20–40 iterations reach a relative gap of 1e-8, where the barrier
// method needs 80–150 Newton steps (phase I included).
//
// The method does not certify infeasibility or unboundedness: when it does not converge it
// returns kNumericalError (diverging iterates, no progress), kIterationLimit or kTimeLimit with
// the reason, and callers fall back to SolveBarrier, which certifies (backend "fast").
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers {

/// Fills M (m × m, full symmetric) with M_ik = Σ_j tr(G_j L_ij G_j L_kj) for the symmetric
/// per-block scalings G_j. Returns false if it cannot.
using ScaledNewtonMatrix =
    std::function<bool(const std::vector<Eigen::MatrixXd>& G, Eigen::MatrixXd* M)>;

struct PrimalDualSettings {
  double step_fraction = 0.98;  ///< τ: steps go this fraction of the way to the cone boundary
  bool second_order = true;     ///< Mehrotra's second-order correction in the corrector
  int max_iterations = 100;     ///< interior-point iterations (also capped by SdpOptions)
  /// Iterations without a 10% decrease of the merit ⟨X,Y⟩/scale + residuals after which the
  /// method gives up (ill-conditioned problems stall near the optimum: the barrier fallback
  /// then finishes from the best iterate).
  int stall_iterations = 8;
  /// Consecutive iterations whose longer step (max of primal and dual) is below 1e-3 after
  /// which the method gives up at once: the same stall, seen before the merit test sees it
  /// (SDPLIB control7 took 8 such steps before; none of them ever recovered).
  int blocked_iterations = 3;
  /// When the Newton matrix needed the pivoted LDLᵀ and both steps of the iteration came out
  /// below this, the iteration is redone from a Cholesky factorisation of M + δI (δ from 1e-14
  /// of the equilibrated diagonal up, refined against M): SDPLIB control6/7 then stay in the
  /// primal-dual method until a relative gap near 1e-9 (0 disables it).
  double shifted_retry_step = 1e-2;
  /// Converged when ⟨X, Y⟩ and |cᵀx − dual| are ≤ SdpOptions::tolerance·(1 + |cᵀx| + |dual|)
  /// (the relative gap of DIMACS and CSDP) and the residuals ‖R‖/(1 + ‖F(0)‖) and
  /// ‖r‖/(1 + ‖c‖) are ≤ this.
  double feasibility_tolerance = 1e-8;  ///< CSDP's default for both residuals
  /// How the Newton matrix is factorised by the LmiBarrier overload of SolvePrimalDual: the
  /// rule of the Newton centring (CHOLMOD for a sparse Hessian structure, else dense).
  NewtonLinearSolver linear_solver;
  /// A phase I for a barrier method: stop at the first iterate whose residual is within
  /// feasibility_tolerance and whose F(x) ≻ 0 (Cholesky), with status kIterationLimit, x that
  /// iterate and duality_gap its ⟨X,Y⟩ (so t = ν/⟨X,Y⟩ makes it nearly a barrier centre).
  bool stop_at_strictly_feasible = false;
};

/// Solves the SDP of `lmi` (which supplies F_j(0), L_ij via BlockValue and A* via Adjoint) with
/// objective c. Starts from SdpOptions::warm_start if it is strictly feasible (X = F(x)), else
/// from x = 0 with scaled identities. kOptimal only if converged and F(x) ≻ 0 (checked by
/// Cholesky); otherwise kNumericalError / kIterationLimit / kTimeLimit (did not converge:
/// infeasible, unbounded or ill-posed suspect) or kCancelled. Fills x, objective,
/// dual_objective, duality_gap, Z (= Y), errors, iterations, details; `seconds` is left 0. On
/// failure x is the best strictly feasible iterate (if any) and duality_gap its ⟨X,Y⟩. The
/// Newton matrix is dense, from newton_matrix.
SdpResult SolvePrimalDual(const LmiBarrier& lmi, const Eigen::VectorXd& c,
                          const ScaledNewtonMatrix& newton_matrix, const SdpOptions& options,
                          const PrimalDualSettings& settings = {});
/// The same with the Newton matrix from lmi.ScaledHessian(), or from lmi.ScaledHessianSparse()
/// factorised by CHOLMOD when settings.linear_solver picks the sparse path for lmi's Hessian
/// structure (SdpLmiBarrier on a block-sparse SDP); lmi's thread count applies to the assembly.
SdpResult SolvePrimalDual(LmiBarrier& lmi, const Eigen::VectorXd& c, const SdpOptions& options,
                          const PrimalDualSettings& settings = {});

}  // namespace gyrosyn::solvers
