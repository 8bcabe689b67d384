// Gain tables (docs/synthesis.md): the scheduled controller u = K(p) x̂,
// x̂' = A(p) x̂ + B u + L(p) (y − C x̂), stored at speeds p_k with K, L interpolated linearly in p
// between rows (exact at the rows, clamped outside [p_0, p_N]). All matrices are in the
// coordinates of the reduced plant `plant` (plant coordinates, not the solver's scaled ones).
//
// Plain data: the file forms (gains.json/.mat/.csv/.h) are in gyrosyn/formats/gain_files.h.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/synthesis/bearing_perturbation.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "gyrosyn/synthesis/iso14839.h"
#include "gyrosyn/synthesis/sampled_data.h"

namespace gyrosyn::synthesis {

struct SolverSummary {
  std::string name;
  std::string status = "not_run";  ///< solvers::ToString(SdpStatus)
  double seconds = 0.0;
  int iterations = 0;
  double duality_gap = 0.0;
  /// Over every solve of the job (more than one with --certify refinement rounds).
  int solves = 1;
  double total_seconds = 0.0;
  int total_iterations = 0;
};

/// Wall-clock seconds of each stage of one design (DesignController), for the report and
/// gains.json → stage_seconds: they say what a synthesis spends its time on.
struct StageSeconds {
  double reduction = 0.0;    ///< plane reduction and full model assembly
  double solve = 0.0;        ///< the SDP solve(s), --certify rounds included
  double lower_bound = 0.0;  ///< pointwise LQR bound on the grid
  double observers = 0.0;    ///< filter Riccati equations on the grid
  double lq = 0.0;           ///< fixed-speed LQ baseline
  /// With the deployment checks: the nominal closed loops at the dense speeds, eigendecomposed
  /// once for check 3 (full-model poles) and the ISO margins (verification model).
  double nominal_loops = 0.0;
  double verification = 0.0;  ///< the dense checks (0)-(3)
  double deployment = 0.0;    ///< ISO margins, sampled loops, bearing-constant box
  double total() const {
    return reduction + solve + lower_bound + observers + lq + nominal_loops + verification +
           deployment;
  }
};

/// What verification found (docs/synthesis.md); filled from VerificationReport::Summary().
struct VerificationSummary {
  double lmi_min_eig = 0.0;       ///< min over the dense grid of both LMIs' minimum eigenvalue
  double reduced_max_real = 0.0;  ///< max real closed-loop eigenvalue, reduced plant, s⁻¹
  double full_max_real = 0.0;     ///< same on the full model
  bool lmi_ok = false;
  bool reduced_stable = false;
  bool full_checked = false;  ///< false when no full model was available
  bool full_stable = false;
  int dense_points = 0;
  std::vector<double> lmi_violation_speeds;  ///< rad/s
  std::vector<double> full_unstable_speeds;  ///< rad/s, spillover
  std::string certify = "off";  ///< "off" | "certified after N rounds" | "limit reached …"
  std::string verdict;          ///< VerificationReport::verdict(): passed | not_certified | failed
};

/// The conventional controller (docs/synthesis.md): LTI, designed at p, observer model frozen at
/// A(p).
struct LqController {
  double p = 0.0;
  Eigen::MatrixXd K;  ///< (nu×n)
  Eigen::MatrixXd L;  ///< (n×ny)
  double full_max_real = 0.0;
  bool full_stable = false;
};

/// One order tried by the automatic order search (reduction.modes_per_plane = "auto").
struct OrderTrial {
  int modes_per_plane = 0;
  double gamma = 0.0;          ///< γ of that design (NaN when the design failed)
  double full_max_real = 0.0;  ///< largest Re λ of the GS loop on the full model, s⁻¹ (NaN: failed)
  bool full_stable = false;   ///< full_max_real ≤ −stability_margin
  double seconds = 0.0;       ///< wall time of that design incl. verification, s
  bool warm_started = false;  ///< the solve started from the previous order's solution
  std::string note;           ///< why it was rejected (empty when accepted)
};

/// The sampled loop of one discrete controller on the full model (gyrosyn/synthesis/deployment.h).
struct SampledCheck {
  bool checked = false;
  double sample_time = 0.0;             ///< s
  bool stable = false;                  ///< every closed-loop eigenvalue inside the unit circle
  double max_abs_eig = 0.0;             ///< max over speeds of the spectral radius
  std::vector<double> unstable_speeds;  ///< rad/s
  IsoMargin iso;                        ///< ISO 14839-3 margin of the sampled loop
};
/// `synth --sample-time Ts`: the discrete controllers and their sampled-loop verification.
struct SampledDesign {
  DiscreteController gs;  ///< on the table speeds (empty = no sample time)
  DiscreteController lq;  ///< one row at lq.p
  SampledCheck gs_check, lq_check;
  bool empty() const { return gs.empty(); }
};

/// The model the deployment checks ran on (docs/synthesis.md#verification-model). Fine meshes
/// are checked on a modal truncation of the full model (verification.model_modes); its error is
/// then measured against the full model on the nominal loops and reported here.
struct VerificationModelReport {
  bool reduced = false;     ///< false: every check ran on the full model itself
  int modes_per_plane = 0;  ///< of the verification model (0 when not reduced)
  int states = 0;           ///< plant states of the model the checks ran on
  int full_states = 0;      ///< plant states of the full model (0: no checks run or recorded)
  /// max over the speeds where both were computed of |max Re λ(verification model) − max Re
  /// λ(full model)|, s⁻¹, of the nominal GS and LQ loops.
  double gs_max_real_error = 0.0, lq_max_real_error = 0.0;
  /// "all": check 3's full-model poles at every dense speed; "grid": at `exact_pole_speeds` of
  /// them (FullPoles in deployment.h), the verification model's elsewhere.
  std::string full_poles = "all";
  int exact_pole_speeds = 0;  ///< dense speeds with the full model's poles (reduced only)
  int dense_speeds = 0;       ///< dense speeds in all (reduced only)
  /// max over `peak_speeds` of |peak |S|(verification model) − peak |S|(full model)|.
  double gs_peak_error = 0.0, lq_peak_error = 0.0;
  /// rad/s: 0, p_max and the speeds of the worst nominal peaks on the verification model.
  std::vector<double> peak_speeds;
};

struct GainTable {
  std::vector<double> speeds;      ///< p_k, rad/s, strictly ascending
  std::vector<Eigen::MatrixXd> K;  ///< K(p_k), (nu×n)
  std::vector<Eigen::MatrixXd> L;  ///< L(p_k), (n×ny)
  std::vector<double> grid;        ///< synthesis speeds (may differ from `speeds`)
  double gamma = 0.0;
  double gamma_lower_bound = 0.0;
  SynthesisOptions options;
  model::LpvPlant plant;   ///< the reduced plant the gains were designed on
  std::string rotor_path;  ///< rotor file; empty = compiled-in MBC500 stand-in
  std::string rotor_name;
  LyapunovSolution solution;  ///< plant coordinates (for the LMI re-check)
  SolverSummary solver;
  LqController lq;
  VerificationSummary verification;
  /// The automatic order search, in the order tried (empty when r was given).
  std::vector<OrderTrial> order_selection;
  /// ISO 14839-3 margins of the continuous loops on the full model (checked = false: not run).
  IsoMargin iso_gs, iso_lq;
  SampledDesign sampled;             ///< empty unless a sample time was given
  PerturbationSummary perturbation;  ///< bearing-constant box (checked = false: not run)
  VerificationModelReport verification_model;  ///< what the deployment checks ran on
  StageSeconds stage_seconds;  ///< where the design's time went (not read back by verify)

  int states() const { return plant.states(); }
  int inputs() const { return plant.inputs(); }
  int outputs() const { return plant.outputs(); }
  /// K(p), L(p) by linear interpolation in p (exact at the table speeds, clamped outside).
  Eigen::MatrixXd GainAt(double p) const;
  Eigen::MatrixXd ObserverGainAt(double p) const;
  /// Throws std::invalid_argument (prefixed with `source`) on inconsistent sizes or speeds.
  void Validate(const std::string& source) const;
};

/// Linear interpolation of `values` at `p` over ascending `speeds` (clamped outside).
Eigen::MatrixXd InterpolateLinear(const std::vector<double>& speeds,
                                  const std::vector<Eigen::MatrixXd>& values, double p);

/// The table re-sampled on `points` equally spaced speeds in [0, pmax]: K from the Lyapunov
/// solution K(p) = Y X⁻¹, L by re-designing the observer. ok = false (message) on a Riccati
/// failure. The synthesis grid `grid` is kept.
bool RefineOutputGrid(int points, GainTable* table, std::string* message);

}  // namespace gyrosyn::synthesis
