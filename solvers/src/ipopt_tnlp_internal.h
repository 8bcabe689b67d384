// Internal: the Ipopt TNLP of one barrier centring, minimise f(x) = t·cᵀx + φ(x) (no
// constraints, no bounds). Only Ipopt's public interface is used (IpTNLP.hpp,
// IpIpoptApplication.hpp; any Ipopt ≥ 3.11), and Ipopt headers stay out of the public headers.
//
// Giving Ipopt less to do: every Ipopt solve runs with the public option hessian_constant = yes
// and eval_h returns H0 = ∇²φ(x0), the Hessian the caller evaluated and factorised for its own
// exact decrement test at a point x0 (the last such point, possibly of an earlier centring:
// ∇²φ does not depend on t). Ipopt then factorises its step matrix once per solve (MUMPS, on the
// system BLAS) and its iterations are chord-Newton steps −H0⁻¹∇f(x) with its own line search:
// per iterate one gradient, no Hessian. eval_f returns false outside the cone (Ipopt then cuts
// the step back).
//
// The stopping test runs in intermediate_callback, at Ipopt's current iterate x (the point of
// the last gradient evaluation, checked against the objective value Ipopt reports): with
// g = t·c + ∇φ(x), λ̃ = √(gᵀH0⁻¹g) from the caller's factorisation and r = ‖x − x0‖_x0 =
// √((x − x0)ᵀH0(x − x0)), self-concordance gives ∇²φ(x) ⪰ (1 − r)²·H0 for r < 1, hence the
// Newton decrement at x is λ(x) ≤ λ̃/(1 − r). The callback stops Ipopt (User_Requested_Stop) once
// that bound is below the threshold, asks for a fresh Hessian when the chord steps stall (r too
// large, λ̃ not falling, or kRefreshSteps iterations without success), or stops when phase I's stop
// predicate accepted an evaluated point. The caller then tests the exact decrement at the new point
// (and accepts λ < kStagnationDecrement after kStagnationSteps fresh Hessians, as the native Newton
// centring does after as many Newton steps). Every callback catches all exceptions and returns
// false.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Dense>
#include <IpTNLP.hpp>

#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers::internal {

/// The Newton system H·d = rhs at one point, H symmetric (m × m, LOWER triangle used),
/// factorised once by Jacobi-equilibrated Cholesky with iterative refinement (SolveEquilibrated
/// in barrier_internal.h, the same linear algebra as the "newton" centring).
class DenseNewtonSystem {
 public:
  /// Factorises `lower` (kept as the system's matrix) and solves H·sol = rhs. Returns false
  /// (and holds no factorisation) if H is not numerically positive definite or the solution is
  /// not finite.
  bool FactorizeAndSolve(const Eigen::MatrixXd& lower, const Eigen::VectorXd& rhs,
                         Eigen::VectorXd* sol);
  /// Solves with the factorisation held. Requires valid().
  bool Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* sol) const;
  /// ‖v‖²_H = vᵀ H v with the matrix held. Requires valid().
  double SquaredNorm(const Eigen::VectorXd& v) const;
  /// The factorised matrix (lower triangle).
  const Eigen::MatrixXd& matrix() const { return matrix_; }
  bool valid() const { return valid_; }
  void Invalidate() { valid_ = false; }
  /// Number of Cholesky factorisations so far.
  int factorizations() const { return factorizations_; }

 private:
  Eigen::MatrixXd matrix_;  // the factorised matrix as given (lower triangle)
  Eigen::MatrixXd scaled_;  // D H D (lower triangle), D = diag(H)^−½
  Eigen::VectorXd scale_;   // D
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  bool valid_ = false;
  int factorizations_ = 0;
};

class CenteringTnlp final : public Ipopt::TNLP {
 public:
  /// Fresh Hessians (exact Newton systems) after which a decrement below kStagnationDecrement is
  /// accepted (late on the path the Hessian is ill-conditioned and the computed decrement stops
  /// falling; λ < 1 still gives a feasible corrected dual, which the driver checks). Same rule
  /// as "newton", whose every step has a fresh Hessian.
  static constexpr int kStagnationSteps = 6;
  static constexpr double kStagnationDecrement = 0.9;
  /// Chord iterations of one Ipopt solve after which the Hessian is refreshed.
  static constexpr int kRefreshSteps = 5;
  /// A chord step that lowers λ̃ by less than this factor stalls: refresh.
  static constexpr double kStallRatio = 0.9;

  /// Sets the data of the next solve: Ipopt's start (strictly feasible), the system holding
  /// H0 = ∇²φ(x0) (must outlive the solve) and its point x0, and the decrement threshold.
  void Setup(LmiBarrier* barrier, const Eigen::VectorXd* c, double t, double decrement_tolerance,
             const Eigen::VectorXd& start, const Eigen::VectorXd& hessian_point,
             const DenseNewtonSystem* system,
             const std::function<bool(const Eigen::VectorXd&)>* stop);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  /// Jacobi scaling of the variables, x̃_i = √(H0_ii)·x_i: Ipopt (and MUMPS) see the
  /// equilibrated H0, whose inertia is then read correctly late on the path (unequilibrated,
  /// MUMPS finds spurious negative pivots and Ipopt regularises by up to 1e6).
  bool get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling, Ipopt::Index n,
                              Ipopt::Number* x_scaling, bool& use_g_scaling, Ipopt::Index m,
                              Ipopt::Number* g_scaling) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  /// After the solve: the best strictly feasible point (the iterate the callback accepted, the
  /// point that satisfied the stop predicate, or the final iterate), and what happened.
  const Eigen::VectorXd& solution() const { return solution_; }
  bool centered() const { return centered_; }
  bool stopped() const { return stopped_; }
  bool refresh() const { return refresh_; }
  /// The bound λ̃/(1 − r) ≥ λ at solution() (NaN if never evaluated).
  double decrement() const { return decrement_; }
  /// Gradient t·c + ∇φ at solution() when centered() or refresh().
  const Eigen::VectorXd& gradient() const { return accepted_gradient_; }
  /// Ipopt iterations (chord steps) of the last solve.
  int iterations() const { return iterations_; }
  /// Gradient evaluations of the last solve (eval_h never evaluates: it returns H0).
  int gradient_evaluations() const { return gradient_evaluations_; }
  const std::string& error() const { return error_; }

 private:
  bool EvaluateGradient(const Ipopt::Number* x);

  LmiBarrier* barrier_ = nullptr;
  const Eigen::VectorXd* c_ = nullptr;
  const DenseNewtonSystem* system_ = nullptr;
  double t_ = 1.0;
  double decrement_tolerance_ = 0.0;
  const std::function<bool(const Eigen::VectorXd&)>* stop_ = nullptr;
  Eigen::VectorXd start_, hessian_point_, solution_, x_work_;
  double last_chord_ = 0.0;  // λ̃ at the previous iterate
  Eigen::VectorXd cached_x_, gradient_, accepted_gradient_, step_;
  double cached_f_ = 0.0;
  bool cache_valid_ = false;
  bool centered_ = false, stopped_ = false, refresh_ = false;
  double decrement_ = 0.0;
  int iterations_ = 0;
  int gradient_evaluations_ = 0;
  std::string error_;
};

}  // namespace gyrosyn::solvers::internal
