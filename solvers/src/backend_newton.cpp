// Backend "newton": the log-det barrier method with our own damped Newton centring.
//
// Backend option (SdpOptions::backend_options): "linear_solver" = "auto" (default) | "dense" |
// "sparse" — how the Newton systems are solved (NewtonLinearSolver); other keys are ignored.
#include <stdexcept>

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
    NewtonLinearSolver linear_solver;
    const auto it = options.backend_options.find("linear_solver");
    if (it != options.backend_options.end()) {
      try {
        linear_solver.kind = ParseNewtonLinearSolver(it->second, "backend option linear_solver");
      } catch (const std::invalid_argument& e) {
        SdpResult result;
        result.status = SdpStatus::kError;
        result.message = e.what();
        return result;
      }
    }
    SdpLmiBarrier barrier(problem);
    std::unique_ptr<CenteringSolver> centering = MakeNewtonCentering(linear_solver);
    BarrierSettings settings;
    settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
    settings.linear_solver = linear_solver;
    return SolveBarrier(barrier, problem.c, *centering, options, settings);
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeNewtonSdpSolver() { return std::make_unique<NewtonSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
