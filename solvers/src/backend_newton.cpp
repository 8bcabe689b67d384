// Backend "newton": the log-det barrier method with our own damped Newton centring, on the
// generic SdpLmiBarrier (SDPA data, after the presolve of sdp_presolve.h) or natively on the
// StructuredLmiBarrier of a structured problem.
//
// Backend option (SdpOptions::backend_options): "linear_solver" = "auto" (default) | "dense" |
// "sparse" — how the Newton systems are solved (NewtonLinearSolver); other keys are ignored.
// The structured barrier reports no sparse Hessian structure: its systems are dense.
#include <stdexcept>

#include "backends.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "sdp_presolve.h"

namespace gyrosyn::solvers::internal {

bool NewtonLinearSolverOption(const SdpOptions& options, NewtonLinearSolver* linear_solver,
                              std::string* error) {
  const auto it = options.backend_options.find("linear_solver");
  if (it == options.backend_options.end()) return true;
  try {
    linear_solver->kind = ParseNewtonLinearSolver(it->second, "backend option linear_solver");
  } catch (const std::invalid_argument& e) {
    *error = e.what();
    return false;
  }
  return true;
}

SdpResult InvalidInput(const std::string& message) {
  SdpResult result;
  result.status = SdpStatus::kInvalidProblem;
  result.message = message;
  return result;
}

namespace {

class NewtonSdpSolver final : public SdpSolver {
 public:
  std::string name() const override { return "newton"; }
  bool available(std::string* /*why*/) const override { return true; }
  bool SolvesNatively(SdpProblemForm /*form*/) const override { return true; }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    NewtonLinearSolver linear_solver;
    std::string error;
    if (!NewtonLinearSolverOption(options, &linear_solver, &error)) return InvalidInput(error);
    return SolvePresolved(problem, options, [&](const SdpProblem& p, const SdpOptions& o) {
      SdpLmiBarrier barrier(p);
      barrier.set_threads(o.threads);
      return Run(barrier, p.c, o, linear_solver);
    });
  }

  SdpResult DoSolveStructured(const StructuredLmiProblem& problem,
                              const SdpOptions& options) const override {
    NewtonLinearSolver linear_solver;
    std::string error;
    if (!NewtonLinearSolverOption(options, &linear_solver, &error)) return InvalidInput(error);
    StructuredLmiBarrier barrier(problem);
    barrier.set_threads(options.threads);
    return Run(barrier, problem.c(), options, linear_solver);
  }

 private:
  static SdpResult Run(LmiBarrier& barrier, const Eigen::VectorXd& c, const SdpOptions& options,
                       const NewtonLinearSolver& linear_solver) {
    std::unique_ptr<CenteringSolver> centering = MakeNewtonCentering(linear_solver);
    BarrierSettings settings;
    settings.phase1_objective_weight = kSdpPhase1ObjectiveWeight;
    settings.linear_solver = linear_solver;
    return SolveBarrier(barrier, c, *centering, options, settings);
  }
};

}  // namespace

std::unique_ptr<SdpSolver> MakeNewtonSdpSolver() { return std::make_unique<NewtonSdpSolver>(); }

}  // namespace gyrosyn::solvers::internal
