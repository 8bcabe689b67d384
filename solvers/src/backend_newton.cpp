// Backend "newton": the log-det barrier method with our own damped Newton centring.
#include "backends.h"
#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers::internal {
namespace {

class NewtonSdpSolver final : public SdpSolver {
 public:
  std::string name() const override { return "newton"; }
  bool available(std::string* /*why*/) const override { return true; }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    SdpLmiBarrier barrier(problem);
    std::unique_ptr<CenteringSolver> centering = MakeNewtonCentering();
    BarrierSettings settings;
    settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
    return SolveBarrier(barrier, problem.c, *centering, options, settings);
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeNewtonSdpSolver() { return std::make_unique<NewtonSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
