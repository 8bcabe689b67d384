// Placeholder until the backend lands: reports itself unavailable.
#include "backends.h"

namespace gyrosyn::solvers::internal {
namespace {
class UnbuiltNewtonSolver final : public SdpSolver {
 public:
  explicit UnbuiltNewtonSolver(std::string name) : name_(std::move(name)) {}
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

std::unique_ptr<SdpSolver> MakeNewtonSdpSolver() {
  return std::make_unique<UnbuiltNewtonSolver>("newton");
}
}  // namespace gyrosyn::solvers::internal
