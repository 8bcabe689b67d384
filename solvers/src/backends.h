// Internal: factory functions of the backends (one .cpp each). Not a public header.
#pragma once

#include <memory>
#include <string>

#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers::internal {

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver();   // backend_ipopt.cpp
std::unique_ptr<SdpSolver> MakeNewtonSdpSolver();  // backend_newton.cpp
/// name ∈ {"csdp", "sdpa", "dsdp"}: runs the installed program on an SDPA file
/// (backend_external.cpp)
std::unique_ptr<SdpSolver> MakeExternalSdpSolver(const std::string& name);

}  // namespace gyrosyn::solvers::internal
