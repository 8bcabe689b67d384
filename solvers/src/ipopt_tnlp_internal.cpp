// Ipopt centring for the barrier method (backend "ipopt").
#include "ipopt_tnlp_internal.h"

#include <cmath>
#include <cstdlib>
#include <exception>
#include <map>
#include <mutex>
#include <string>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

namespace gyrosyn::solvers {
namespace internal {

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
    if (stopped_) return;  // keep the point that satisfied the stop predicate
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    double phi = 0.0;
    if (barrier_->Evaluate(xv, 0.0, &phi, nullptr, nullptr)) solution_ = xv;
  } catch (...) {
    error_ = "exception in finalize_solution";
  }
}

bool CenteringTnlp::intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                          Ipopt::Number, Ipopt::Index, const Ipopt::IpoptData*,
                                          Ipopt::IpoptCalculatedQuantities*) {
  try {
    if (stopped_) return false;
    // The current iterate is the last point whose gradient was evaluated (the cache).
    if (!cache_valid_) return true;
    // Equilibrated (D H D, D = diag(H)^−½) LDLT: H is badly scaled late on the path.
    const int n = barrier_->num_vars();
    scale_ = hessian_.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    scaled_ = hessian_.triangularView<Eigen::Lower>();
    scaled_ = scale_.asDiagonal() * scaled_ * scale_.asDiagonal();
    ldlt_.compute(scaled_);
    if (ldlt_.info() != Eigen::Success) return true;
    const Eigen::VectorXd sg = gradient_.cwiseProduct(scale_);
    decrement_ = std::sqrt(std::abs(sg.dot(ldlt_.solve(sg))));
    (void)n;
    if (decrement_ <= decrement_tolerance_) {
      centered_ = true;
      solution_ = cached_x_;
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
    tnlp_ = nullptr;
    app_ = nullptr;
  }

  std::string name() const override { return "ipopt"; }

  CenteringResult Center(LmiBarrier& barrier, const Eigen::VectorXd& c, double t,
                         double decrement_tolerance, int max_iterations, Eigen::VectorXd* x,
                         const std::function<bool(const Eigen::VectorXd&)>& stop) override {
    std::lock_guard<std::mutex> lock(IpoptMutex());
    CenteringResult result;
    if (!EnsureApplication(&result.message)) {
      result.status = CenteringResult::Status::kFailed;
      return result;
    }
    tnlp_->Setup(&barrier, &c, t, decrement_tolerance, *x, &stop);
    app_->Options()->SetIntegerValue("max_iter", max_iterations);
    app_->Options()->SetNumericValue("diverging_iterates_tol",
                                     1e12 * (1.0 + x->lpNorm<Eigen::Infinity>()));
    // Ipopt's structure (n, nnz) is fixed between ReOptimizeTNLP calls: re-set up when the
    // barrier changes (phase I has one more variable).
    Ipopt::ApplicationReturnStatus status;
    if (last_barrier_ == &barrier && last_n_ == barrier.num_vars()) {
      status = app_->ReOptimizeTNLP(tnlp_);
    } else {
      status = app_->OptimizeTNLP(tnlp_);
      last_barrier_ = &barrier;
      last_n_ = barrier.num_vars();
    }
    result.backend_status = ToString(status);
    if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app_->Statistics(); IsValid(stats)) {
      result.iterations = stats->IterationCount();
    }
    result.decrement = tnlp_->decrement();
    *x = tnlp_->solution();
    if (tnlp_->stopped()) {
      result.status = CenteringResult::Status::kStopped;
    } else if (tnlp_->centered()) {
      result.status = CenteringResult::Status::kCentered;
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
    }
    return result;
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
    tnlp_ = new CenteringTnlp();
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

}  // namespace gyrosyn::solvers
