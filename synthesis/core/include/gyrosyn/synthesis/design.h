// One controller design end to end (docs/synthesis.md): rotor → reduced LPV plant → LMIs →
// solve → gain table (K, observer L, pointwise-LQR lower bound, conventional LQ) →
// verification. The engine behind `gyrosyn synth`, `gyrosyn run` and every driver (sweeps, tuning,
// the job service, through gyrosyn/jobs/synthesis_job.h): they differ only in what they do with
// the outcome. Nothing here reads or writes files.
//
// Bad input (settings out of range, r larger than the rotor allows) throws std::invalid_argument
// naming the setting and the rule. A failed computation is an outcome with ok = false and a
// message.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/synthesis/deployment.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/lq.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {

/// [reduction]: how the rotor is reduced to the LPV plant the LMIs are built on.
struct ReductionSettings {
  model::ReductionMethod method = model::ReductionMethod::kModal;
  int modes_per_plane = 3;  ///< r ≥ 1 (≤ 2n of the rotor, checked by DesignController)
  /// modes_per_plane = "auto": choose r by DesignController's order search (see there);
  /// modes_per_plane is then ignored on input and set to the chosen r in the outcome.
  bool automatic_order = false;
  /// Order search only: every plane mode (zero speed, no gyro) below this frequency is kept by
  /// the first order tried, rad/s; unset = the rotor's p_max. Finite > 0.
  std::optional<double> cutoff;
  /// Order search only: an order is accepted when the gain-scheduled observer-based loop on the
  /// FULL model has every eigenvalue real part ≤ −stability_margin at every verification speed,
  /// s⁻¹. Finite ≥ 0.
  double stability_margin = 1.0;
};

/// Everything that determines a design: reduction, synthesis options (grid, rate, Lyapunov
/// structure, γ mode, weights, solver) and whether the grid is refined until certified.
struct DesignSettings {
  ReductionSettings reduction;
  SynthesisOptions synthesis;
  bool certify = false;
  /// Sample time and bearing-constant box of the deployment checks
  /// (gyrosyn/synthesis/deployment.h).
  DeploymentSettings deployment;
  /// Broken rules, fields named by their job keys ("reduction.modes_per_plane", "synthesis.*",
  /// "weights.*"); empty = valid.
  std::vector<FieldError> Check() const;
};

/// Run control of one design (not part of what is designed).
struct DesignRunOptions {
  int certify_rounds = 5;  ///< refinement rounds when settings.certify
  int output_grid = 0;     ///< > 0: re-sample the table on this many speeds
  /// Called once with the LMIs (SDPA form) before the solve, e.g. to export them.
  std::function<void(const GainScheduledLmi&)> on_lmi;
  /// Progress lines ("rotor …, modal r = 3 (12 states) …"); null = silent.
  std::function<void(const std::string&)> log;
  /// Per-iteration solver progress (every solve, including certify rounds); null = none.
  std::function<void(const solvers::SdpProgress&)> progress;
  /// Polled by the solver; when raised the design ends with ok = false, cancelled = true.
  const std::atomic<bool>* cancel = nullptr;
  /// A previous solution for a problem of the same plant size (e.g. the last tuning evaluation);
  /// used to warm-start the first solve when it is strictly feasible, ignored otherwise.
  const LyapunovSolution* warm_start = nullptr;
  /// false: skip the deployment checks (ISO 14839-3 margins, sampled loop, bearing-constant
  /// box) — sweeps compare γ and the verification verdicts, and on a large full model those
  /// checks cost many times the synthesis.
  bool deployment_checks = true;
};

struct DesignOutcome {
  /// kOk; kSolverFailed, kNoStabilisingSolution (lower bound, observer or LQ baseline) or
  /// kCancelled (options.cancel was raised), with the message saying where.
  Status status;
  bool ok() const { return status.ok(); }
  bool cancelled() const { return status.code() == StatusCode::kCancelled; }
  model::RotorSpec rotor_spec;
  model::LpvPlant plant;      ///< the reduced plant
  model::LpvPlant full;       ///< the full model (verification, simulation)
  SynthesisResult synthesis;  ///< solver result, Lyapunov solution, K(p_k)
  LqrLowerBound bound;
  std::string certify_message = "off";
  GainTable table;  ///< complete only when ok (rotor_path left empty: the caller knows it)
  /// The automatic order search (also when it failed); empty when r was given.
  std::vector<OrderTrial> order_selection;
  VerificationReport verification;
  std::string Summary() const;  ///< γ, bound, gap, solver line, verification verdict
};

/// Designs and verifies the controller for the assembled `rotor`.
///
/// With settings.reduction.automatic_order (modes_per_plane = "auto") it searches the order:
/// r starts at the smallest order whose zero-speed plane modes (per plane, no gyro) include every
/// mode below reduction.cutoff (default p_max; the AMBs' unstable rigid modes count as below) and
/// rises by one up to 2n until the gain-scheduled observer-based loop on the FULL model has
/// max Re λ ≤ −reduction.stability_margin at every verification speed. Each order is a complete
/// design (synthesis, lower bound, observers, LQ baseline, verification); the modal reduction
/// warm-starts each solve from the previous order's solution (used only when strictly feasible).
/// The outcome of the accepted order carries every order tried (order_selection, also in the
/// table); if no order is accepted the outcome fails (kNoStabilisingSolution) with the last
/// design's data and the table of the search in the message.
DesignOutcome DesignController(const model::RotorModel& rotor, const DesignSettings& settings,
                               const DesignRunOptions& options = {});

/// "  time T s: reduction …, solve …, …" (one line, wall seconds per stage).
std::string FormatStageSeconds(const StageSeconds& t);

/// The order search as a text table (one line per order tried).
std::string FormatOrderSelection(const std::vector<OrderTrial>& trials);

}  // namespace gyrosyn::synthesis
