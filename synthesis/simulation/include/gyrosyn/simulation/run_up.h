// Run-up simulation of the FULL rotor model under an observer-based controller
// (docs/synthesis.md#run-up-simulation-and-unbalance-response).
//
// Plant (full model, docs/model.md) and controller (designed on a reduced plant A_r, B_r, C_r):
//   ẋ  = A(p) x + B u + Bd f,                    y = C x            (sensors, m)
//   x̂' = A_r(p̂) x̂ + B_r u + L (y − C_r x̂),      u = sat(K x̂)       (currents, A)
// with the rotating unbalance force (docs/model.md#unbalance), spin angle φ = φ0 + ∫p dt:
//   f_h = U (p² cos φ + ṗ sin φ),  f_v = −U (p² sin φ − ṗ cos φ),
// which turns with the spin (from v towards h) and drives the forward whirl,
// and the speed ramp p(t) = p0 + α t. The gain-scheduled (GS) controller uses p̂ = p (measured
// speed) and K(p), L(p) interpolated from the gain table; the conventional controller is fully
// LTI: fixed K, L and the observer model frozen at A_r(p_lq) ("designed at the fixed
// speed p = 1042").
//
// Integrator (exact exponential, no stability limit): time is cut into segments over which the
// speed changes by `speed_step`; in a segment the loop matrix is frozen at the segment's midpoint
// speed p̄ (exponential midpoint rule, second order in the segment length) and discretised exactly
// by one matrix exponential of the loop augmented with the unbalance oscillator (Van Loan):
//   z_{k+1} = Φ(p̄) z_k + Γ(p̄) g_k,   z = [x; x̂],
// where g_k = U [p² cos φ + α sin φ; −(p² sin φ − α cos φ)] is evaluated with the exact spin angle
// at the step start and the exact speed at the step midpoint, so the unbalance phase never drifts.
// Sub-steps resolve `samples_per_revolution` points per revolution at p̄. Highest retained and
// truncated modes and fast observer poles are integrated exactly (the exponential is computed on
// a LAPACK-balanced matrix). With a current limit, a sub-step whose commanded current saturates
// holds the applied currents constant over that sub-step (zero-order hold, first order in h).
//
// Outcomes are results, not exceptions: a run whose sensor displacement exceeds
// `divergence_bound` or whose state stops being finite stops with diverged = true and the time and
// speed where it happened. Invalid options / mismatched sizes throw std::invalid_argument at entry.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::model {
struct RotorModel;
}

namespace gyrosyn::synthesis {

/// Which controllers a run-up simulates: the gain-scheduled one, the conventional LQ one, or both.
enum class ControllerChoice { kGs, kLq, kBoth };
/// "gs" | "lq" | "both".
std::string ToString(ControllerChoice choice);
/// Throws std::invalid_argument naming the accepted values.
ControllerChoice ParseControllerChoice(const std::string& name);
std::vector<std::string> ControllerChoiceNames();

/// Rotating unbalance (docs/model.md#unbalance): U (kg·m) on the node of the full model's Bd,
/// initial phase φ0.
struct Unbalance {
  double magnitude = 0.0;  ///< U, kg·m
  double phase = 0.0;      ///< φ0, rad
};
/// The rotor file's [unbalance] (zero magnitude when the rotor has no unbalance element).
Unbalance RotorUnbalance(const model::RotorModel& rotor);

/// Observer-based output feedback u = K x̂, x̂' = A_r(p̂) x̂ + B_r u + L (y − C_r x̂).
struct ObserverController {
  std::string name;                ///< "gs" | "lq" (labels outputs)
  model::LpvPlant design;          ///< the reduced plant the controller was designed on
  std::vector<double> speeds;      ///< schedule speeds, ascending (one entry for an LTI one)
  std::vector<Eigen::MatrixXd> K;  ///< (nu×n_r) per speed
  std::vector<Eigen::MatrixXd> L;  ///< (n_r×ny) per speed
  bool scheduled = true;           ///< false: LTI, observer model frozen at `fixed_speed`
  double fixed_speed = 0.0;        ///< rad/s, observer-model speed when !scheduled

  /// Gains at measured speed p (linear interpolation, clamped) and the observer-model speed p̂.
  void At(double p, Eigen::MatrixXd* K_out, Eigen::MatrixXd* L_out, double* p_observer) const;
  /// Throws std::invalid_argument when sizes are inconsistent with each other or with `full`.
  void Validate(const model::LpvPlant& full, const std::string& source) const;
};
/// The gain-scheduled controller of a table: K(p), L(p) at the table speeds, p̂ = p.
ObserverController GainScheduledController(const GainTable& table);
/// The table's conventional LQ controller (table.lq): LTI, observer model at A_r(lq.p).
/// Throws std::invalid_argument when the table holds no LQ controller.
ObserverController ConventionalController(const GainTable& table);

/// Closed-loop matrix of [x; x̂] at speed p without saturation ((n + n_r) square).
Eigen::MatrixXd LoopMatrix(const model::LpvPlant& full, const ObserverController& controller,
                           double p);

struct RunUpOptions {
  double p0 = 0.0;                  ///< rad/s, speed at t = 0
  double p1 = -1.0;                 ///< rad/s, final speed; < 0 means the full model's pmax
  double acceleration = 26.1;       ///< α, rad/s²; > 0 ramps p0 → p1; 0 holds p0 for `duration`
  double duration = 0.0;            ///< s, simulated time when acceleration == 0
  double speed_step = 2.0;          ///< Δp (rad/s) per re-discretisation; when α == 0 one segment
  int samples_per_revolution = 32;  ///< sub-steps per revolution at the segment speed
  double max_step = 1e-3;           ///< s, upper bound on a sub-step (low speeds)
  double current_limit = 0.0;       ///< A, |u_i| ≤ limit; 0 = no limit
  double divergence_bound = 1.0;    ///< m, any sensor |y_i| beyond this → diverged
  int output_samples = 4000;        ///< rows of the decimated time series (≥ 2)
  int monitor_output = 0;           ///< sensor whose peak is reported (0 = left horizontal)
  /// Window (rad/s) for the "peak near the first critical speed"; empty (lo ≥ hi) = whole run.
  double window_lo = 0.0, window_hi = 0.0;
  Eigen::VectorXd initial_state;     ///< x(0) of the full model (empty = 0)
  Eigen::VectorXd initial_estimate;  ///< x̂(0) (empty = 0)
  /// Called with the fraction done in [0, 1] about every 1 % (may be empty).
  std::function<void(double)> progress;

  /// Final speed after resolving p1 < 0 against `pmax`.
  double FinalSpeed(double pmax) const { return p1 < 0.0 ? pmax : p1; }
  /// Simulated time span for `pmax`.
  double Duration(double pmax) const;
  /// False with a message ("acceleration: must be ≥ 0, got −1") when out of range.
  bool IsValid(double pmax, std::string* error) const;
};

/// Decimated time series: one row per output sample; `y_envelope` holds max |y_i| since the
/// previous row (so plots of the envelope never alias at high speed).
struct TimeSeries {
  std::vector<double> t;       ///< s
  std::vector<double> p;       ///< rad/s
  Eigen::MatrixXd y;           ///< (rows×ny) sensor displacements, m (instantaneous)
  Eigen::MatrixXd u;           ///< (rows×nu) applied currents, A (instantaneous)
  Eigen::MatrixXd y_envelope;  ///< (rows×ny) max |y_i| over the row's interval, m
  int rows() const { return static_cast<int>(t.size()); }
};

struct RunUpResult {
  std::string controller;  ///< ObserverController::name
  bool diverged = false;
  double diverged_time = 0.0;   ///< s (when diverged)
  double diverged_speed = 0.0;  ///< rad/s (when diverged)
  std::string message;          ///< "completed …" or "diverged at t = … s, p = … rad/s"
  TimeSeries series;
  double peak_displacement = 0.0;         ///< max |y_monitor| over the run, m
  double peak_speed = 0.0;                ///< rad/s where it occurs
  double peak_time = 0.0;                 ///< s
  double window_peak_displacement = 0.0;  ///< max |y_monitor| within [window_lo, window_hi]
  double window_peak_speed = 0.0;
  Eigen::VectorXd peak_sensor;  ///< (ny) max |y_i| per sensor, m
  double peak_current = 0.0;    ///< max |u_i| over all channels (applied), A
  double peak_current_speed = 0.0;
  long saturated_steps = 0;  ///< sub-steps with at least one saturated channel
  double saturated_seconds = 0.0;
  double first_saturation_time = -1.0;  ///< s, −1 when never saturated
  long steps = 0;                       ///< sub-steps taken
  int discretisations = 0;              ///< matrix exponentials computed
  double final_time = 0.0;              ///< s (T, or the divergence time)
  double wall_seconds = 0.0;
  /// One-line summary for logs.
  std::string BriefReport() const;
};

/// Simulates the full model `full` (with its unbalance input Bd) under `controller`.
/// Throws std::invalid_argument on invalid options or inconsistent sizes.
RunUpResult SimulateRunUp(const model::LpvPlant& full, const Unbalance& unbalance,
                          const ObserverController& controller, const RunUpOptions& options);

}  // namespace gyrosyn::synthesis
