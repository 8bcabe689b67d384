// Placeholder until the backend lands: reports itself unavailable.
#include "backends.h"

namespace gyrosyn::solvers::internal {
namespace {
class UnbuiltIpoptSolver final : public SdpSolver {
 public:
  explicit UnbuiltIpoptSolver(std::string name) : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  bool available(std::string* why) const override {
    if (why) *why = "this backend is not built yet";
    return false;
  }

 protected:
  SdpResult DoSolve(const SdpProblem&, const SdpOptions&) const override { return {}; }

 private:
  std::string name_;
};
}  // namespace

std::unique_ptr<SdpSolver> MakeIpoptSdpSolver() {
  return std::make_unique<UnbuiltIpoptSolver>("ipopt");
}
}  // namespace gyrosyn::solvers::internal
