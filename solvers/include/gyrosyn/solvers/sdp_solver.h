// One interface, many SDP backends (ipopt, newton, csdp, sdpa, dsdp).
//
// Solve() is non-virtual: it validates the problem, checks availability, times the call and
// fills the common fields, then calls the backend's DoSolve(). Numerical outcomes are statuses,
// never exceptions; only programming errors (invalid problem) are reported as kError.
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

enum class SdpStatus {
  kNotRun,      ///< Solve was not called
  kOptimal,     ///< converged to the requested tolerance
  kInfeasible,  ///< no x with F(x) ⪰ 0 (phase I certificate or backend report)
  kUnbounded,   ///< cᵀx → −∞ over the feasible set
  kInaccurate,  ///< stopped with reduced accuracy (e.g. CSDP "partial success")
  kError,       ///< solver failure, iteration/time limit, unavailable backend, bad problem
  kCancelled,   ///< the cancel flag was raised
};
/// "not_run", "optimal", "infeasible", "unbounded", "inaccurate", "error", "cancelled".
std::string ToString(SdpStatus status);

struct SdpProgress {
  std::string phase;  ///< e.g. "phase1", "barrier"
  int iteration = 0;
  double objective = 0.0;
  double gap = 0.0;
};

struct SdpOptions {
  double tolerance = 1e-8;   ///< relative duality-gap target: gap ≤ tol·max(1, |cᵀx|)
  int max_iterations = 500;  ///< outer (barrier) or interior-point iterations
  double time_limit = 0.0;   ///< seconds, 0 = none
  bool verbose = false;      ///< print the backend's log to stderr
  const Eigen::VectorXd* warm_start = nullptr;  ///< strictly feasible x to start from, if any
  std::map<std::string, std::string> backend_options;  ///< e.g. Ipopt options "name" → "value"
  std::function<void(const SdpProgress&)> progress;    ///< called once per iteration if set
  const std::atomic<bool>* cancel = nullptr;           ///< polled once per iteration if set
};

/// DIMACS-style error measures (all relative, ≥ 0; NaN when a backend does not report them).
struct DimacsErrors {
  double primal_infeasibility = 0.0;  ///< ‖Σ tr(F_i Z) − c‖ / (1 + ‖c‖)
  double primal_cone = 0.0;           ///< max(0, −λ_min(Z)) / (1 + ‖c‖)
  double dual_infeasibility = 0.0;    ///< max(0, −λ_min(F(x))) / (1 + ‖F0‖)
  double gap = 0.0;                   ///< |cᵀx − tr(F0 Z)| / (1 + |cᵀx| + |tr(F0 Z)|)
};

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
  std::string BriefReport() const;
};

class SdpSolver {
 public:
  virtual ~SdpSolver() = default;
  SdpSolver(const SdpSolver&) = delete;
  SdpSolver& operator=(const SdpSolver&) = delete;

  /// Validates, times and dispatches to DoSolve(). Never throws for numerical trouble.
  SdpResult Solve(const SdpProblem& problem, const SdpOptions& options = {}) const;

  virtual std::string name() const = 0;
  /// False (with the reason in *why) when the backend cannot run here, e.g. program missing.
  virtual bool available(std::string* why = nullptr) const = 0;

 protected:
  SdpSolver() = default;
  virtual SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const = 0;
};

/// Names accepted by MakeSdpSolver: "ipopt", "newton", "csdp", "sdpa", "dsdp".
std::vector<std::string> SdpSolverNames();
/// Throws std::invalid_argument for an unknown name (listing the valid ones).
std::unique_ptr<SdpSolver> MakeSdpSolver(const std::string& name);

}  // namespace gyrosyn::solvers
