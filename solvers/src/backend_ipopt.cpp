// Backend "ipopt": the log-det barrier method, each centring an Ipopt solve (see barrier.h and
// ipopt_tnlp_internal.h). SdpOptions::backend_options are passed to Ipopt; Ipopt's last return
// status is kept in SdpResult::backend_status. Ipopt solves its step equations with a dense
// Cholesky of the barrier Hessian (Ipopt option linear_solver = "custom", the default here);
// linear_solver = "mumps" selects Ipopt's MUMPS instead (3–6× slower on SDPLIB control5–7).
#include "backends.h"
#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers::internal {
namespace {

class IpoptSdpSolver final : public SdpSolver {
 public:
  std::string name() const override { return "ipopt"; }
  bool available(std::string* /*why*/) const override { return true; }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    SdpLmiBarrier barrier(problem);
    std::unique_ptr<CenteringSolver> centering =
        MakeIpoptCentering(options.backend_options, options.verbose);
    BarrierSettings settings;
    settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
    return SolveBarrier(barrier, problem.c, *centering, options, settings);
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver() { return std::make_unique<IpoptSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
