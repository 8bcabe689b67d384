// Internal: factory functions of the backends (one .cpp each) and what the native ones share.
// Not a public header.
#pragma once

#include <memory>
#include <string>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers::internal {

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver();        // backend_ipopt.cpp
std::unique_ptr<SdpSolver> MakeNewtonSdpSolver();       // backend_newton.cpp
std::unique_ptr<SdpSolver> MakeFastSdpSolver();         // backend_fast.cpp
std::unique_ptr<SdpSolver> MakeFastBarrierSdpSolver();  // backend_fast.cpp
/// name ∈ {"csdp", "sdpa", "dsdp"}: runs the installed program on an SDPA file
/// (backend_external.cpp)
std::unique_ptr<SdpSolver> MakeExternalSdpSolver(const std::string& name);

/// The backend option "linear_solver" of newton, fast and fast-barrier ("auto" | "dense" |
/// "sparse", default auto). False with the rule in *error for another value.
bool NewtonLinearSolverOption(const SdpOptions& options, NewtonLinearSolver* linear_solver,
                              std::string* error);

/// An SdpResult for bad input found by a backend (kInvalidProblem with `message`).
SdpResult InvalidInput(const std::string& message);

/// A solve that ended without an optimum and without a verdict to keep (not optimal, cancelled,
/// infeasible or unbounded): a caller may retry it another way and keep the better answer.
inline bool EndedWithoutOptimum(SdpStatus status) {
  return status != SdpStatus::kOptimal && status != SdpStatus::kCancelled &&
         status != SdpStatus::kInfeasible && status != SdpStatus::kUnbounded;
}

/// The largest of a result's four DIMACS errors (∞ when one is NaN): how the native backends
/// compare two answers of one problem (backend_fast.cpp).
double WorstDimacsError(const DimacsErrors& e);

}  // namespace gyrosyn::solvers::internal
