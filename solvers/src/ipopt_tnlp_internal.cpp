// Ipopt centring for the barrier method (backend "ipopt"), through Ipopt's public interface only
// (see ipopt_tnlp_internal.h).
#include "ipopt_tnlp_internal.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <string>

#include <IpIpoptApplication.hpp>

#include "barrier_internal.h"

namespace gyrosyn::solvers {
namespace internal {

// ---------------------------------------------------------------------------------------------
// DenseNewtonSystem

bool DenseNewtonSystem::FactorizeAndSolve(const Eigen::MatrixXd& lower, const Eigen::VectorXd& rhs,
                                          Eigen::VectorXd* sol) {
  ++factorizations_;
  valid_ = false;
  matrix_ = lower;
  scaled_ = lower;
  if (!SolveEquilibrated(&scaled_, rhs, sol, &llt_, &scale_)) return false;
  valid_ = true;
  return true;
}

bool DenseNewtonSystem::Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* sol) const {
  assert(valid_);
  return SolveFactored(scaled_, llt_, scale_, rhs, sol);
}

double DenseNewtonSystem::SquaredNorm(const Eigen::VectorXd& v) const {
  assert(valid_);
  return v.dot(matrix_.selfadjointView<Eigen::Lower>() * v);
}

// ---------------------------------------------------------------------------------------------
// CenteringTnlp

void CenteringTnlp::Setup(LmiBarrier* barrier, const Eigen::VectorXd* c, double t,
                          double decrement_tolerance, const Eigen::VectorXd& start,
                          const Eigen::VectorXd& hessian_point, const DenseNewtonSystem* system,
                          const std::function<bool(const Eigen::VectorXd&)>* stop) {
  barrier_ = barrier;
  c_ = c;
  t_ = t;
  decrement_tolerance_ = decrement_tolerance;
  system_ = system;
  stop_ = stop != nullptr && *stop ? stop : nullptr;
  start_ = start;
  hessian_point_ = hessian_point;
  solution_ = start;
  last_chord_ = std::numeric_limits<double>::infinity();
  cache_valid_ = false;
  centered_ = stopped_ = refresh_ = false;
  decrement_ = std::nan("");
  iterations_ = 0;
  gradient_evaluations_ = 0;
  error_.clear();
}

bool CenteringTnlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                                 Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = barrier_->num_vars();
  m = 0;
  nnz_jac_g = 0;
  nnz_h_lag = n * (n + 1) / 2;
  index_style = C_STYLE;
  return true;
}

bool CenteringTnlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u,
                                    Ipopt::Index, Ipopt::Number*, Ipopt::Number*) {
  for (Ipopt::Index i = 0; i < n; ++i) {
    x_l[i] = -2e19;  // below nlp_lower_bound_inf: free
    x_u[i] = 2e19;
  }
  return true;
}

bool CenteringTnlp::get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling,
                                           Ipopt::Index n, Ipopt::Number* x_scaling,
                                           bool& use_g_scaling, Ipopt::Index, Ipopt::Number*) {
  obj_scaling = 1.0;
  use_g_scaling = false;
  use_x_scaling = system_ != nullptr && system_->valid() && system_->matrix().rows() == n;
  if (use_x_scaling) {
    const Eigen::MatrixXd& H0 = system_->matrix();
    for (Ipopt::Index i = 0; i < n; ++i) {
      const double h = H0(i, i);
      x_scaling[i] = h > 0.0 && std::isfinite(h) ? std::sqrt(h) : 1.0;
    }
  }
  return true;
}

bool CenteringTnlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool,
                                       Ipopt::Number*, Ipopt::Number*, Ipopt::Index, bool,
                                       Ipopt::Number*) {
  if (!init_x) return false;
  for (Ipopt::Index i = 0; i < n; ++i) x[i] = start_(i);
  return true;
}

bool CenteringTnlp::eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& obj) {
  try {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    double phi = 0.0;
    if (!barrier_->Evaluate(xv, 0.0, &phi, nullptr, nullptr)) return false;
    obj = t_ * c_->dot(xv) + phi;
    if (stop_ != nullptr && !stopped_) {
      x_work_ = xv;
      if ((*stop_)(x_work_)) {
        stopped_ = true;
        solution_ = x_work_;
      }
    }
    return std::isfinite(obj);
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  } catch (...) {
    error_ = "unknown exception in eval_f";
    return false;
  }
}

bool CenteringTnlp::EvaluateGradient(const Ipopt::Number* x) {
  const int n = barrier_->num_vars();
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  if (cache_valid_ && cached_x_ == xv) return true;
  double phi = 0.0;
  cache_valid_ = false;
  ++gradient_evaluations_;
  if (!barrier_->Evaluate(xv, 0.0, &phi, &gradient_, nullptr)) return false;
  gradient_.noalias() += t_ * *c_;
  cached_x_ = xv;
  cached_f_ = t_ * c_->dot(xv) + phi;
  cache_valid_ = true;
  return true;
}

bool CenteringTnlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool,
                                Ipopt::Number* grad_f) {
  try {
    if (!EvaluateGradient(x)) return false;
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = gradient_;
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  } catch (...) {
    error_ = "unknown exception in eval_grad_f";
    return false;
  }
}

bool CenteringTnlp::eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) {
  return true;
}

bool CenteringTnlp::eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                               Ipopt::Index*, Ipopt::Index*, Ipopt::Number*) {
  return true;
}

bool CenteringTnlp::eval_h(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number obj_factor,
                           Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index,
                           Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  try {
    Ipopt::Index k = 0;
    if (values == nullptr) {
      for (Ipopt::Index i = 0; i < n; ++i) {
        for (Ipopt::Index j = 0; j <= i; ++j, ++k) {
          iRow[k] = i;
          jCol[k] = j;
        }
      }
      return true;
    }
    // H0 = ∇²φ(x0) whatever x is: Ipopt runs with hessian_constant = yes (file comment).
    if (system_ == nullptr || !system_->valid()) return false;
    const Eigen::MatrixXd& H0 = system_->matrix();
    for (Ipopt::Index i = 0; i < n; ++i) {
      for (Ipopt::Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * H0(i, j);
    }
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  } catch (...) {
    error_ = "unknown exception in eval_h";
    return false;
  }
}

void CenteringTnlp::finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                                      const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                                      const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                                      const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  try {
    if (stopped_ || centered_ || refresh_) return;  // keep the point the callback accepted
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    double phi = 0.0;
    if (barrier_->Evaluate(xv, 0.0, &phi, nullptr, nullptr)) solution_ = xv;
  } catch (...) {
    error_ = "exception in finalize_solution";
  }
}

bool CenteringTnlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter,
                                          Ipopt::Number obj_value, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Index,
                                          const Ipopt::IpoptData*,
                                          Ipopt::IpoptCalculatedQuantities*) {
  try {
    iterations_ = std::max(iterations_, static_cast<int>(iter));
    if (stopped_) return false;
    if (mode != Ipopt::RegularMode) return true;  // restoration: its iterates are not ours
    // Ipopt's current iterate is the point of the last gradient evaluation (Ipopt evaluates
    // ∇f at an iterate before its convergence test, which calls back here); the objective it
    // reports confirms it. Otherwise skip the test for this iterate.
    if (!cache_valid_ || !system_->valid()) return true;
    if (!(std::abs(obj_value - cached_f_) <= 1e-12 * (1.0 + std::abs(cached_f_)))) return true;
    if (!system_->Solve(gradient_, &step_)) return true;
    const double lambda_chord = std::sqrt(std::abs(gradient_.dot(step_)));
    const double r = std::sqrt(std::max(0.0, system_->SquaredNorm(cached_x_ - hessian_point_)));
    const double bound =
        r < 1.0 ? lambda_chord / (1.0 - r) : std::numeric_limits<double>::infinity();
    decrement_ = bound;
    // Refresh once the chord steps stall or have done their work: λ̃ at the threshold (the
    // exact test will likely pass, the bound cannot certify it), or not falling.
    const bool stalled = iter > 0 && lambda_chord > kStallRatio * last_chord_;
    last_chord_ = lambda_chord;
    if (bound <= decrement_tolerance_) {
      centered_ = true;
    } else if (iter >= kRefreshSteps || (iter > 0 && lambda_chord <= decrement_tolerance_) ||
               stalled) {
      refresh_ = true;
    } else {
      return true;
    }
    solution_ = cached_x_;
    accepted_gradient_ = gradient_;
    return false;
  } catch (...) {
    error_ = "exception in intermediate_callback";
    return false;
  }
}

std::string ToString(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
    default:  // statuses of later Ipopt versions (e.g. 3.14's Maximum_WallTime_Exceeded)
      break;
  }
  return "Ipopt_Status_" + std::to_string(static_cast<int>(status));
}

namespace {

/// Ipopt 3.11 with MUMPS (Debian's build) is not thread-safe: two solves in different threads
/// crash inside MUMPS. Every call into Ipopt (create, initialise, optimise, destroy) holds this
/// process-wide lock, so concurrent callers (sweeps, the job service) are correct and their Ipopt
/// solves simply run one at a time. The native backends (newton, fast) need no lock.
std::mutex& IpoptMutex() {
  static std::mutex mutex;
  return mutex;
}

// Numeric values are recognised as integer or real; everything else is a string option.
bool SetOption(const Ipopt::SmartPtr<Ipopt::OptionsList>& opts, const std::string& name,
               const std::string& value) {
  char* end = nullptr;
  const long integer = std::strtol(value.c_str(), &end, 10);
  if (!value.empty() && *end == '\0' &&
      opts->SetIntegerValue(name, static_cast<Ipopt::Index>(integer))) {
    return true;
  }
  const double number = std::strtod(value.c_str(), &end);
  if (!value.empty() && *end == '\0' && opts->SetNumericValue(name, number)) return true;
  return opts->SetStringValue(name, value);
}

// Options the centring sets itself (the file comment of ipopt_tnlp_internal.h), then the user's.
Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeApplication(
    const std::map<std::string, std::string>& options, bool verbose, std::string* error) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(false);
  Ipopt::SmartPtr<Ipopt::OptionsList> opts = app->Options();
  opts->SetIntegerValue("print_level", verbose ? 5 : 0);
  opts->SetStringValue("sb", "yes");
  opts->SetStringValue("nlp_scaling_method", "user-scaling");  // get_scaling_parameters
  opts->SetNumericValue("tol", 1e-14);
  opts->SetNumericValue("acceptable_tol", 1e-14);
  opts->SetStringValue("hessian_approximation", "exact");
  opts->SetStringValue("hessian_constant", "yes");
  // Ipopt's linear algebra on the barrier Hessian, which is positive definite but badly
  // conditioned late on the path (all public options; a user's value overrides):
  //  - regularise like the centring's own Cholesky (1e-14·100^k of the equilibrated matrix, see
  //    get_scaling_parameters) instead of from 1e-4, which damps the steps to a crawl;
  //  - refine only while the residual ratio exceeds 1e-6 (the unscaled residual rarely reaches
  //    the default 1e-10 there; Ipopt would then "pretend singular" and regularise);
  //  - no pivoting in MUMPS (the matrix is positive definite: LDLᵀ without pivots is Cholesky,
  //    and spurious 2×2 pivots report negative eigenvalues);
  //  - MUMPS workspace 100% above its estimate instead of 1000% (allocating and touching the
  //    tenfold workspace on every solve cost as much system time as the factorisation).
  opts->SetNumericValue("first_hessian_perturbation", 1e-14);
  opts->SetNumericValue("residual_ratio_max", 1e-6);
  opts->SetNumericValue("mumps_pivtol", 0.0);
  opts->SetIntegerValue("mumps_mem_percent", 100);
  for (const auto& [name, value] : options) {
    if (name == "hessian_constant" || name == "hessian_approximation") {
      *error = "Ipopt option " + name +
               " is set by the centring (exact chord Hessian) and cannot "
               "be changed";
      return nullptr;
    }
    if (name == "linear_solver" && value == "custom") {
      *error =
          "Ipopt option linear_solver = custom is not supported (gyrosyn uses Ipopt's public "
          "interface only; use mumps or another linear solver Ipopt was built with)";
      return nullptr;
    }
    if (!SetOption(opts, name, value)) {
      *error = "invalid Ipopt option " + name + " = '" + value + "'";
      return nullptr;
    }
  }
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    *error = "Ipopt failed to initialise (invalid options?)";
    return nullptr;
  }
  return app;
}

class IpoptCentering final : public CenteringSolver {
 public:
  IpoptCentering(std::map<std::string, std::string> options, bool verbose)
      : options_(std::move(options)), verbose_(verbose) {}
  ~IpoptCentering() override {
    std::lock_guard<std::mutex> lock(IpoptMutex());
    app_ = nullptr;
    tnlp_ = nullptr;
  }

  std::string name() const override { return "ipopt"; }

  CenteringResult Center(LmiBarrier& barrier, const Eigen::VectorXd& c, double t,
                         double decrement_tolerance, int max_iterations, Eigen::VectorXd* x,
                         const std::function<bool(const Eigen::VectorXd&)>& stop) override {
    std::lock_guard<std::mutex> lock(IpoptMutex());
    CenteringResult result;
    system_valid_ = false;
    if (!EnsureApplication(&result.message)) {
      result.status = CenteringResult::Status::kFailed;
      return result;
    }
    // Divergence is judged against the start of the centring, not of each Ipopt solve.
    const double diverging = 1e12 * (1.0 + x->lpNorm<Eigen::Infinity>());
    const int n = barrier.num_vars();
    // The Hessian held from the last exact test (of this or an earlier centring on the same
    // barrier: ∇²φ does not depend on t) serves the chord steps until the test asks for a
    // fresh one.
    bool held = system_.valid() && held_barrier_ == &barrier && held_point_.size() == n;
    int exact_tests = 0;
    for (int round = 0;; ++round) {
      double phi = 0.0;
      if (!held) {
        // The exact Newton system at *x: the decrement test there, and H0 for Ipopt.
        if (!barrier.Evaluate(*x, 0.0, &phi, &gradient_, &hessian_)) {
          result.status = CenteringResult::Status::kFailed;
          result.message = "centring started outside the cone";
          return result;
        }
        gradient_.noalias() += t * c;
        held_barrier_ = &barrier;
        held_point_ = *x;
        held = system_.FactorizeAndSolve(hessian_, -gradient_, &step_);
        if (!held) {
          result.status = CenteringResult::Status::kFailed;
          result.message = "Newton system could not be factorised";
          return result;
        }
        ++exact_tests;
        const double lambda = std::sqrt(std::abs(gradient_.dot(step_)));
        result.decrement = lambda;
        if (!std::isfinite(lambda)) {
          result.status = CenteringResult::Status::kFailed;
          result.message = "Newton decrement is not finite";
          return result;
        }
        // The stagnation rule of the Newton centring, counted in exact Newton systems.
        const bool stagnated = exact_tests > CenteringTnlp::kStagnationSteps &&
                               lambda < CenteringTnlp::kStagnationDecrement;
        if (lambda <= decrement_tolerance || stagnated) {
          result.status = CenteringResult::Status::kCentered;
          chord_gradient_ = gradient_;
          system_valid_ = true;
          return result;
        }
      } else if (round == 0) {
        // The chord test at the start, with the held Hessian: λ ≤ λ̃/(1 − r).
        if (!barrier.Evaluate(*x, 0.0, &phi, &gradient_, nullptr)) {
          result.status = CenteringResult::Status::kFailed;
          result.message = "centring started outside the cone";
          return result;
        }
        gradient_.noalias() += t * c;
        if (system_.Solve(-gradient_, &step_)) {
          const double lambda_chord = std::sqrt(std::abs(gradient_.dot(step_)));
          const double r = std::sqrt(std::max(0.0, system_.SquaredNorm(*x - held_point_)));
          const double bound =
              r < 1.0 ? lambda_chord / (1.0 - r) : std::numeric_limits<double>::infinity();
          result.decrement = bound;
          if (bound <= decrement_tolerance) {
            result.status = CenteringResult::Status::kCentered;
            chord_gradient_ = gradient_;
            system_valid_ = true;
            return result;
          }
        }
      }
      const int budget = max_iterations - result.iterations;
      if (budget <= 0) {
        result.status = CenteringResult::Status::kFailed;
        result.message = "centring iteration limit reached";
        return result;
      }
      tnlp_->Setup(&barrier, &c, t, decrement_tolerance, *x, held_point_, &system_, &stop);
      app_->Options()->SetIntegerValue("max_iter", budget);
      app_->Options()->SetNumericValue("diverging_iterates_tol", diverging);
      // Ipopt's structure (n, nnz) is fixed between re-optimisations: set up again when the
      // barrier changes (phase I has one more variable).
      const bool same_problem = last_barrier_ == &barrier && last_n_ == n;
      Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
      try {
        status = same_problem ? app_->ReOptimizeTNLP(tnlp_) : app_->OptimizeTNLP(tnlp_);
      } catch (...) {
        // Ipopt's own exceptions are not std::exceptions; start afresh next time.
        last_barrier_ = nullptr;
        last_n_ = -1;
        result.status = CenteringResult::Status::kFailed;
        result.message = "Ipopt threw an exception";
        return result;
      }
      last_barrier_ = &barrier;
      last_n_ = n;
      result.backend_status = ToString(status);
      result.iterations += tnlp_->iterations();
      *x = tnlp_->solution();
      if (verbose_) {
        std::fprintf(stderr,
                     "[ipopt] centring round %d: %s, %d chord iterations, %d gradients, "
                     "decrement bound %.3g%s\n",
                     round, result.backend_status.c_str(), tnlp_->iterations(),
                     tnlp_->gradient_evaluations(), tnlp_->decrement(),
                     tnlp_->refresh() ? " (refresh)" : "");
      }
      if (tnlp_->stopped()) {
        result.status = CenteringResult::Status::kStopped;
        return result;
      }
      if (tnlp_->centered()) {
        result.status = CenteringResult::Status::kCentered;
        result.decrement = tnlp_->decrement();
        chord_gradient_ = tnlp_->gradient();
        system_valid_ = true;
        return result;
      }
      if (status == Ipopt::Diverging_Iterates) {
        result.status = CenteringResult::Status::kDiverging;
        result.message = "Ipopt: Diverging_Iterates";
        return result;
      }
      const bool ipopt_converged = status == Ipopt::Solve_Succeeded ||
                                   status == Ipopt::Solved_To_Acceptable_Level ||
                                   status == Ipopt::Search_Direction_Becomes_Too_Small;
      // A fresh Hessian at the new point (the exact test above decides), unless Ipopt made no
      // progress at all.
      if (tnlp_->refresh() || (ipopt_converged && tnlp_->iterations() > 0)) {
        held = false;
        continue;
      }
      result.status = CenteringResult::Status::kFailed;
      result.message = "Ipopt returned " + result.backend_status;
      if (!tnlp_->error().empty()) result.message += " (" + tnlp_->error() + ")";
      return result;
    }
  }

  bool LastNewtonSystem(const Eigen::VectorXd& c, Eigen::VectorXd* step,
                        Eigen::VectorXd* tangent) override {
    if (!system_valid_ || !system_.valid() || c.size() != chord_gradient_.size()) return false;
    if (!system_.Solve(-chord_gradient_, step)) return false;
    return system_.Solve(c, tangent);
  }

 private:
  bool EnsureApplication(std::string* error) {
    if (Ipopt::IsValid(app_)) return true;
    app_ = MakeApplication(options_, verbose_, error);
    if (!Ipopt::IsValid(app_)) return false;
    tnlp_ = new CenteringTnlp();
    return true;
  }

  std::map<std::string, std::string> options_;
  bool verbose_;
  DenseNewtonSystem system_;                  // the held Hessian H0 and its factorisation
  const LmiBarrier* held_barrier_ = nullptr;  // ... of this barrier
  Eigen::VectorXd held_point_;                // ... at this point
  bool system_valid_ = false;                 // system_ and chord_gradient_ give LastNewtonSystem
  Eigen::VectorXd gradient_, step_, chord_gradient_;
  Eigen::MatrixXd hessian_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  Ipopt::SmartPtr<CenteringTnlp> tnlp_;
  const LmiBarrier* last_barrier_ = nullptr;
  int last_n_ = -1;
};

}  // namespace
}  // namespace internal

std::unique_ptr<CenteringSolver> MakeIpoptCentering(
    const std::map<std::string, std::string>& ipopt_options, bool verbose) {
  return std::make_unique<internal::IpoptCentering>(ipopt_options, verbose);
}

bool CheckIpoptOptions(const std::map<std::string, std::string>& ipopt_options, std::string* error,
                       std::string* linear_solver) {
  std::lock_guard<std::mutex> lock(internal::IpoptMutex());
  std::string why;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
      internal::MakeApplication(ipopt_options, false, &why);
  if (!Ipopt::IsValid(app)) {
    if (error != nullptr) *error = why;
    return false;
  }
  if (linear_solver != nullptr) app->Options()->GetStringValue("linear_solver", *linear_solver, "");
  return true;
}

}  // namespace gyrosyn::solvers
