// Weight tuning (docs/tuning.md, `gyrosyn tune`; the [tuning] keys in docs/formats.md#job-files):
// NLopt's derivative-free local algorithms over the LOG of the synthesis/observer weights
//   x = [ln y_ref, ln v_ref, ln i_ref, ln σ_y]   (only the weights with [tuning] bounds),
// each evaluation one full RunSynthesisJob (pipeline.h) followed by the frozen-speed unbalance
// response of the FULL model under the gain-scheduled observer-based controller
// (unbalance_response.h) on `response_points` speeds in [0, pmax].
//
// Objectives (job key tuning.objective):
//   "response": f = max over the stable response speeds and all sensors of |y_i|   (m);
//   "gamma":    f = γ / γ_lower_bound  (≥ 1, the pointwise-LQR bound of
//   docs/synthesis.md#the-lmis).
// Constraints (both objectives), feasible when both are ≤ 0:
//   g_stab = max Re(λ) + margin  (s⁻¹; max over the full-model closed loop at every verification
//            speed of the pipeline and at every response speed);
//   g_cur  = peak response current − limit  (A; limit 0 in the job = the bearings' bias current).
// A failed synthesis (solver, Riccati) is an infeasible evaluation with no objective.
//
// What NLopt sees: with f0 the start's objective (1 when the start failed),
//   COBYLA:      minimise f/f0 subject to ĝ_stab ≤ 0, ĝ_cur ≤ 0 (native constraints),
//   the others:  minimise f/f0 + 10·(max(0, ĝ_stab) + max(0, ĝ_cur))  (exact penalty),
// with ĝ_stab = g_stab / max(margin, 1 s⁻¹) and ĝ_cur = g_cur / limit (dimensionless); a failed
// evaluation reads 1e6 (and ĝ = 1e6). The best result is always the feasible evaluation with the
// smallest f (the earliest on ties), never a penalised value.
//
// Determinism: NLopt's local algorithms are deterministic; the start is evaluated first (cold),
// each later evaluation warm-starts the synthesis from the previous computed one (re-solving cold
// when the warm-started solve fails), evaluations are
// cached by their exact x (a revisit costs nothing and is not recomputed), and the response speeds
// are split over threads by index. The best weights are re-run cold at the end (`confirmation`):
// that is what `gyrosyn synth --job tuned.toml` computes, bit for bit.
#pragma once

#include <atomic>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/synthesis/gain_scheduling.h"

namespace gyrosyn::synthesis {

// TuningAlgorithm and TuningObjective (the [tuning] keys) are in gyrosyn/jobs/job.h.

/// One tuned weight: its [weights] key, start value and bounds (same unit as the weight).
struct TunedWeight {
  std::string name;  ///< "displacement_ref" | "velocity_ref" | "current_ref" | "sensor_noise"
  double start = 0.0;
  double lower = 0.0;
  double upper = 0.0;
};
/// The job's tuned weights in the fixed order above: those with [tuning] bounds, or — when the
/// job gives no bounds at all — all four over [start/10, start·10]. Throws std::invalid_argument
/// (naming the key) when a start lies outside its bounds.
std::vector<TunedWeight> TunedWeights(const JobSpec& job);

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// One computed evaluation (cache hits are not repeated here).
struct TuningEvaluation {
  int index = 0;        ///< 0-based, in computation order (0 = the start)
  Weights weights;      ///< all four weights used
  bool ok = false;      ///< the synthesis job succeeded
  std::string message;  ///< why it failed, or a note (a warm start retried cold); may be empty
  double objective = kNoValue;  ///< f (m for "response", ratio for "gamma"); NaN when not ok
  double gamma = kNoValue, gamma_lower_bound = kNoValue, gamma_ratio = kNoValue;
  double peak_displacement = kNoValue;        ///< m, max over stable response speeds and sensors
  double peak_displacement_speed = kNoValue;  ///< rad/s
  double peak_current = kNoValue;             ///< A, max over stable speeds and channels
  double max_real = kNoValue;  ///< s⁻¹, full-model closed loop, verification + response speeds
  double stability_constraint = kNoValue;  ///< g_stab = max_real + margin (≤ 0 feasible), s⁻¹
  double current_constraint = kNoValue;    ///< g_cur = peak_current − limit (≤ 0 feasible), A
  double peak_sensitivity = kNoValue;      ///< ISO 14839-3 GS peak |S| on the full model
  /// g_sens = peak_sensitivity − tuning.max_sensitivity (≤ 0 feasible); NaN when no limit.
  double sensitivity_constraint = kNoValue;
  bool feasible = false;
  double value = kNoValue;  ///< what NLopt was given (normalised, penalised)
  double seconds = 0.0;     ///< wall time of this evaluation
  nlohmann::json ToJson() const;
};

struct TuningOptions {
  /// Called after every computed evaluation with it and the best feasible one so far (null when
  /// none yet); for progress lines. Null = silent.
  std::function<void(const TuningEvaluation& eval, const TuningEvaluation* best)> on_evaluation;
  /// Polled between evaluations and by the solver; when raised tuning stops (stop_reason
  /// "cancelled") with what it has.
  const std::atomic<bool>* cancel = nullptr;
  int threads = 0;      ///< threads for the response speeds; 0 = hardware concurrency
  bool confirm = true;  ///< re-run the best weights cold at the end (TuningResult::confirmation)
  /// Warm-start each evaluation from the previous one (false: every evaluation solves cold).
  bool warm_start = true;
};

struct TuningResult {
  TuningAlgorithm algorithm = TuningAlgorithm::kBobyqa;
  TuningObjective objective = TuningObjective::kResponse;
  int max_evals = 0;
  double stability_margin = 0.0;  ///< s⁻¹
  double current_limit = 0.0;     ///< A (resolved: the bias current when the job says 0)
  int response_points = 0;
  std::vector<TunedWeight> tuned;
  std::vector<TuningEvaluation> history;  ///< every computed evaluation, in order
  int nlopt_calls = 0;                    ///< objective calls made by NLopt (including cache hits)
  int cache_hits = 0;
  int best = -1;            ///< index into history of the best feasible evaluation; −1 = none
  std::string stop_reason;  ///< NLopt's result ("maxeval_reached", "xtol_reached", …)
  int nlopt_result = 0;     ///< NLopt's nlopt_result code
  bool has_confirmation = false;
  TuningEvaluation confirmation;  ///< the best weights re-run without warm start
  JobSpec tuned_job;              ///< the job with the best weights (or the start's when none)
  double seconds = 0.0;

  bool found_feasible() const { return best >= 0; }
  const TuningEvaluation& start() const { return history.front(); }
  /// tune.json: settings, tuned weights, start, best (null when none), confirmation, history.
  nlohmann::json ToJson() const;
};

/// Tunes the job's weights. Bad input (job keys, rotor, bounds) throws std::invalid_argument
/// naming the key; numerical failures are infeasible evaluations, never exceptions.
TuningResult TuneWeights(const JobSpec& job, const TuningOptions& options = {});

/// One evaluation at `weights` (no NLopt): the synthesis job warm-started from `warm_start` (may
/// be null), the response and the constraints. `solution_out` (may be null) receives the
/// Lyapunov solution for the next warm start (left unchanged when the synthesis failed).
TuningEvaluation EvaluateWeights(const JobSpec& job, const Weights& weights,
                                 TuningObjective objective, double stability_margin,
                                 double current_limit, int threads,
                                 const LyapunovSolution* warm_start = nullptr,
                                 LyapunovSolution* solution_out = nullptr,
                                 const std::atomic<bool>* cancel = nullptr);

}  // namespace gyrosyn::synthesis
