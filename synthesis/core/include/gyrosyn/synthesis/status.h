// What happened to a computation of the synthesis layer (a design, a Riccati-based LQ design, a
// schedule of observers): one status type instead of a `bool ok` and a message per result.
// Bad input never becomes a Status: it is rejected with std::invalid_argument at the entry point.
#pragma once

#include <string>
#include <utility>

namespace gyrosyn::synthesis {

enum class StatusCode {
  kOk,
  kNotRun,                 ///< the computation was not (yet) carried out
  kSolverFailed,           ///< the SDP solver gave no acceptable solution (see its SdpResult)
  kNoStabilisingSolution,  ///< a Riccati equation has no (accepted) stabilising solution
  kCancelled,              ///< the caller's cancel flag was raised
  kNumericalError,         ///< a numerical routine failed in another way (e.g. ran out of memory)
};
/// "ok" | "not_run" | "solver_failed" | "no_stabilising_solution" | "cancelled" |
/// "numerical_error".
std::string ToString(StatusCode code);

class Status {
 public:
  Status() = default;  ///< not run
  static Status Ok() { return Status(StatusCode::kOk, ""); }
  static Status Failure(StatusCode code, std::string message) {
    return Status(code, std::move(message));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  /// Why it failed; empty when ok.
  const std::string& message() const { return message_; }
  /// "ok", or "CODE: message".
  std::string ToString() const;

 private:
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  StatusCode code_ = StatusCode::kNotRun;
  std::string message_;
};

}  // namespace gyrosyn::synthesis
