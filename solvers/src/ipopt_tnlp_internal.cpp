// Ipopt centring for the barrier method (backend "ipopt").
#include "ipopt_tnlp_internal.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <mutex>
#include <string>

#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpIteratesVector.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLPAdapter.hpp>

#include "barrier_internal.h"

namespace gyrosyn::solvers {
namespace internal {

// ---------------------------------------------------------------------------------------------
// DenseNewtonSystem

bool DenseNewtonSystem::FactorizeAndSolve(const Eigen::MatrixXd& lower, const Eigen::VectorXd& rhs,
                                          Eigen::VectorXd* sol) {
  ++generation_;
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

bool DenseNewtonSystem::Holds(const Eigen::MatrixXd& lower) const {
  if (!valid_ || lower.rows() != matrix_.rows() || lower.cols() != matrix_.cols()) return false;
  const Eigen::Index n = matrix_.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    if (lower.col(j).tail(n - j) != matrix_.col(j).tail(n - j)) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// DenseAugSystemSolver

bool DenseAugSystemSolver::InitializeImpl(const Ipopt::OptionsList&, const std::string&) {
  have_key_ = false;
  factorized_ = false;
  negative_eigenvalues_ = 0;
  return true;
}

bool DenseAugSystemSolver::BuildMatrix(const Ipopt::SymMatrix* W, double W_factor,
                                       const Ipopt::Vector* D_x, double delta_x, int n) {
  matrix_.setZero(n, n);
  if (W != nullptr && W_factor != 0.0) {
    const Ipopt::Index nnz = Ipopt::TripletHelper::GetNumberEntries(*W);
    rows_.resize(static_cast<size_t>(nnz));
    cols_.resize(static_cast<size_t>(nnz));
    values_.resize(static_cast<size_t>(nnz));
    Ipopt::TripletHelper::FillRowCol(nnz, *W, rows_.data(), cols_.data());
    Ipopt::TripletHelper::FillValues(nnz, *W, values_.data());
    for (Ipopt::Index k = 0; k < nnz; ++k) {
      const Ipopt::Index i = rows_[k] - 1, j = cols_[k] - 1;  // 1-based triplets
      if (i < 0 || i >= n || j < 0 || j >= n) {
        error_ = "Hessian triplet (" + std::to_string(rows_[k]) + ", " + std::to_string(cols_[k]) +
                 ") outside 1.." + std::to_string(n);
        return false;
      }
      matrix_(std::max(i, j), std::min(i, j)) += W_factor * values_[k];
    }
  }
  if (D_x != nullptr) {
    diagonal_.resize(n);
    Ipopt::TripletHelper::FillValuesFromVector(n, *D_x, diagonal_.data());
    matrix_.diagonal() += diagonal_;
  }
  if (delta_x != 0.0) matrix_.diagonal().array() += delta_x;
  return true;
}

Ipopt::ESymSolverStatus DenseAugSystemSolver::Solve(
    const Ipopt::SymMatrix* W, double W_factor, const Ipopt::Vector* D_x, double delta_x,
    const Ipopt::Vector*, double, const Ipopt::Matrix* J_c, const Ipopt::Vector*, double,
    const Ipopt::Matrix* J_d, const Ipopt::Vector*, double, const Ipopt::Vector& rhs_x,
    const Ipopt::Vector& rhs_s, const Ipopt::Vector& rhs_c, const Ipopt::Vector& rhs_d,
    Ipopt::Vector& sol_x, Ipopt::Vector&, Ipopt::Vector&, Ipopt::Vector&, bool check_NegEVals,
    Ipopt::Index numberOfNegEVals) {
  try {
    ++solves_;
    const int n = rhs_x.Dim();
    if (rhs_s.Dim() != 0 || rhs_c.Dim() != 0 || rhs_d.Dim() != 0 ||
        (J_c != nullptr && J_c->NRows() != 0) || (J_d != nullptr && J_d->NRows() != 0)) {
      error_ = "the dense centring solver handles problems without constraints only";
      return Ipopt::SYMSOLVER_FATAL_ERROR;
    }
    rhs_.resize(n);
    Ipopt::TripletHelper::FillValuesFromVector(n, rhs_x, rhs_.data());
    Key key;
    key.w = W;
    key.w_tag = W != nullptr ? W->GetTag() : 0;
    key.w_factor = W_factor;
    key.d = D_x;
    key.d_tag = D_x != nullptr ? D_x->GetTag() : 0;
    key.delta = delta_x;
    key.generation = system_->generation();
    const auto singular = [&]() {
      ++indefinite_;
      negative_eigenvalues_ = numberOfNegEVals + 1;
      return check_NegEVals ? Ipopt::SYMSOLVER_WRONG_INERTIA : Ipopt::SYMSOLVER_SINGULAR;
    };
    if (!(have_key_ && key == key_)) {
      if (!BuildMatrix(W, W_factor, D_x, delta_x, n)) return Ipopt::SYMSOLVER_FATAL_ERROR;
      if (system_->Holds(matrix_)) {
        factorized_ = true;
        key_ = key;
        have_key_ = true;
      } else {
        ++factorizations_;
        factorized_ = system_->FactorizeAndSolve(matrix_, rhs_, &sol_);
        key.generation = system_->generation();
        key_ = key;
        have_key_ = true;
        if (!factorized_) return singular();
        negative_eigenvalues_ = 0;
        Ipopt::TripletHelper::PutValuesInVector(n, sol_.data(), sol_x);
        return Ipopt::SYMSOLVER_SUCCESS;
      }
    }
    if (!factorized_) return singular();
    negative_eigenvalues_ = 0;
    if (!system_->Solve(rhs_, &sol_)) return singular();
    Ipopt::TripletHelper::PutValuesInVector(n, sol_.data(), sol_x);
    return Ipopt::SYMSOLVER_SUCCESS;
  } catch (const std::exception& e) {
    error_ = e.what();
    return Ipopt::SYMSOLVER_FATAL_ERROR;
  } catch (...) {
    error_ = "unknown exception in the dense augmented-system solver";
    return Ipopt::SYMSOLVER_FATAL_ERROR;
  }
}

// ---------------------------------------------------------------------------------------------
// CenteringTnlp

void CenteringTnlp::Setup(LmiBarrier* barrier, const Eigen::VectorXd* c, double t,
                          double decrement_tolerance, const Eigen::VectorXd& x,
                          const std::function<bool(const Eigen::VectorXd&)>* stop) {
  barrier_ = barrier;
  c_ = c;
  t_ = t;
  decrement_tolerance_ = decrement_tolerance;
  stop_ = stop != nullptr && *stop ? stop : nullptr;
  start_ = x;
  solution_ = x;
  cache_valid_ = false;
  centered_ = stopped_ = false;
  decrement_ = std::nan("");
  generation_at_stop_ = 0;
  hessian_evaluations_ = 0;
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

bool CenteringTnlp::EvaluateDerivatives(const Ipopt::Number* x) {
  const int n = barrier_->num_vars();
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  if (cache_valid_ && cached_x_ == xv) return true;
  double phi = 0.0;
  cache_valid_ = false;
  ++hessian_evaluations_;
  if (!barrier_->Evaluate(xv, 0.0, &phi, &gradient_, &hessian_)) return false;
  gradient_.noalias() += t_ * *c_;
  cached_x_ = xv;
  cache_valid_ = true;
  return true;
}

bool CenteringTnlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool,
                                Ipopt::Number* grad_f) {
  try {
    if (!EvaluateDerivatives(x)) return false;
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

bool CenteringTnlp::eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor,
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
    if (!EvaluateDerivatives(x)) return false;
    for (Ipopt::Index i = 0; i < n; ++i) {
      for (Ipopt::Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * hessian_(i, j);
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
    if (stopped_ || centered_) return;  // keep the point the callback accepted
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    double phi = 0.0;
    if (barrier_->Evaluate(xv, 0.0, &phi, nullptr, nullptr)) solution_ = xv;
  } catch (...) {
    error_ = "exception in finalize_solution";
  }
}

bool CenteringTnlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Index,
                                          const Ipopt::IpoptData* ip_data,
                                          Ipopt::IpoptCalculatedQuantities*) {
  try {
    if (stopped_) return false;
    if (mode != Ipopt::RegularMode) return true;  // restoration: its iterates are not ours
    // Ipopt's current iterate (no fixed variables and no scaling: its x is ours); the
    // derivatives there are usually cached already (Ipopt evaluated W and ∇f for this iterate).
    const int n = barrier_->num_vars();
    bool have_point = false;
    if (ip_data != nullptr && Ipopt::IsValid(ip_data->curr())) {
      const Ipopt::SmartPtr<const Ipopt::Vector> x = ip_data->curr()->x();
      if (Ipopt::IsValid(x) && x->Dim() == n) {
        x_current_.resize(n);
        Ipopt::TripletHelper::FillValuesFromVector(n, *x, x_current_.data());
        have_point = EvaluateDerivatives(x_current_.data());
      }
    }
    if (!have_point && !cache_valid_) return true;
    rhs_ = -gradient_;
    if (!system_->FactorizeAndSolve(hessian_, rhs_, &step_)) {
      decrement_ = std::nan("");
      return true;
    }
    decrement_ = std::sqrt(std::abs(gradient_.dot(step_)));
    const bool stagnated = iter >= kStagnationSteps && decrement_ < kStagnationDecrement;
    if (decrement_ <= decrement_tolerance_ || stagnated) {
      centered_ = true;
      solution_ = cached_x_;
      generation_at_stop_ = system_->generation();
      return false;
    }
    return true;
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
  }
  return "Unknown_Ipopt_Status_" + std::to_string(static_cast<int>(status));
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

class IpoptCentering final : public CenteringSolver {
 public:
  IpoptCentering(std::map<std::string, std::string> options, bool verbose)
      : options_(std::move(options)), verbose_(verbose) {}
  ~IpoptCentering() override {
    std::lock_guard<std::mutex> lock(IpoptMutex());
    nlp_ = nullptr;
    app_ = nullptr;
    tnlp_ = nullptr;
    aug_solver_ = nullptr;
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
    tnlp_->Setup(&barrier, &c, t, decrement_tolerance, *x, &stop);
    const int factorizations_before = system_.factorizations();
    const int aug_factorizations_before = aug_solver_->factorizations();
    const int indefinite_before = aug_solver_->indefinite();
    const int solves_before = aug_solver_->solves();
    app_->Options()->SetIntegerValue("max_iter", max_iterations);
    app_->Options()->SetNumericValue("diverging_iterates_tol",
                                     1e12 * (1.0 + x->lpNorm<Eigen::Infinity>()));
    // Ipopt's structure (n, nnz) is fixed between re-optimisations: set up again when the
    // barrier changes (phase I has one more variable).
    const bool same_problem = last_barrier_ == &barrier && last_n_ == barrier.num_vars();
    Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
    try {
      if (dense_) {
        if (same_problem && Ipopt::IsValid(nlp_)) {
          status = app_->ReOptimizeNLP(nlp_);
        } else {
          nlp_ = new Ipopt::TNLPAdapter(Ipopt::GetRawPtr(tnlp_), Ipopt::ConstPtr(app_->Jnlst()));
          Ipopt::SmartPtr<Ipopt::AlgorithmBuilder> builder =
              new Ipopt::AlgorithmBuilder(Ipopt::GetRawPtr(aug_solver_));
          status = app_->OptimizeNLP(nlp_, builder);
        }
      } else if (same_problem) {
        status = app_->ReOptimizeTNLP(tnlp_);
      } else {
        status = app_->OptimizeTNLP(tnlp_);
      }
    } catch (...) {
      // Ipopt's own exceptions (e.g. a re-optimisation after a failed set-up) are not
      // std::exceptions; start afresh next time.
      nlp_ = nullptr;
      last_barrier_ = nullptr;
      last_n_ = -1;
      result.status = CenteringResult::Status::kFailed;
      result.message = "Ipopt threw an exception";
      return result;
    }
    last_barrier_ = &barrier;
    last_n_ = barrier.num_vars();
    result.backend_status = ToString(status);
    if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app_->Statistics(); IsValid(stats)) {
      result.iterations = stats->IterationCount();
    }
    result.decrement = tnlp_->decrement();
    *x = tnlp_->solution();
    if (verbose_) {
      std::fprintf(stderr,
                   "[ipopt] centring: %s, %d iterations, %d Hessian evaluations, %d Cholesky "
                   "factorisations (%d by the linear solver, %d indefinite), %d linear solves\n",
                   result.backend_status.c_str(), result.iterations, tnlp_->hessian_evaluations(),
                   system_.factorizations() - factorizations_before,
                   aug_solver_->factorizations() - aug_factorizations_before,
                   aug_solver_->indefinite() - indefinite_before,
                   aug_solver_->solves() - solves_before);
    }
    if (tnlp_->stopped()) {
      result.status = CenteringResult::Status::kStopped;
    } else if (tnlp_->centered()) {
      result.status = CenteringResult::Status::kCentered;
      system_valid_ = system_.valid() && system_.generation() == tnlp_->system_generation();
    } else if (status == Ipopt::Diverging_Iterates) {
      result.status = CenteringResult::Status::kDiverging;
      result.message = "Ipopt: Diverging_Iterates";
    } else if ((status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level ||
                status == Ipopt::Search_Direction_Becomes_Too_Small) &&
               tnlp_->decrement() <= std::max(decrement_tolerance, 0.5)) {
      result.status = CenteringResult::Status::kCentered;
    } else {
      result.status = CenteringResult::Status::kFailed;
      result.message = "Ipopt returned " + result.backend_status;
      if (!tnlp_->error().empty()) result.message += " (" + tnlp_->error() + ")";
      if (dense_ && !aug_solver_->error().empty())
        result.message += " (" + aug_solver_->error() + ")";
    }
    return result;
  }

  bool LastNewtonSystem(const Eigen::VectorXd& c, Eigen::VectorXd* step,
                        Eigen::VectorXd* tangent) override {
    if (!system_valid_ || c.size() != tnlp_->step().size()) return false;
    if (!system_.valid() || system_.generation() != tnlp_->system_generation()) return false;
    *step = tnlp_->step();
    return system_.Solve(c, tangent);
  }

 private:
  bool EnsureApplication(std::string* error) {
    if (Ipopt::IsValid(app_)) return true;
    app_ = IpoptApplicationFactory();
    app_->RethrowNonIpoptException(false);
    Ipopt::SmartPtr<Ipopt::OptionsList> opts = app_->Options();
    opts->SetIntegerValue("print_level", verbose_ ? 5 : 0);
    opts->SetStringValue("sb", "yes");
    opts->SetStringValue("nlp_scaling_method", "none");
    opts->SetNumericValue("tol", 1e-14);
    opts->SetNumericValue("acceptable_tol", 1e-14);
    opts->SetStringValue("hessian_approximation", "exact");
    // The dense Cholesky of DenseAugSystemSolver (see ipopt_tnlp_internal.h); the option
    // linear_solver = mumps selects Ipopt's own MUMPS path instead.
    const auto chosen = options_.find("linear_solver");
    if (chosen == options_.end() || chosen->second == "custom") {
      opts->SetStringValue("linear_solver", "custom");
      // DenseAugSystemSolver already refines its solutions against the equilibrated Hessian.
      // Ipopt's own refinement tests the unscaled residual, which for this badly scaled matrix
      // late on the path rarely reaches its default 1e-10: it then refines in vain and may
      // "pretend singular" and add δ_x·I (δ_x ≥ 1e-4), which spoils the step (control5: 86
      // instead of 60 iterations). So no compulsory refinement step and Ipopt refines only when
      // its residual ratio exceeds 1e-6; the singularity test (1e-5, Ipopt's default) stays, as
      // the ill-conditioned hinf problems need its regularised steps (without it, hinf6 ends
      // in a failed centring at t ≈ 50).
      opts->SetIntegerValue("min_refinement_steps", 0);
      opts->SetNumericValue("residual_ratio_max", 1e-6);
    }
    for (const auto& [name, value] : options_) {
      if (!SetOption(opts, name, value)) {
        *error = "invalid Ipopt option " + name + " = '" + value + "'";
        app_ = nullptr;
        return false;
      }
    }
    if (app_->Initialize() != Ipopt::Solve_Succeeded) {
      *error = "Ipopt failed to initialise";
      app_ = nullptr;
      return false;
    }
    std::string linear_solver;
    opts->GetStringValue("linear_solver", linear_solver, "");
    dense_ = linear_solver == "custom";
    tnlp_ = new CenteringTnlp(&system_);
    aug_solver_ = new DenseAugSystemSolver(&system_);
    return true;
  }

  // Numeric values are recognised as integer or real; everything else is a string option.
  static bool SetOption(const Ipopt::SmartPtr<Ipopt::OptionsList>& opts, const std::string& name,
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

  std::map<std::string, std::string> options_;
  bool verbose_;
  // Declared before the Ipopt objects that point to it, so that it is destroyed after them.
  DenseNewtonSystem system_;
  bool system_valid_ = false;  // system_ holds H at the x the last Center() returned
  bool dense_ = true;          // linear_solver = custom (DenseAugSystemSolver)
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  Ipopt::SmartPtr<CenteringTnlp> tnlp_;
  Ipopt::SmartPtr<DenseAugSystemSolver> aug_solver_;
  Ipopt::SmartPtr<Ipopt::NLP> nlp_;
  const LmiBarrier* last_barrier_ = nullptr;
  int last_n_ = -1;
};

}  // namespace
}  // namespace internal

std::unique_ptr<CenteringSolver> MakeIpoptCentering(
    const std::map<std::string, std::string>& ipopt_options, bool verbose) {
  return std::make_unique<internal::IpoptCentering>(ipopt_options, verbose);
}

}  // namespace gyrosyn::solvers
