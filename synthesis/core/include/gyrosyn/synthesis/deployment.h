// The deployment checks of a gain table on the FULL model (docs/synthesis.md): ISO 14839-3
// margins of the continuous loops, the sampled-data controllers and their sampled loops, the
// largest safe sample time, and the bearing-constant box. For the gain-scheduled controller
// (K(p), L(p) interpolated, observer model at p) and the conventional LQ controller (LTI at lq.p).
//
// Formulas: gyrosyn/synthesis/iso14839.h (sensitivity, zones), sampled_data.h (ZOH, one-sample
// delay), bearing_perturbation.h (ki, kx box).
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {

/// verification.model_modes = "auto": the full model up to kAutoFullModelStates plant states,
/// beyond that a modal truncation with max(2r, 12) modes per plane (at most 2n).
constexpr int kVerificationModesAuto = -1;
/// verification.model_modes = "full": every check on the full model, whatever its size.
constexpr int kVerificationModesFull = 0;
constexpr int kAutoFullModelStates = 200;

/// Where check 3 (the full model's closed-loop poles) is evaluated when the deployment checks
/// run on a reduced verification model (job key verification.full_poles; without a verification
/// model every dense speed is exact anyway, from the nominal loops):
/// - kAll: the full model at every dense speed;
/// - kGrid: the full model at every kFullPolesStride-th dense speed (the synthesis grid's
///   spacing, both ends included), at the verification model's worst speeds, and wherever the
///   verification model's max Re λ lies within kUndecidedErrorFactor times the measured error of
///   zero or of the worst full-model value (or is unknown), until no such speed is left;
///   elsewhere the verification model's value, whose error measured at the exact speeds is
///   reported. The verdict and the worst max Re λ are then the full model's unless the error
///   between the exact speeds exceeds ten times the error measured at them.
enum class FullPoles { kGrid, kAll };
constexpr int kFullPolesStride = 10;
/// A verification-model figure within this many times the model's measured error of zero does
/// not decide a verdict: a box corner is then reported UNDECIDED, a check-3 speed is computed on
/// the full model.
constexpr double kUndecidedErrorFactor = 10.0;
std::vector<std::string> FullPolesNames();          ///< {"grid", "all"}
std::string ToString(FullPoles mode);               ///< "grid" / "all"
FullPoles ParseFullPoles(const std::string& name);  ///< throws std::invalid_argument

/// Job keys synthesis.sample_time, verification.perturb_ki, verification.perturb_kx,
/// verification.model_modes.
struct DeploymentSettings {
  std::optional<double> sample_time;  ///< Ts, s (0 < Ts ≤ 0.1); unset = continuous only
  double perturb_ki = 0.10;           ///< δ_ki in [0, 0.9]; 0 and δ_kx = 0: no box
  double perturb_kx = 0.20;           ///< δ_kx in [0, 0.9]
  /// Modes per plane of the verification model the deployment checks run on (ISO margins, box,
  /// sampled loops): kVerificationModesAuto, kVerificationModesFull or r_v ≥ 1 (≤ 2n, checked
  /// against the rotor by VerificationModes). The full-model poles of verification check 3 are
  /// always computed on the full model.
  int verification_modes = kVerificationModesAuto;
  /// Where check 3 evaluates the full model when verification_modes gives a reduced model.
  FullPoles full_poles = FullPoles::kGrid;
  /// Run control, not a job key of its own: the speeds of every check are shared among this
  /// many threads (synthesis.threads); each speed is computed alone and the results are
  /// combined in speed order, so every figure is the same for any count.
  int threads = 1;
  std::vector<FieldError> Check() const;
};

enum class ControllerKind { kGainScheduled, kLq };

/// The rule of an explicit r_v (`requested` ≥ 1) for a design with `design_modes` per plane
/// (1 when the order is still to be searched) on `rotor`: r ≤ r_v ≤ 2n. Empty when it holds,
/// else the message without a key ("must be an integer in [r, 2n] = [3, 6] …, got 9").
std::string VerificationModesRule(int requested, const model::RotorModel& rotor, int design_modes);

/// The modes per plane the deployment checks of a design with `design_modes` per plane run on
/// for `requested` (DeploymentSettings::verification_modes): 0 = the full model. Throws
/// std::invalid_argument (key verification.model_modes) when VerificationModesRule fails.
int VerificationModes(int requested, const model::RotorModel& rotor, int design_modes);

/// The plant the deployment checks run on: FullModel(rotor) for modes = 0, else the modal
/// reduction with `modes` per plane (gyro links reconnected exactly, as for the design plant).
model::LpvPlant VerificationPlant(const model::RotorModel& rotor, int modes);

/// ISO margin of the continuous loop of `kind` on `full` at `speeds`. Stops early (checked =
/// false) when `cancel` is raised.
IsoMargin ContinuousIsoMargin(const GainTable& table, const model::LpvPlant& full,
                              ControllerKind kind, const std::vector<double>& speeds,
                              const std::atomic<bool>* cancel = nullptr);

/// Max real closed-loop eigenvalue of `kind` on `full` over `speeds` (and the ISO margin).
struct ContinuousCheck {
  double max_real = 0.0;
  bool stable = false;
  IsoMargin iso;
  /// max Re of the closed-loop eigenvalues at each speed (NaN where the QR algorithm failed).
  std::vector<double> per_speed_max_real;
};
ContinuousCheck CheckContinuousLoop(const GainTable& table, const model::LpvPlant& full,
                                    ControllerKind kind, const std::vector<double>& speeds,
                                    const std::atomic<bool>* cancel = nullptr, int threads = 1);

/// The discrete controllers at Ts (GS on the table speeds, LQ at lq.p); checks left unrun.
SampledDesign DiscretiseGainTable(const GainTable& table, double Ts);

/// The sampled loop of `controller` on `full` (ZOH at the controller's Ts) at `speeds`;
/// `scheduled` = the controller follows p (GS), else it stays at its one speed (LQ).
SampledCheck CheckSampledLoop(const DiscreteController& controller, bool scheduled,
                              const model::LpvPlant& full, const std::vector<double>& speeds,
                              const std::atomic<bool>* cancel = nullptr);

/// The largest Ts at which the sampled GS loop is stable with an ISO zone no worse than
/// `max_zone` at every speed: from 100 µs, doubled or halved until bracketed (1 µs … 0.1 s),
/// then bisected in log Ts until hi/lo < 1 + rel_tol; `sample_time` is the last passing value.
struct MaxSampleTime {
  bool found = false;        ///< false: even 1 µs fails, or (bounded) 0.1 s still passes
  double sample_time = 0.0;  ///< s
  double failing = 0.0;      ///< s, the smallest failing value tried (0 when none)
  IsoZone max_zone = IsoZone::kB;
  SampledCheck at_limit;  ///< the check at sample_time
  int evaluations = 0;
  std::string message;
};
MaxSampleTime FindMaxSampleTime(const GainTable& table, const model::LpvPlant& full,
                                const std::vector<double>& speeds, IsoZone max_zone,
                                double rel_tol = 0.01);

/// Both controllers on the full model of `rotor` with the bearing constants at the nominal
/// point and the four corners (±ki, ±kx) of the box, at `speeds`. `nominal` (may be null): the
/// nominal point already computed on the same speeds.
/// `verification_modes` (0 = full): each corner's model is VerificationPlant of the perturbed
/// rotor.
PerturbationSummary CheckBearingBox(const GainTable& table, const model::RotorModel& rotor,
                                    double ki, double kx, const std::vector<double>& speeds,
                                    const std::atomic<bool>* cancel = nullptr,
                                    const PerturbationCorner* nominal = nullptr, int threads = 1,
                                    int verification_modes = 0);

/// The nominal continuous loops of both controllers (LQ only if the table has one) on `full` at
/// the dense verification speeds, one eigendecomposition per loop: the ISO margins of
/// RunDeploymentChecks and, through poles(), the full-model poles of verification check 3.
/// checked = false when cancelled.
///
/// With a verification model (`verification` not null): gs/lq (ISO margins) come from it; the
/// full model's closed-loop eigenvalues (eigenvalues only) are computed at every dense speed
/// (`full_poles` = kAll) or at the speeds FullPoleSpeeds picks (kGrid), into
/// full_gs/lq_max_real, with the verification model's values at the other speeds (poles()
/// returns those, `exact` says which are the full model's); and the full model's sensitivity
/// peaks at model.peak_speeds. Their differences at the exact speeds are the verification
/// model's measured error in `model`.
struct NominalLoops {
  bool checked = false;
  std::vector<double> speeds;
  ContinuousCheck gs, lq;
  VerificationModelReport model;
  std::vector<double> full_gs_max_real, full_lq_max_real;  ///< per speed (reduced model only)
  std::vector<bool> exact;  ///< per speed: full_*_max_real is the full model's (reduced only)
  FullModelPoles poles() const;
};
NominalLoops CheckNominalLoops(const GainTable& table, const model::LpvPlant& full,
                               const std::atomic<bool>* cancel = nullptr, int threads = 1,
                               const model::LpvPlant* verification = nullptr,
                               FullPoles full_poles = FullPoles::kAll);

/// kGrid's first pass: the dense-speed indices where the full model is evaluated before its
/// error is known: every `stride`-th of `count` speeds, the last one, and `worst` (indices of
/// the verification model's worst speeds; out-of-range entries ignored); sorted, unique.
std::vector<size_t> FullPoleSpeeds(size_t count, int stride, const std::vector<size_t>& worst);
/// kGrid's second pass: the indices not yet exact (`exact`) where `reduced` (the verification
/// model's max Re λ per speed, NaN where unknown) decides neither stability nor the worst
/// value: NaN, or reduced[k] ≥ min(0, worst) − kUndecidedErrorFactor·error, `worst` being the
/// largest full-model value found so far.
std::vector<size_t> UndecidedPoleSpeeds(const std::vector<double>& reduced,
                                        const std::vector<bool>& exact, double error, double worst);

/// Everything above that `settings` asks for, stored in `table` (iso_gs, iso_lq, sampled,
/// perturbation, verification_model), on the dense verification speeds and on the verification
/// model of settings.verification_modes. `nominal`, when given and checked on the same speeds
/// and model, replaces the nominal loops' own check. Returns false when cancelled.
bool RunDeploymentChecks(const DeploymentSettings& settings, const model::RotorModel& rotor,
                         const model::LpvPlant& full, GainTable* table,
                         const std::atomic<bool>* cancel = nullptr,
                         const NominalLoops* nominal = nullptr);

/// Human-readable summary of the table's deployment results (empty when none were run).
std::string DeploymentReport(const GainTable& table);

}  // namespace gyrosyn::synthesis
