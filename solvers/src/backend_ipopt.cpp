// Backend "ipopt": the log-det barrier method, each centring an Ipopt solve (see barrier.h and
// ipopt_tnlp_internal.h), on the generic SdpLmiBarrier (SDPA data, after the presolve of
// sdp_presolve.h) or natively on the StructuredLmiBarrier of a structured problem (its Hessian
// from the per-block products: what synthesis uses). SdpOptions::backend_options are passed to
// Ipopt; Ipopt's last return status is kept in SdpResult::backend_status and
// details["ipopt_status"].
#include "backends.h"
#include "gyrosyn/solvers/barrier.h"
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
                       const BarrierSettings& settings) {
    std::string error, linear_solver;
    if (!CheckIpoptOptions(options.backend_options, &error, &linear_solver)) {
      return InvalidInput(error);
    }
    std::unique_ptr<CenteringSolver> centering =
        MakeIpoptCentering(options.backend_options, options.verbose);
    SdpResult result = SolveBarrier(barrier, c, *centering, options, settings);
    if (!result.backend_status.empty()) result.details["ipopt_status"] = result.backend_status;
    result.details["linear_solver"] = linear_solver;
    return result;
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver() { return std::make_unique<IpoptSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
