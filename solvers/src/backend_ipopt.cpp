// Backend "ipopt": the log-det barrier method, each centring an Ipopt solve (see barrier.h and
// ipopt_tnlp_internal.h), on the generic SdpLmiBarrier (SDPA data, after the presolve of
// sdp_presolve.h) or natively on the StructuredLmiBarrier of a structured problem (its Hessian
// from the per-block products: what synthesis uses). SdpOptions::backend_options are passed to
// Ipopt, except "phase1" (below); Ipopt's last return status is kept in
// SdpResult::backend_status and details["ipopt_status"].
//
// Phase I (backend option "phase1"): "primal-dual" (default) takes the primal-dual method's first
// strictly feasible iterate (PrimalDualSettings::stop_at_strictly_feasible) as the barrier
// method's start, at t = ν/⟨X,Y⟩, where it is nearly a barrier centre; "barrier" runs the barrier
// method's own phase I (min s subject to F(x) + s·I ≻ 0) with Ipopt centrings. On the default
// synthesis problem the barrier phase I took 60 of 146 Ipopt iterations; the primal-dual one
// takes 9 iterations and the whole solve 82. When the primal-dual method finds no strictly
// feasible iterate (an infeasible problem, or one without interior), the barrier phase I runs as
// before and certifies what it finds.
#include <algorithm>
#include <map>
#include <string>

#include "backends.h"
#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/primal_dual.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "sdp_presolve.h"

namespace gyrosyn::solvers::internal {
namespace {

class IpoptSdpSolver final : public SdpSolver {
 public:
  std::string name() const override { return "ipopt"; }
  bool available(std::string* /*why*/) const override { return true; }
  bool SolvesNatively(SdpProblemForm /*form*/) const override { return true; }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    return SolvePresolved(problem, options, [](const SdpProblem& p, const SdpOptions& o) {
      SdpLmiBarrier barrier(p);
      barrier.set_threads(o.threads);
      BarrierSettings settings;
      settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
      return Run(barrier, p.c, o, settings);
    });
  }

  SdpResult DoSolveStructured(const StructuredLmiProblem& problem,
                              const SdpOptions& options) const override {
    StructuredLmiBarrier barrier(problem);
    barrier.set_threads(options.threads);
    // The structured LMIs need no phase-I objective weight (as fast-barrier): 15% fewer
    // iterations on the synthesis problems.
    return Run(barrier, problem.c(), options, BarrierSettings{});
  }

 private:
  static SdpResult Run(LmiBarrier& barrier, const Eigen::VectorXd& c, const SdpOptions& options,
                       const BarrierSettings& settings_in) {
    BarrierSettings settings = settings_in;
    std::map<std::string, std::string> ipopt_options = options.backend_options;
    bool primal_dual_phase1 = true;
    if (const auto it = ipopt_options.find("phase1"); it != ipopt_options.end()) {
      if (it->second != "primal-dual" && it->second != "barrier") {
        return InvalidInput("backend option phase1: must be primal-dual or barrier, got '" +
                            it->second + "'");
      }
      primal_dual_phase1 = it->second == "primal-dual";
      ipopt_options.erase(it);
    }
    std::string error, linear_solver;
    if (!CheckIpoptOptions(ipopt_options, &error, &linear_solver)) return InvalidInput(error);
    SdpOptions o = options;
    o.backend_options = ipopt_options;
    Eigen::VectorXd start;
    int pd_iterations = 0;
    bool pd_start = false;
    if (primal_dual_phase1 && options.warm_start == nullptr) {
      PrimalDualSettings pd_settings;
      pd_settings.stop_at_strictly_feasible = true;
      SdpOptions pd_options = o;
      pd_options.verbose = false;
      const SdpResult pd = SolvePrimalDual(barrier, c, pd_options, pd_settings);
      if (pd.status == SdpStatus::kCancelled) return pd;
      pd_iterations = pd.iterations;
      o.max_iterations = std::max(1, options.max_iterations - pd_iterations);
      if (pd.x.size() == barrier.num_vars() && pd.duality_gap > 0.0) {
        start = pd.x;
        o.warm_start = &start;
        settings.initial_t = barrier.barrier_parameter() / pd.duality_gap;
        pd_start = true;
      }
    }
    std::unique_ptr<CenteringSolver> centering = MakeIpoptCentering(ipopt_options, options.verbose);
    SdpResult result = SolveBarrier(barrier, c, *centering, o, settings);
    std::string phase1;  // details["phase1"]; empty: the barrier phase I alone, as asked
    if (pd_start) {
      phase1 = "primal-dual, " + std::to_string(pd_iterations) +
               " iterations to the first strictly feasible iterate";
      result.details["phase1_iterations"] = std::to_string(pd_iterations);
    } else if (pd_iterations > 0) {
      phase1 = "primal-dual found no strictly feasible iterate in " +
               std::to_string(pd_iterations) + " iterations; the barrier method's phase I ran";
    }
    if (pd_start && EndedWithoutOptimum(result.status)) {
      // Not optimal from the primal-dual start (SDPLIB hinf5: from a start that close to the
      // boundary the answer's dual residual was 100): the barrier method from its own phase I,
      // the better answer kept.
      SdpOptions cold = options;
      cold.backend_options = ipopt_options;
      cold.max_iterations = std::max(1, o.max_iterations - result.iterations);
      SdpResult again = SolveBarrier(barrier, c, *centering, cold, settings_in);
      again.iterations += result.iterations;
      if (again.status == SdpStatus::kOptimal ||
          (IsSolved(again.status) &&
           (!IsSolved(result.status) ||
            WorstDimacsError(again.errors) < WorstDimacsError(result.errors))) ||
          (!IsSolved(result.status) && !IsSolved(again.status))) {
        result = again;
        phase1 =
            "the primal-dual start did not lead to an optimum; the barrier method's own "
            "phase I ran";
      } else {
        result.iterations = again.iterations;  // both runs count
      }
    }
    if (!result.backend_status.empty()) result.details["ipopt_status"] = result.backend_status;
    result.details["linear_solver"] = linear_solver;
    result.iterations += pd_iterations;
    if (!phase1.empty()) result.details["phase1"] = phase1;
    return result;
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver() { return std::make_unique<IpoptSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
