// Job files (docs/formats.md, "Job files"): what to run, as TOML (`--job F.toml`) or as JSON with
// the same keys (the HTTP service). Every key is optional and has a default; unknown keys are an
// error; command-line flags override job values.
//
//   rotor = "model/rotors/mbc500.toml"     # relative paths: against the job file's folder
//   [reduction]  method, modes_per_plane (an integer or "auto"), cutoff, stability_margin
//   [weights]    displacement_ref, velocity_ref, current_ref, sensor_noise
//   [synthesis]  grid_points, rate, lyapunov, gamma_mode, solver, lq_speed, certify, sample_time
//   [verification] perturb_ki, perturb_kx (bearing-constant box), model_modes (verification model)
//   [simulation] acceleration, controller, current_limit
//   [tuning]     algorithm, max_evals, objective, stability_margin, current_limit,
//                max_sensitivity, response_points, and per-weight bounds: displacement_ref = [lo,
//                hi], velocity_ref, current_ref, sensor_noise (a weight with bounds is tuned, the
//                others stay fixed; the [weights] value is the start and must lie inside its
//                bounds)
//
// One table of keys (JobKeys()) is the only list of them: the TOML and JSON readers, the
// command-line overrides (each key may name the flag that overrides it), ToJson() and ToToml()
// all go through it. A key's type is checked by the reader; its value rule lives with the
// setting it fills (DesignSettings::Check, SimulationSettings::Check, TuningSettings::Check) and
// is reported at the key's origin.
//
// Bad input throws std::invalid_argument "FILE:LINE: key 'synthesis.grid_points': must be an
// integer ≥ 2 …, got 1" (no line for JSON; "command line: --grid: …" for flags).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyrosyn/simulation/run_up.h"
#include "gyrosyn/synthesis/design.h"

namespace gyrosyn::synthesis {

/// [simulation]: the run-up of `gyrosyn simulate` / `gyrosyn run`.
struct SimulationSettings {
  double acceleration = 26.1;  ///< α, rad/s², > 0
  ControllerChoice controller = ControllerChoice::kBoth;
  double current_limit = 0.0;             ///< A, ≥ 0; 0 = no limit
  std::vector<FieldError> Check() const;  ///< fields named "simulation.*"
};

/// The values of the job key `synthesis.solver`: the registered SDP solvers, then the structured
/// ones ("fast", "fast-barrier").
std::vector<std::string> JobSolverNames();

enum class TuningAlgorithm { kBobyqa, kCobyla, kSbplx, kNelderMead };
/// "bobyqa" | "cobyla" | "sbplx" | "neldermead".
std::string ToString(TuningAlgorithm algorithm);
/// Throws std::invalid_argument naming the accepted values.
TuningAlgorithm ParseTuningAlgorithm(const std::string& name);
std::vector<std::string> TuningAlgorithmNames();

enum class TuningObjective { kResponse, kGamma };
/// "response" | "gamma".
std::string ToString(TuningObjective objective);
TuningObjective ParseTuningObjective(const std::string& name);
std::vector<std::string> TuningObjectiveNames();

/// Bounds [lower, upper] of one tuned weight (0 < lower < upper, same unit as the weight).
struct WeightBounds {
  double lower = 0.0;
  double upper = 0.0;
};
/// [tuning] bounds per weight; unset = the weight stays fixed during tuning.
struct TuningBounds {
  std::optional<WeightBounds> displacement_ref, velocity_ref, current_ref, sensor_noise;
  bool any() const { return displacement_ref || velocity_ref || current_ref || sensor_noise; }
};

/// [tuning]: NLopt weight tuning (gyrosyn/tuning/tuning.h).
struct TuningSettings {
  TuningAlgorithm algorithm = TuningAlgorithm::kBobyqa;
  int max_evals = 50;  ///< ≥ 1
  TuningObjective objective = TuningObjective::kResponse;
  double stability_margin = 1.0;  ///< s⁻¹, ≥ 0: full-model max Re ≤ −margin at every speed
  double current_limit = 0.0;     ///< A, ≥ 0: peak response current limit; 0 = bias current b
  int response_points = 41;       ///< frozen-response speeds in [0, pmax], 2 … 100001
  /// ISO 14839-3 limit on the GS peak sensitivity (full model, every verification speed);
  /// 0 = none (default), else > 1 (e.g. 3 = zone A, 4 = zone B).
  double max_sensitivity = 0.0;
  TuningBounds bounds;  ///< tuned weights; none at all = all four, ×/÷ 10 of start
  std::vector<FieldError> Check() const;  ///< fields named "tuning.*"
};

struct JobSpec {
  std::string source = "<defaults>";  ///< where the job came from, for messages
  /// Rotor file, resolved against the job file's folder; empty = compiled-in MBC500 stand-in.
  std::string rotor;

  DesignSettings design;  ///< [reduction], [weights], [synthesis]
  SimulationSettings simulation;
  TuningSettings tuning;

  /// Where each given key came from, e.g. "reduction.modes_per_plane" →
  /// "job.toml:4: key 'reduction.modes_per_plane'" or "command line: --modes-per-plane".
  std::map<std::string, std::string> origins;
  /// origins[key], or "SOURCE: key 'KEY'" when the key was defaulted.
  std::string Origin(const std::string& key) const;

  /// Every value rule of every setting, and the tuning start values inside their bounds; throws
  /// std::invalid_argument at the first broken rule, naming the key's origin.
  void Validate() const;

  /// As a JSON object with exactly the job keys (round-trips through ParseJobJson).
  nlohmann::json ToJson() const;
  /// The same keys as a TOML job file (numbers at full precision; round-trips through
  /// ParseJobToml). `rotor` is written as stored: make it absolute before writing elsewhere.
  std::string ToToml() const;
};

/// The four tunable weights in a fixed order (displacement_ref, velocity_ref, current_ref,
/// sensor_noise): key name under [weights]/[tuning], [tuning] bounds if any, [weights] start.
struct TunableWeight {
  const char* name;
  std::optional<WeightBounds> bounds;
  double start;
};
std::vector<TunableWeight> TunableWeights(const JobSpec& job);

/// One job key: its dotted name, the command-line flag that overrides it (empty: none) and a
/// one-line help text naming its unit, accepted values and default.
struct JobKeyInfo {
  std::string key;   ///< "synthesis.grid_points"
  std::string flag;  ///< "--grid"
  std::string help;
};
/// Every job key, in the order of the file comment.
const std::vector<JobKeyInfo>& JobKeys();

/// Parses job TOML text. `source` names the file in messages; relative `rotor` paths are
/// resolved against `base_dir` (empty = current directory).
JobSpec ParseJobToml(std::string_view text, const std::string& source,
                     const std::string& base_dir = "");
/// Same keys as JSON (nested objects for the tables).
JobSpec ParseJobJson(const nlohmann::json& job, const std::string& source,
                     const std::string& base_dir = "");
/// Reads a job file: JSON when the name ends in ".json", TOML otherwise. Unreadable → invalid
/// argument naming the file.
JobSpec LoadJobFile(const std::string& path);
/// `path` empty → defaults (JobSpec{}), otherwise LoadJobFile(path).
JobSpec LoadJobFileOrDefault(const std::string& path);

/// A command-line override: the flag's text for job key `key` ("synthesis.grid_points", "41").
/// The text is read as the key's type (an integer, a number, a boolean, a name, a path).
struct JobOverride {
  std::string key;
  std::string text;
  std::string flag = {};  ///< for messages ("--grid"); empty = the key's own flag
};
/// Applies the overrides in order (the origin of each becomes "command line: FLAG"), then
/// Validate(). A bad value throws std::invalid_argument naming the flag.
void ApplyOverrides(const std::vector<JobOverride>& overrides, JobSpec* job);

/// Throws std::invalid_argument unless 1 ≤ r ≤ max_modes (= 2n for the rotor), naming `where`
/// (e.g. "job.toml:4: key 'reduction.modes_per_plane'" or "--modes-per-plane").
void CheckModesPerPlane(int r, int max_modes, const std::string& where);

/// The rules of a job that need its rotor: 1 ≤ r ≤ 2n (unless modes_per_plane = "auto") and
/// synthesis.lq_speed ≤ p_max. Throws std::invalid_argument naming the key's origin (file and
/// line, or flag) followed by `suffix` (e.g. " (rotor 'x')").
void CheckJobForRotor(const JobSpec& job, const model::RotorModel& rotor,
                      const std::string& suffix = "");

}  // namespace gyrosyn::synthesis
