// Backends "fast" and "fast-barrier".
//
// "fast": the primal-dual Nesterov–Todd predictor-corrector of primal_dual.h on the Newton
// (Schur-complement) matrix of the barrier — StructuredLmiBarrier::ScaledHessian for a
// structured problem, SdpLmiBarrier::ScaledHessian[Sparse] for SDPA data (dense Cholesky, or
// CHOLMOD when the Hessian structure is sparse). The primal-dual method cannot certify
// infeasibility or unboundedness: when it does not converge, the barrier method with the Newton
// centring takes over, warm-started from its best strictly feasible iterate (then from its own
// start if that ends without a certified optimum); details["fallback"] says why. A fallback
// answer whose certificate's worst DIMACS error exceeds 1e-4 is reported inaccurate.
// "fast-barrier": that barrier method alone.
//
// Backend option: "linear_solver" = "auto" | "dense" | "sparse" (NewtonLinearSolver), for the
// primal-dual Newton matrix and the barrier's Newton systems alike.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "backends.h"
#include "gyrosyn/solvers/primal_dual.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "sdp_presolve.h"

namespace gyrosyn::solvers::internal {
namespace {

using Clock = std::chrono::steady_clock;

SdpResult SolveBarrierOnly(LmiBarrier& barrier, const Eigen::VectorXd& c, const SdpOptions& options,
                           const BarrierSettings& settings) {
  std::unique_ptr<CenteringSolver> centering = MakeNewtonCentering(settings.linear_solver);
  return SolveBarrier(barrier, c, *centering, options, settings);
}

// A fallback answer is called optimal only if its certificate's worst DIMACS error is at most
// this: the barrier method's own stopping rule trusts its centring, which a warm start from a
// stalled primal-dual iterate may not give (SDPLIB hinf5: "converged" 0.2 above the optimum's
// neighbourhood with a dual residual of 6.6e-5 and a relative gap of 2.9e-4; CSDP reports it
// solved to reduced accuracy as well). 1e-4, not tighter: the warm fallback's answer on SDPLIB
// control6 (objective within 4e-7 of SDPLIB's) has a primal DIMACS error of 1.5e-5, and the cold
// run that would improve it takes 4.6 times as long.
constexpr double kFallbackCertificate = 1e-4;

SdpResult SolveFast(LmiBarrier& barrier, const Eigen::VectorXd& c, const SdpOptions& options,
                    const BarrierSettings& settings) {
  const Clock::time_point start = Clock::now();
  PrimalDualSettings pd_settings;
  pd_settings.linear_solver = settings.linear_solver;
  SdpResult pd = SolvePrimalDual(barrier, c, options, pd_settings);
  if (pd.status == SdpStatus::kOptimal || pd.status == SdpStatus::kCancelled ||
      pd.status == SdpStatus::kInvalidProblem || pd.status == SdpStatus::kTimeLimit ||
      pd.iterations >= options.max_iterations) {
    return pd;  // nothing left to fall back with (or no reason to)
  }
  // Fallback: the barrier method, from the best strictly feasible primal-dual iterate (if any;
  // SolveBarrier runs phase I from a start that is not strictly feasible).
  SdpOptions fallback = options;
  fallback.max_iterations = options.max_iterations - pd.iterations;  // one budget for both
  const Eigen::VectorXd pd_x = pd.x;
  BarrierSettings barrier_settings = settings;
  if (pd_x.size() == barrier.num_vars()) {
    fallback.warm_start = &pd_x;
    // The iterate is near the central path: nearly the barrier centre for t = ν/⟨X,Y⟩.
    if (pd.duality_gap > 0.0)
      barrier_settings.initial_t = barrier.barrier_parameter() / pd.duality_gap;
  }
  if (options.time_limit > 0.0) {
    const double used = std::chrono::duration<double>(Clock::now() - start).count();
    fallback.time_limit = std::max(options.time_limit - used, 1e-3);
  }
  SdpResult result = SolveBarrierOnly(barrier, c, fallback, barrier_settings);
  const bool weak_optimum = result.status == SdpStatus::kOptimal &&
                            WorstDimacsError(result.errors) > kFallbackCertificate;
  if (fallback.warm_start != nullptr && (EndedWithoutOptimum(result.status) || weak_optimum)) {
    // The warm start did not lead to a certified optimum (e.g. a primal-dual iterate too close
    // to the boundary for the barrier's Newton systems, or too far from the central path): the
    // barrier method from its own start. A weak "optimum" is replaced only by a better one.
    SdpOptions cold = fallback;
    cold.warm_start = options.warm_start;
    cold.max_iterations = fallback.max_iterations - result.iterations;
    if (cold.max_iterations > 0) {
      SdpResult again = SolveBarrierOnly(barrier, c, cold, settings);
      again.iterations += result.iterations;
      const bool better = weak_optimum
                              ? IsSolved(again.status) &&
                                    WorstDimacsError(again.errors) < WorstDimacsError(result.errors)
                              : again.status == SdpStatus::kOptimal || !IsSolved(result.status);
      if (better) {
        result = again;
      } else {
        result.iterations = again.iterations;  // both runs count
      }
    }
  }
  if (result.status == SdpStatus::kOptimal &&
      WorstDimacsError(result.errors) > kFallbackCertificate) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "the barrier fallback reached its gap target, but its certificate's worst DIMACS "
           "error "
        << WorstDimacsError(result.errors) << " exceeds " << kFallbackCertificate;
    result.status = SdpStatus::kInaccurate;
    result.message = result.message.empty() ? msg.str() : result.message + "; " + msg.str();
  }
  result.iterations += pd.iterations;
  bool kept_primal_dual = false;
  // A fallback that ends without an optimum may end farther from it than the primal-dual
  // method's best iterate (SDPLIB gpp100: its Newton systems are singular near the optimum
  // too). Then that iterate and its dual matrix are the answer, with their own errors.
  if (EndedWithoutOptimum(result.status) && pd.x.size() == barrier.num_vars() && !pd.Z.empty() &&
      WorstDimacsError(pd.errors) < WorstDimacsError(result.errors)) {
    const std::string barrier_message = result.message;
    const int iterations = result.iterations;
    result = pd;
    result.status = SdpStatus::kInaccurate;
    result.iterations = iterations;
    result.message = pd.message + "; the barrier method ended farther from the optimum (" +
                     barrier_message + "): the best primal-dual iterate is returned";
    kept_primal_dual = true;
  }
  result.details["method"] = "primal-dual, then barrier";
  result.details["fallback"] =
      pd.message + (kept_primal_dual ? "; barrier method tried, its answer not kept"
                                     : "; barrier method used instead");
  result.details["primal_dual_iterations"] = std::to_string(pd.iterations);
  result.details["primal_dual_status"] = ToString(pd.status);
  if (pd.details.count("linear_solver")) {
    result.details["primal_dual_linear_solver"] = pd.details.at("linear_solver");
  }
  return result;
}

// Shared by both backends: `primal_dual` selects fast.
class NativeSdpSolver final : public SdpSolver {
 public:
  explicit NativeSdpSolver(bool primal_dual) : primal_dual_(primal_dual) {}
  std::string name() const override { return primal_dual_ ? "fast" : "fast-barrier"; }
  bool available(std::string* /*why*/) const override { return true; }
  bool SolvesNatively(SdpProblemForm /*form*/) const override { return true; }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    BarrierSettings settings;
    std::string error;
    if (!NewtonLinearSolverOption(options, &settings.linear_solver, &error)) {
      return InvalidInput(error);
    }
    settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
    return SolvePresolved(problem, options, [&](const SdpProblem& p, const SdpOptions& o) {
      SdpLmiBarrier barrier(p);
      barrier.set_threads(o.threads);
      return Run(barrier, p.c, o, settings);
    });
  }

  SdpResult DoSolveStructured(const StructuredLmiProblem& problem,
                              const SdpOptions& options) const override {
    BarrierSettings settings;  // the structured LMIs need no phase-I objective weight
    std::string error;
    if (!NewtonLinearSolverOption(options, &settings.linear_solver, &error)) {
      return InvalidInput(error);
    }
    StructuredLmiBarrier barrier(problem);
    barrier.set_threads(options.threads);
    return Run(barrier, problem.c(), options, settings);
  }

 private:
  SdpResult Run(LmiBarrier& barrier, const Eigen::VectorXd& c, const SdpOptions& options,
                const BarrierSettings& settings) const {
    return primal_dual_ ? SolveFast(barrier, c, options, settings)
                        : SolveBarrierOnly(barrier, c, options, settings);
  }

  bool primal_dual_;
};

}  // namespace

double WorstDimacsError(const DimacsErrors& e) {
  double worst = 0.0;
  for (double x : {e.primal_infeasibility, e.primal_cone, e.dual_infeasibility, e.gap}) {
    if (std::isnan(x)) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, x);
  }
  return worst;
}

std::unique_ptr<SdpSolver> MakeFastSdpSolver() { return std::make_unique<NativeSdpSolver>(true); }
std::unique_ptr<SdpSolver> MakeFastBarrierSdpSolver() {
  return std::make_unique<NativeSdpSolver>(false);
}

}  // namespace gyrosyn::solvers::internal
