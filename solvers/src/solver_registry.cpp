// The registry of SDP backends (solver_registry.h): the one place that lists them.
#include "gyrosyn/solvers/solver_registry.h"

#include <stdexcept>

#include "backends.h"

namespace gyrosyn::solvers {
namespace {

struct Entry {
  SdpSolverInfo info;
  std::unique_ptr<SdpSolver> (*make)();
};

const std::vector<Entry>& Entries() {
  using F = SdpProblemForm;
  static const std::vector<Entry> entries = {
      {{"ipopt",
        "log-det barrier method, each centring an Ipopt solve (exact Hessian, MUMPS)",
        {F::kSdpa, F::kStructured},
        {F::kSdpa, F::kStructured},
        false},
       internal::MakeIpoptSdpSolver},
      {{"newton",
        "log-det barrier method with damped Newton centring (dense or CHOLMOD)",
        {F::kSdpa, F::kStructured},
        {F::kSdpa, F::kStructured},
        false},
       internal::MakeNewtonSdpSolver},
      {{"fast",
        "primal-dual Nesterov-Todd predictor-corrector; barrier method if it does not converge",
        {F::kSdpa, F::kStructured},
        {F::kSdpa, F::kStructured},
        false},
       internal::MakeFastSdpSolver},
      {{"fast-barrier",
        "log-det barrier method with damped Newton centring, no presolve or phase-I weighting",
        {F::kSdpa, F::kStructured},
        {F::kSdpa, F::kStructured},
        false},
       internal::MakeFastBarrierSdpSolver},
      {{"csdp",
        "CSDP (external program csdp) on an SDPA file",
        {F::kSdpa, F::kStructured},
        {F::kSdpa},
        true},
       [] { return internal::MakeExternalSdpSolver("csdp"); }},
      {{"sdpa",
        "SDPA (external program sdpa) on an SDPA file",
        {F::kSdpa, F::kStructured},
        {F::kSdpa},
        true},
       [] { return internal::MakeExternalSdpSolver("sdpa"); }},
      {{"dsdp",
        "DSDP (external program dsdp5) on an SDPA file",
        {F::kSdpa, F::kStructured},
        {F::kSdpa},
        true},
       [] { return internal::MakeExternalSdpSolver("dsdp"); }},
  };
  return entries;
}

}  // namespace

const std::vector<SdpSolverInfo>& SdpSolverRegistry() {
  static const std::vector<SdpSolverInfo> infos = [] {
    std::vector<SdpSolverInfo> out;
    for (const Entry& e : Entries()) out.push_back(e.info);
    return out;
  }();
  return infos;
}

std::vector<std::string> SdpSolverNames() {
  std::vector<std::string> names;
  for (const Entry& e : Entries()) names.push_back(e.info.name);
  return names;
}

const SdpSolverInfo* FindSdpSolver(const std::string& name) {
  for (const SdpSolverInfo& info : SdpSolverRegistry()) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

std::string UnknownSdpSolverMessage(const std::string& name) {
  const std::vector<std::string> names = SdpSolverNames();
  std::string list;
  for (size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  }
  return "unknown SDP solver '" + name + "' (expected one of " + list + ")";
}

std::unique_ptr<SdpSolver> MakeSdpSolver(const std::string& name) {
  for (const Entry& e : Entries()) {
    if (e.info.name == name) return e.make();
  }
  throw std::invalid_argument(UnknownSdpSolverMessage(name));
}

}  // namespace gyrosyn::solvers
