// Internal: the Ipopt TNLP of one barrier centring, minimise f(x) = t·cᵀx + φ(x) (no
// constraints, no bounds), and the dense linear solver Ipopt uses for it. Ipopt headers stay
// out of the public headers.
//
// eval_f returns false outside the cone (Ipopt then cuts the step back); eval_grad_f computes
// gradient and Hessian together and caches them for eval_h. intermediate_callback factorises the
// Hessian H at Ipopt's current iterate (DenseNewtonSystem), computes the Newton decrement
// λ = √(gᵀH⁻¹g) and stops Ipopt (User_Requested_Stop) once λ is below the threshold (or, after
// kStagnationSteps iterations, below kStagnationDecrement, as the native Newton centring does),
// or when phase I's stop predicate accepted an evaluated point. Every callback catches all
// exceptions and returns false.
//
// With linear_solver = "custom" (the default of the "ipopt" backend) Ipopt solves its step
// equations with DenseAugSystemSolver, which recognises the Hessian the callback has just
// factorised and reuses that factorisation: one dense Cholesky per Ipopt iteration instead of
// the callback's plus MUMPS's (MUMPS on this dense matrix runs on the reference BLAS).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <IpTNLP.hpp>

#include "gyrosyn/solvers/barrier.h"
#include "ipopt_abi_internal.h"

namespace gyrosyn::solvers::internal {

/// The Newton system H·d = rhs at one centring iterate, H symmetric (m × m, LOWER triangle
/// used), factorised once by Jacobi-equilibrated Cholesky with iterative refinement
/// (SolveEquilibrated in barrier_internal.h, the same linear algebra as the "newton" centring)
/// and shared by the TNLP's decrement test and DenseAugSystemSolver.
class DenseNewtonSystem {
 public:
  /// Factorises `lower` and solves H·sol = rhs. Returns false (and holds no factorisation) if
  /// H is not numerically positive definite or the solution is not finite.
  bool FactorizeAndSolve(const Eigen::MatrixXd& lower, const Eigen::VectorXd& rhs,
                         Eigen::VectorXd* sol);
  /// Solves with the factorisation held. Requires valid().
  bool Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* sol) const;
  /// True if a factorisation is held and its matrix has exactly the lower triangle of `lower`.
  bool Holds(const Eigen::MatrixXd& lower) const;
  bool valid() const { return valid_; }
  void Invalidate() { valid_ = false; }
  /// Incremented by every FactorizeAndSolve call (successful or not).
  std::uint64_t generation() const { return generation_; }
  /// Number of Cholesky factorisations so far.
  int factorizations() const { return factorizations_; }

 private:
  Eigen::MatrixXd matrix_;  // the factorised matrix as given (lower triangle)
  Eigen::MatrixXd scaled_;  // D H D (lower triangle), D = diag(H)^−½
  Eigen::VectorXd scale_;   // D
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  bool valid_ = false;
  std::uint64_t generation_ = 0;
  int factorizations_ = 0;
};

/// Ipopt's augmented-system solver for problems without constraints: (W_factor·W + D_x + δ_x·I)
/// sol_x = rhs_x by dense Cholesky (DenseNewtonSystem). A matrix equal to the one the system
/// already holds is not factorised again. Reports inertia (0 negative eigenvalues iff the
/// Cholesky succeeded) so that Ipopt's inertia correction still works. Problems with
/// constraints are refused with SYMSOLVER_FATAL_ERROR.
class DenseAugSystemSolver final : public Ipopt::AugSystemSolver {
 public:
  /// `system` must outlive this object.
  explicit DenseAugSystemSolver(DenseNewtonSystem* system) : system_(system) {}

  bool InitializeImpl(const Ipopt::OptionsList& options, const std::string& prefix) override;
  Ipopt::ESymSolverStatus Solve(const Ipopt::SymMatrix* W, double W_factor,
                                const Ipopt::Vector* D_x, double delta_x, const Ipopt::Vector* D_s,
                                double delta_s, const Ipopt::Matrix* J_c, const Ipopt::Vector* D_c,
                                double delta_c, const Ipopt::Matrix* J_d, const Ipopt::Vector* D_d,
                                double delta_d, const Ipopt::Vector& rhs_x,
                                const Ipopt::Vector& rhs_s, const Ipopt::Vector& rhs_c,
                                const Ipopt::Vector& rhs_d, Ipopt::Vector& sol_x,
                                Ipopt::Vector& sol_s, Ipopt::Vector& sol_c, Ipopt::Vector& sol_d,
                                bool check_NegEVals, Ipopt::Index numberOfNegEVals) override;
  Ipopt::Index NumberOfNegEVals() const override { return negative_eigenvalues_; }
  bool ProvidesInertia() const override { return true; }
  bool IncreaseQuality() override { return false; }

  /// Solve calls so far, and how many of them factorised (the rest reused a factorisation).
  int solves() const { return solves_; }
  int factorizations() const { return factorizations_; }
  /// Calls that found the matrix not positive definite.
  int indefinite() const { return indefinite_; }
  /// Why the last call returned SYMSOLVER_FATAL_ERROR.
  const std::string& error() const { return error_; }

 private:
  // Identifies the matrix W_factor·W + D_x + δ_x·I of a call without reading its values.
  struct Key {
    const void* w = nullptr;
    Ipopt::TaggedObject::Tag w_tag = 0;
    double w_factor = 0.0;
    const void* d = nullptr;
    Ipopt::TaggedObject::Tag d_tag = 0;
    double delta = 0.0;
    std::uint64_t generation = 0;  // DenseNewtonSystem::generation() when the key was stored
    bool operator==(const Key& o) const {
      return w == o.w && w_tag == o.w_tag && w_factor == o.w_factor && d == o.d &&
             d_tag == o.d_tag && delta == o.delta && generation == o.generation;
    }
  };
  bool BuildMatrix(const Ipopt::SymMatrix* W, double W_factor, const Ipopt::Vector* D_x,
                   double delta_x, int n);

  DenseNewtonSystem* system_;
  Key key_;
  bool have_key_ = false;
  bool factorized_ = false;  // the matrix of key_ is positive definite and held by system_
  Ipopt::Index negative_eigenvalues_ = 0;
  Eigen::MatrixXd matrix_;
  Eigen::VectorXd rhs_, sol_, diagonal_;
  std::vector<Ipopt::Index> rows_, cols_;
  std::vector<Ipopt::Number> values_;
  int solves_ = 0;
  int factorizations_ = 0;
  int indefinite_ = 0;
  std::string error_;
};

class CenteringTnlp final : public Ipopt::TNLP {
 public:
  /// Centring iterations after which a decrement below kStagnationDecrement is accepted (late on
  /// the path the Hessian is ill-conditioned and the computed decrement stops falling; λ < 1
  /// still gives a feasible corrected dual, which the driver checks). Same rule as "newton".
  static constexpr int kStagnationSteps = 6;
  static constexpr double kStagnationDecrement = 0.9;

  /// `system` (the factorisation shared with DenseAugSystemSolver) must outlive this object.
  explicit CenteringTnlp(DenseNewtonSystem* system) : system_(system) {}

  /// Sets the data of the next solve; x is the (strictly feasible) start.
  void Setup(LmiBarrier* barrier, const Eigen::VectorXd* c, double t, double decrement_tolerance,
             const Eigen::VectorXd& x, const std::function<bool(const Eigen::VectorXd&)>* stop);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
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

  /// After the solve: the best strictly feasible point (the final iterate, or the point that
  /// satisfied the stop predicate), and what happened.
  const Eigen::VectorXd& solution() const { return solution_; }
  bool centered() const { return centered_; }
  bool stopped() const { return stopped_; }
  double decrement() const { return decrement_; }
  const std::string& error() const { return error_; }
  /// If centered(): the Newton step d = −H⁻¹(t·c + ∇φ) at solution(), computed from the
  /// factorisation the shared system held when the callback stopped Ipopt (see
  /// system_generation()).
  const Eigen::VectorXd& step() const { return step_; }
  std::uint64_t system_generation() const { return generation_at_stop_; }
  /// Hessian evaluations (with gradient) during the last solve.
  int hessian_evaluations() const { return hessian_evaluations_; }

 private:
  bool EvaluateDerivatives(const Ipopt::Number* x);

  DenseNewtonSystem* system_;
  LmiBarrier* barrier_ = nullptr;
  const Eigen::VectorXd* c_ = nullptr;
  double t_ = 1.0;
  double decrement_tolerance_ = 0.0;
  const std::function<bool(const Eigen::VectorXd&)>* stop_ = nullptr;
  Eigen::VectorXd start_, solution_, x_work_, x_current_;
  Eigen::VectorXd cached_x_, gradient_, step_, rhs_;
  Eigen::MatrixXd hessian_;
  bool cache_valid_ = false;
  bool centered_ = false, stopped_ = false;
  double decrement_ = 0.0;
  std::uint64_t generation_at_stop_ = 0;
  int hessian_evaluations_ = 0;
  std::string error_;
};

}  // namespace gyrosyn::solvers::internal
