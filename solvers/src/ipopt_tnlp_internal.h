// Internal: the Ipopt TNLP of one barrier centring, minimise f(x) = t·cᵀx + φ(x) (no
// constraints, no bounds). Ipopt headers stay out of the public headers.
//
// eval_f returns false outside the cone (Ipopt then cuts the step back); eval_grad_f computes
// gradient and Hessian together and caches them for eval_h; intermediate_callback stops Ipopt
// (User_Requested_Stop) once the Newton decrement √(gᵀH⁻¹g) at the current iterate is below the
// threshold, or when phase I's stop predicate accepted an evaluated point. Every callback
// catches all exceptions and returns false.
#pragma once

#include <functional>
#include <string>

#include <Eigen/Dense>
#include <IpTNLP.hpp>

#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers::internal {

class CenteringTnlp final : public Ipopt::TNLP {
 public:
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

 private:
  bool EvaluateDerivatives(const Ipopt::Number* x);

  LmiBarrier* barrier_ = nullptr;
  const Eigen::VectorXd* c_ = nullptr;
  double t_ = 1.0;
  double decrement_tolerance_ = 0.0;
  const std::function<bool(const Eigen::VectorXd&)>* stop_ = nullptr;
  Eigen::VectorXd start_, solution_, x_work_;
  Eigen::VectorXd cached_x_, gradient_;
  Eigen::MatrixXd hessian_;
  bool cache_valid_ = false;
  bool centered_ = false, stopped_ = false;
  double decrement_ = 0.0;
  std::string error_;
  Eigen::VectorXd scale_;
  Eigen::MatrixXd scaled_;
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt_;
};

}  // namespace gyrosyn::solvers::internal
