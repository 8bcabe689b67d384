#include "gyrosyn/solvers/sdp_solver.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "backends.h"

namespace gyrosyn::solvers {

std::string ToString(SdpStatus status) {
  switch (status) {
    case SdpStatus::kNotRun:
      return "not_run";
    case SdpStatus::kOptimal:
      return "optimal";
    case SdpStatus::kInfeasible:
      return "infeasible";
    case SdpStatus::kUnbounded:
      return "unbounded";
    case SdpStatus::kInaccurate:
      return "inaccurate";
    case SdpStatus::kError:
      return "error";
    case SdpStatus::kCancelled:
      return "cancelled";
  }
  return "error";
}

std::string SdpResult::BriefReport() const {
  std::ostringstream out;
  out.precision(10);
  out << backend << ": " << ToString(status) << ", objective " << objective << ", gap "
      << duality_gap << ", " << iterations << " iterations, " << seconds << " s";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

SdpResult SdpSolver::Solve(const SdpProblem& problem, const SdpOptions& options) const {
  SdpResult result;
  result.backend = name();
  std::string why;
  if (!problem.IsValid(&why)) {
    result.status = SdpStatus::kError;
    result.message = "invalid problem: " + why;
    return result;
  }
  if (!available(&why)) {
    result.status = SdpStatus::kError;
    result.message = "backend '" + name() + "' is not available: " + why;
    return result;
  }
  const auto start = std::chrono::steady_clock::now();
  try {
    result = DoSolve(problem, options);
  } catch (const std::exception& e) {
    result = SdpResult{};
    result.status = SdpStatus::kError;
    result.message = std::string("backend threw: ") + e.what();
  }
  result.backend = name();
  if (result.seconds <= 0.0) {
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return result;
}

std::vector<std::string> SdpSolverNames() { return {"ipopt", "newton", "csdp", "sdpa", "dsdp"}; }

std::unique_ptr<SdpSolver> MakeSdpSolver(const std::string& name) {
  if (name == "ipopt") return internal::MakeIpoptSdpSolver();
  if (name == "newton") return internal::MakeNewtonSdpSolver();
  if (name == "csdp" || name == "sdpa" || name == "dsdp") {
    return internal::MakeExternalSdpSolver(name);
  }
  throw std::invalid_argument("unknown SDP solver '" + name +
                              "' (expected one of ipopt, newton, csdp, sdpa, dsdp)");
}

}  // namespace gyrosyn::solvers
