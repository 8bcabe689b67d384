// One synthesis job end to end (SPEC §5, §6): rotor → reduced LPV plant → LMIs → solve →
// gain table (K, observer L, pointwise-LQR lower bound, conventional LQ) → verification.
// The engine behind `gyrosyn synth`, `gyrosyn run` and every later driver (sweeps, tuning, the
// job service): they differ only in what they do with the outcome.
//
// Bad input (job keys, rotor file, options out of range) throws std::invalid_argument naming
// file/key/rule. A failed computation is an outcome with ok = false and a message.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/job.h"
#include "gyrosyn/synthesis/lq.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {

struct SynthesisJobOptions {
  int certify_rounds = 5;   ///< refinement rounds when job.certify
  int output_grid = 0;      ///< > 0: re-sample the table on this many speeds
  std::string export_sdpa;  ///< non-empty: also write the LMIs there (SDPA sparse)
  /// Progress lines ("reduced: 12 states", "solving…"); null = silent.
  std::function<void(const std::string&)> log;
  /// Per-iteration solver progress (every solve, including certify rounds); null = none.
  std::function<void(const solvers::SdpProgress&)> progress;
  /// Polled by the solver; when raised the job ends with ok = false, cancelled = true.
  const std::atomic<bool>* cancel = nullptr;
  /// A previous solution for a problem of the same plant size (e.g. the last tuning evaluation);
  /// used to warm-start the first solve when it is strictly feasible, ignored otherwise.
  const LyapunovSolution* warm_start = nullptr;
};

struct SynthesisJobOutcome {
  bool ok = false;
  bool cancelled = false;  ///< ended because options.cancel was raised
  std::string message;     ///< why it failed (solver status, Riccati failure …)
  model::RotorSpec rotor_spec;
  model::LpvPlant plant;      ///< the reduced plant
  model::LpvPlant full;       ///< the full model (verification, simulation)
  SynthesisResult synthesis;  ///< solver result, Lyapunov solution, K(p_k)
  LqrLowerBound bound;
  std::string certify_message = "off";
  GainTable table;  ///< complete only when ok
  VerificationReport verification;
  std::string Summary() const;  ///< γ, bound, gap, solver line, verification verdict
};

/// Runs the job. Never writes files except `export_sdpa` (callers write the gain files).
SynthesisJobOutcome RunSynthesisJob(const JobSpec& job, const SynthesisJobOptions& options = {});

}  // namespace gyrosyn::synthesis
