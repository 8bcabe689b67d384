#include "gyrosyn/solvers/sdp_solver.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gyrosyn/solvers/structured_lmi.h"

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
    case SdpStatus::kIterationLimit:
      return "iteration_limit";
    case SdpStatus::kTimeLimit:
      return "time_limit";
    case SdpStatus::kNumericalError:
      return "numerical_error";
    case SdpStatus::kUnavailable:
      return "unavailable";
    case SdpStatus::kInvalidProblem:
      return "invalid_problem";
    case SdpStatus::kCancelled:
      return "cancelled";
  }
  return "numerical_error";
}

std::string ToStatusClass(SdpStatus status) {
  switch (status) {
    case SdpStatus::kIterationLimit:
    case SdpStatus::kTimeLimit:
    case SdpStatus::kNumericalError:
    case SdpStatus::kUnavailable:
    case SdpStatus::kInvalidProblem:
      return "error";
    default:
      return ToString(status);
  }
}

bool IsSolved(SdpStatus status) {
  return status == SdpStatus::kOptimal || status == SdpStatus::kInaccurate;
}

std::string ToString(SdpProblemForm form) {
  switch (form) {
    case SdpProblemForm::kSdpa:
      return "sdpa";
    case SdpProblemForm::kStructured:
      return "structured";
  }
  return "sdpa";
}

bool SdpOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& rule, double value) {
    if (error != nullptr) {
      std::ostringstream out;
      out << rule << ", got " << value;
      *error = out.str();
    }
    return false;
  };
  if (!(tolerance >= kMinTolerance && tolerance <= kMaxTolerance)) {
    std::ostringstream rule;
    rule << "tolerance: must be a relative gap in [" << kMinTolerance << ", " << kMaxTolerance
         << "]";
    return fail(rule.str(), tolerance);
  }
  if (max_iterations < 1) return fail("max_iterations: must be ≥ 1", max_iterations);
  if (!(time_limit >= 0.0) || !std::isfinite(time_limit)) {
    return fail("time_limit: must be a finite number of seconds ≥ 0 (0 = none)", time_limit);
  }
  if (threads < 1 || threads > kMaxThreads) {
    return fail("threads: must be in [1, " + std::to_string(kMaxThreads) + "]", threads);
  }
  return true;
}

std::string SdpResult::BriefReport() const {
  std::ostringstream out;
  out.precision(10);
  out << backend << ": " << ToString(status) << ", objective " << objective << ", gap "
      << duality_gap << ", " << iterations << " iterations, " << seconds << " s";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

namespace {

// The common part of both Solve() overloads: validation, availability, timing, fencing.
template <class Validate, class Run>
SdpResult RunSolve(const SdpSolver& solver, SdpProblemForm form, const SdpOptions& options,
                   const Validate& validate, const Run& run) {
  SdpResult result;
  result.backend = solver.name();
  std::string why;
  if (!solver.Supports(form)) {
    result.status = SdpStatus::kInvalidProblem;
    result.message =
        "backend '" + solver.name() + "' does not accept " + ToString(form) + " problems";
    return result;
  }
  if (!validate(&why)) {
    result.status = SdpStatus::kInvalidProblem;
    result.message = "invalid problem: " + why;
    return result;
  }
  if (!options.IsValid(&why)) {
    result.status = SdpStatus::kInvalidProblem;
    result.message = "invalid options: " + why;
    return result;
  }
  if (!solver.available(&why)) {
    result.status = SdpStatus::kUnavailable;
    result.message = "backend '" + solver.name() + "' is not available: " + why;
    return result;
  }
  const auto start = std::chrono::steady_clock::now();
  try {
    result = run();
  } catch (const std::exception& e) {
    result = SdpResult{};
    result.status = SdpStatus::kNumericalError;
    result.message = std::string("backend threw: ") + e.what();
  }
  result.backend = solver.name();
  if (result.seconds <= 0.0) {
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return result;
}

}  // namespace

SdpResult SdpSolver::Solve(const SdpProblem& problem, const SdpOptions& options) const {
  return RunSolve(
      *this, SdpProblemForm::kSdpa, options, [&](std::string* why) { return problem.IsValid(why); },
      [&] { return DoSolve(problem, options); });
}

SdpResult SdpSolver::Solve(const StructuredLmiProblem& problem, const SdpOptions& options) const {
  return RunSolve(
      *this, SdpProblemForm::kStructured, options,
      [&](std::string* why) { return problem.IsValid(why); },
      [&] { return DoSolveStructured(problem, options); });
}

bool SdpSolver::Supports(SdpProblemForm /*form*/) const { return true; }

bool SdpSolver::SolvesNatively(SdpProblemForm form) const { return form == SdpProblemForm::kSdpa; }

SdpResult SdpSolver::DoSolveStructured(const StructuredLmiProblem& problem,
                                       const SdpOptions& options) const {
  const SdpProblem sdp = problem.ToSdp("structured LMIs");
  return DoSolve(sdp, options);
}

}  // namespace gyrosyn::solvers
