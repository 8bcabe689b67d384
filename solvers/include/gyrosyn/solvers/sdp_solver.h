// One interface, many SDP backends (the registry of names is solver_registry.h).
//
// Two problem forms (SdpProblemForm): the generic SdpProblem (SDPA data, sdp_problem.h) and the
// StructuredLmiProblem (matrix variables, structured_lmi.h), solved in the flat variable order
// of its ToSdp(). SdpSolver::Solve() is non-virtual: it validates problem and options, checks
// that the backend is available, times the call, fences exceptions and fills the common
// fields, then calls the backend's DoSolve(); a backend without a native structured method
// gets StructuredLmiProblem::ToSdp() from the default DoSolveStructured(). Numerical outcomes
// are statuses (SdpStatus), never exceptions.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/solvers/sdp_problem.h"

namespace gyrosyn::solvers {

class StructuredLmiProblem;  // structured_lmi.h

/// What a solve ended with. kOptimal and kInaccurate carry a solution x (IsSolved()).
enum class SdpStatus {
  kNotRun,      ///< Solve was not called
  kOptimal,     ///< converged to the requested tolerance, certificate checked
  kInfeasible,  ///< no x with F(x) ⪰ 0 (phase I certificate or backend report)
  kUnbounded,   ///< cᵀx → −∞ over the feasible set (recession direction or backend report)
  kInaccurate,  ///< a solution with reduced accuracy (e.g. CSDP "partial success")
  kIterationLimit,  ///< SdpOptions::max_iterations (or a backend's own limit) reached
  kTimeLimit,       ///< SdpOptions::time_limit reached
  kNumericalError,  ///< the method broke down (factorisation, line search, no progress, …)
  kUnavailable,     ///< the backend cannot run here (e.g. its program is not installed)
  kInvalidProblem,  ///< the problem or the options fail validation (message says which rule)
  kCancelled,       ///< SdpOptions::cancel was raised
};
/// "not_run", "optimal", "infeasible", "unbounded", "inaccurate", "iteration_limit",
/// "time_limit", "numerical_error", "unavailable", "invalid_problem", "cancelled".
std::string ToString(SdpStatus status);
/// The status class of the CLI/JSON contract (`gyrosyn sdp --json` "status"): the same names
/// for not_run, optimal, infeasible, unbounded, inaccurate and cancelled; "error" for the five
/// failure kinds (iteration/time limit, numerical error, unavailable, invalid problem).
std::string ToStatusClass(SdpStatus status);
/// kOptimal or kInaccurate: the result carries a (possibly less accurate) solution.
bool IsSolved(SdpStatus status);

/// The two problem forms a backend may accept.
enum class SdpProblemForm {
  kSdpa,  ///< SdpProblem: min cᵀx s.t. Σ x_i F_i − F0 ⪰ 0 (sparse coefficient matrices)
  kStructured,  ///< StructuredLmiProblem: matrix variables, blocks C + Σ He(P U Rᵀ)
};
/// "sdpa", "structured".
std::string ToString(SdpProblemForm form);

struct SdpProgress {
  int solve = 0;      ///< SdpOptions::solve_index of the reporting solve
  std::string phase;  ///< e.g. "phase1", "barrier", "primal-dual"
  int iteration = 0;
  double objective = 0.0;
  double gap = 0.0;
};

struct SdpOptions {
  double tolerance = 1e-8;   ///< relative duality-gap target, in [kMinTolerance, kMaxTolerance]
  int max_iterations = 500;  ///< outer (barrier) or interior-point iterations, ≥ 1
  double time_limit = 0.0;   ///< seconds, 0 = none (finite, ≥ 0)
  bool verbose = false;      ///< print the backend's log to stderr
  /// Threads for the Newton/Schur matrix assembly of the native backends (1 … kMaxThreads).
  /// The assembly has a fixed summation order: results are bit-identical for any count.
  int threads = 1;
  int solve_index = 0;  ///< copied into SdpProgress::solve (callers that run several solves)
  const Eigen::VectorXd* warm_start = nullptr;  ///< strictly feasible x to start from, if any
  std::map<std::string, std::string> backend_options;  ///< e.g. Ipopt options "name" → "value"
  std::function<void(const SdpProgress&)> progress;    ///< called once per iteration if set
  const std::atomic<bool>* cancel = nullptr;           ///< polled once per iteration if set

  /// A relative gap below 1e-14 is below what double precision resolves; one above 0.1 is no
  /// longer an approximate optimum ("optimal" at a 1e10 gap would be meaningless).
  static constexpr double kMinTolerance = 1e-14;
  static constexpr double kMaxTolerance = 0.1;
  static constexpr int kMaxThreads = 256;
  /// False (with the rule and value in *error) when a field is out of its range.
  bool IsValid(std::string* error) const;
};

/// DIMACS-style error measures (all relative, ≥ 0; NaN when a backend does not report them).
struct DimacsErrors {
  double primal_infeasibility = 0.0;  ///< ‖Σ tr(F_i Z) − c‖ / (1 + ‖c‖)
  double primal_cone = 0.0;           ///< max(0, −λ_min(Z)) / (1 + ‖c‖)
  double dual_infeasibility = 0.0;    ///< max(0, −λ_min(F(x))) / (1 + ‖F0‖)
  double gap = 0.0;                   ///< |cᵀx − tr(F0 Z)| / (1 + |cᵀx| + |tr(F0 Z)|)
};

/// Per-backend details as plain name → value text (no third-party types), e.g.
/// "ipopt_status" → "User_Requested_Stop", "csdp_return_code" → "3", "linear_solver" →
/// "dense", "phase1_iterations" → "12", "fallback" → why fast used its barrier method.
using SdpDetails = std::map<std::string, std::string>;

struct SdpResult {
  SdpStatus status = SdpStatus::kNotRun;
  std::string backend;          ///< backend name
  std::string backend_status;   ///< backend's own status text (e.g. Ipopt's, CSDP's return code)
  std::string message;          ///< human-readable explanation for non-optimal outcomes
  double objective = 0.0;       ///< cᵀx (SDPA convention)
  double dual_objective = 0.0;  ///< tr(F0 Z) where Z is the dual matrix (NaN if unknown)
  double duality_gap = 0.0;     ///< absolute gap reported by the method
  int iterations = 0;
  double seconds = 0.0;            ///< wall time of the solve only (no file I/O)
  Eigen::VectorXd x;               ///< primal variables (m), empty if unknown
  std::vector<Eigen::MatrixXd> Z;  ///< dual matrices per block (empty if unknown)
  DimacsErrors errors;
  SdpDetails details;  ///< per-backend details (see SdpDetails)
  std::string BriefReport() const;
};

class SdpSolver {
 public:
  virtual ~SdpSolver() = default;
  SdpSolver(const SdpSolver&) = delete;
  SdpSolver& operator=(const SdpSolver&) = delete;

  /// Validates, times and dispatches to DoSolve(). Never throws for numerical trouble or bad
  /// input: an invalid problem or options give kInvalidProblem, a missing backend kUnavailable.
  SdpResult Solve(const SdpProblem& problem, const SdpOptions& options = {}) const;
  /// The same for a structured problem (x in its flat variable order; Z per block).
  SdpResult Solve(const StructuredLmiProblem& problem, const SdpOptions& options = {}) const;

  virtual std::string name() const = 0;
  /// False (with the reason in *why) when the backend cannot run here, e.g. program missing.
  virtual bool available(std::string* why = nullptr) const = 0;
  /// Whether Solve() accepts problems of this form (natively or after conversion).
  virtual bool Supports(SdpProblemForm form) const;
  /// Whether this form is solved without conversion to SDPA data.
  virtual bool SolvesNatively(SdpProblemForm form) const;

 protected:
  SdpSolver() = default;
  virtual SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const = 0;
  /// Default: DoSolve(problem.ToSdp()).
  virtual SdpResult DoSolveStructured(const StructuredLmiProblem& problem,
                                      const SdpOptions& options) const;
};

}  // namespace gyrosyn::solvers
