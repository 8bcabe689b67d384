#include "gyrosyn/synthesis/status.h"

namespace gyrosyn::synthesis {

std::string ToString(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kNotRun:
      return "not_run";
    case StatusCode::kSolverFailed:
      return "solver_failed";
    case StatusCode::kNoStabilisingSolution:
      return "no_stabilising_solution";
    case StatusCode::kCancelled:
      return "cancelled";
    case StatusCode::kNumericalError:
      return "numerical_error";
  }
  return "not_run";
}

std::string Status::ToString() const {
  return ok() ? "ok" : synthesis::ToString(code_) + ": " + message_;
}

}  // namespace gyrosyn::synthesis
