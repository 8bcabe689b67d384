// gyrosyn sdp F.dat-s: solve an SDP given in SDPA sparse format (docs/formats.md, docs/cli.md).
//
//   gyrosyn sdp F.dat-s [--solver NAME] [--json] [--tolerance T] [--max-iterations N]
//                       [--time-limit S] [--threads N] [--option KEY=VALUE]... [--verbose]
//                       [--linear-solver auto|dense|sparse]
//
// --solver: any backend of the solver registry (solver_registry.h): ipopt, newton, fast,
// fast-barrier, csdp, sdpa, dsdp. --threads: threads of the Newton/Schur matrix assembly of the
// native backends (results are bit-identical for any count). --linear-solver (newton, fast,
// fast-barrier): how the Newton systems are solved — dense Cholesky, CHOLMOD sparse Cholesky, or
// auto (sparse when the Hessian structure is sparse and m ≥ 200; see NewtonLinearSolver). It is
// the backend option linear_solver=...; details/backend_status tell the path.
//
// Prints a brief report, or with --json one object:
//   status          "optimal" | "infeasible" | "unbounded" | "inaccurate" | "error" | "cancelled"
//   termination     the detailed status: status, or for "error" one of "iteration_limit",
//                   "time_limit", "numerical_error", "unavailable", "invalid_problem"
//   objective       cᵀx in the SDPA convention (min cᵀx s.t. Σ x_i F_i − F0 ⪰ 0); null if unknown
//   dual_objective  tr(F0 Z); duality_gap |cᵀx − tr(F0 Z)| (absolute); iterations; seconds (solve
//   only); backend; backend_status (the program's own verdict); message; details (per-backend
//   name → text, e.g. ipopt_status, csdp_return_code, linear_solver); dimacs.{primal_
//   infeasibility, primal_cone, dual_infeasibility, gap}; x (list, empty if no solution);
//   problem.{name, m, blocks (SDPA block structure, negative = diagonal), total_dim}.
//   Values that are not finite (unknown, or ±∞ for infeasible/unbounded) are null.
// Exit codes: 0 when the status is optimal or inaccurate (a solution, possibly with reduced
// accuracy — check "status"); 1 for infeasible, unbounded, error or cancelled (the computation
// did not produce a solution); 2 for a bad file or bad flags (e.g. a tolerance outside
// [1e-14, 0.1]), with the reader's "<file>:<line>: <rule>" message.
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"

namespace gyrosyn::cli {
namespace {

using nlohmann::json;

json Number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

class SdpCommand final : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("file", file_, "SDP in SDPA sparse format (.dat-s)")->required();
    std::string backends;
    for (const solvers::SdpSolverInfo& info : solvers::SdpSolverRegistry()) {
      backends += "\n  " + info.name + ": " + info.description;
    }
    sub.add_option("--solver", solver_, "Backend:" + backends)
        ->check(CLI::IsMember(solvers::SdpSolverNames()))
        ->capture_default_str();
    sub.add_flag("--json", json_, "Print the result as JSON");
    sub.add_option("--tolerance", tolerance_, "Relative duality-gap target, in [1e-14, 0.1]")
        ->capture_default_str();
    sub.add_option("--max-iterations", max_iterations_, "Iteration limit (≥ 1)")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    sub.add_option("--time-limit", time_limit_, "Seconds, 0 = none")->check(CLI::NonNegativeNumber);
    sub.add_option("--threads", threads_,
                   "Threads for the Newton/Schur matrix assembly (native backends; the result "
                   "is the same for any count)")
        ->check(CLI::Range(1, solvers::SdpOptions::kMaxThreads))
        ->capture_default_str();
    sub.add_option("--option", options_,
                   "Backend option KEY=VALUE (Ipopt options; CSDP param.csdp keys; SDPA "
                   "parameters; DSDP flags without the dash); repeatable");
    sub.add_flag("--verbose", verbose_, "Print the backend's log to stderr");
    sub.add_option("--linear-solver", linear_solver_,
                   "newton, fast, fast-barrier: Newton systems by dense or sparse (CHOLMOD) "
                   "Cholesky, or auto (sparse for a sparse Hessian with m >= 200)")
        ->check(CLI::IsMember({"auto", "dense", "sparse"}));
  }

  int Run() override {
    solvers::SdpOptions options;
    options.tolerance = tolerance_;
    options.max_iterations = max_iterations_;
    options.time_limit = time_limit_;
    options.threads = threads_;
    options.verbose = verbose_;
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument("--" + why);  // → exit 2
    for (const std::string& option : options_) {
      const size_t eq = option.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw std::invalid_argument("--option '" + option + "': expected KEY=VALUE");
      }
      options.backend_options[option.substr(0, eq)] = option.substr(eq + 1);
    }
    if (!linear_solver_.empty()) {
      if (solver_ != "newton" && solver_ != "fast" && solver_ != "fast-barrier") {
        throw std::invalid_argument(
            "--linear-solver applies to --solver newton, fast or fast-barrier only (got '" +
            solver_ + "')");
      }
      options.backend_options["linear_solver"] = linear_solver_;
    }
    const solvers::SdpProblem problem = solvers::ReadSdpaFile(file_);  // invalid_argument → 2
    const auto solver = solvers::MakeSdpSolver(solver_);
    const solvers::SdpResult result = solver->Solve(problem, options);

    json blocks = json::array();
    for (const solvers::SdpBlock& block : problem.blocks) {
      blocks.push_back(block.diagonal ? -block.dim : block.dim);
    }
    if (json_) {
      json x = json::array();
      for (int i = 0; i < result.x.size(); ++i) x.push_back(Number(result.x(i)));
      json details = json::object();
      for (const auto& [key, value] : result.details) details[key] = value;
      const json out = {{"status", solvers::ToStatusClass(result.status)},
                        {"termination", solvers::ToString(result.status)},
                        {"objective", Number(result.objective)},
                        {"dual_objective", Number(result.dual_objective)},
                        {"duality_gap", Number(result.duality_gap)},
                        {"iterations", result.iterations},
                        {"seconds", result.seconds},
                        {"backend", result.backend},
                        {"backend_status", result.backend_status},
                        {"message", result.message},
                        {"details", details},
                        {"dimacs",
                         {{"primal_infeasibility", Number(result.errors.primal_infeasibility)},
                          {"primal_cone", Number(result.errors.primal_cone)},
                          {"dual_infeasibility", Number(result.errors.dual_infeasibility)},
                          {"gap", Number(result.errors.gap)}}},
                        {"x", x},
                        {"problem",
                         {{"name", problem.name},
                          {"m", problem.num_vars()},
                          {"blocks", blocks},
                          {"total_dim", problem.total_dim()}}}};
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << problem.name << ": m = " << problem.num_vars() << ", blocks " << blocks.dump()
                << " (total dimension " << problem.total_dim() << ")\n";
      std::cout << result.BriefReport() << "\n";
      std::ostringstream detail;
      detail.precision(10);
      detail << "  dual objective " << result.dual_objective << ", backend status '"
             << result.backend_status << "'\n  DIMACS errors: primal "
             << result.errors.primal_infeasibility << ", primal cone " << result.errors.primal_cone
             << ", dual " << result.errors.dual_infeasibility << ", gap " << result.errors.gap;
      for (const auto& [key, value] : result.details) detail << "\n  " << key << ": " << value;
      std::cout << detail.str() << "\n";
    }
    return solvers::IsSolved(result.status) ? kExitOk : kExitFailed;
  }

 private:
  std::string file_;
  std::string solver_ = "ipopt";
  bool json_ = false;
  double tolerance_ = 1e-8;
  int max_iterations_ = 500;
  double time_limit_ = 0.0;
  int threads_ = 1;
  std::vector<std::string> options_;
  bool verbose_ = false;
  std::string linear_solver_;  // empty = the backend's default (auto)
};

}  // namespace

GYROSYN_REGISTER_COMMAND("sdp", "Solve an SDP in SDPA sparse format (.dat-s)", SdpCommand);

}  // namespace gyrosyn::cli
