// The registry of SDP backends: the one list of solver names in gyrosyn.
//
// Every backend is an SdpSolver (sdp_solver.h) made by name; callers that offer a choice of
// solver (the CLI's --solver, job files, synthesis options) validate names and print their
// choices from here, so that a new backend appears everywhere by adding it in one place
// (solver_registry.cpp).
//
//   name           what it is                                               native forms
//   ipopt          log-det barrier method, each centring an Ipopt solve     sdpa, structured
//   newton         log-det barrier method, damped Newton centring           sdpa, structured
//   fast           primal-dual Nesterov–Todd predictor-corrector            sdpa, structured
//   fast-barrier   log-det barrier method, damped Newton centring           sdpa, structured
//   csdp/sdpa/dsdp the external programs on an SDPA file                    sdpa
//
// Every backend accepts both problem forms: a backend without a native structured method
// solves StructuredLmiProblem::ToSdp().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers {

/// What the registry knows about a backend without making it.
struct SdpSolverInfo {
  std::string name;
  std::string description;                   ///< one line, for --help and docs
  std::vector<SdpProblemForm> forms;         ///< forms Solve() accepts
  std::vector<SdpProblemForm> native_forms;  ///< ... of which solved without conversion
  bool external = false;  ///< runs an external program (available() says if it is installed)
};

/// Every backend, in the order of SdpSolverNames().
const std::vector<SdpSolverInfo>& SdpSolverRegistry();
/// "ipopt", "newton", "fast", "fast-barrier", "csdp", "sdpa", "dsdp".
std::vector<std::string> SdpSolverNames();
/// The registry entry of `name`, or nullptr for an unknown name.
const SdpSolverInfo* FindSdpSolver(const std::string& name);
/// "unknown SDP solver 'x' (expected one of ipopt, newton, …, sdpa or dsdp)".
std::string UnknownSdpSolverMessage(const std::string& name);
/// Makes the backend; throws std::invalid_argument(UnknownSdpSolverMessage(name)) for an
/// unknown name. Making a backend never fails otherwise (an external program that is missing
/// is reported by available() and by Solve() as kUnavailable).
std::unique_ptr<SdpSolver> MakeSdpSolver(const std::string& name);

}  // namespace gyrosyn::solvers
