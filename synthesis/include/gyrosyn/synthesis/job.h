// Job files (SPEC §9): what to run, as TOML (`--job F.toml`) or as JSON with the same keys (the
// HTTP service). Every key is optional and defaults as in SPEC §9; unknown keys are an error;
// command-line flags override job values (JobOverrides).
//
//   rotor = "model/rotors/mbc500.toml"     # relative paths: against the job file's folder
//   [reduction]  method, modes_per_plane
//   [weights]    displacement_ref, velocity_ref, current_ref, sensor_noise
//   [synthesis]  grid_points, rate, lyapunov, gamma_mode, solver, certify
//   [simulation] acceleration, controller, current_limit
//   [tuning]     algorithm, max_evals, objective, stability_margin, current_limit,
//                response_points, and per-weight bounds: displacement_ref = [lo, hi], velocity_ref,
//                current_ref, sensor_noise (a weight with bounds is tuned, the others stay fixed;
//                the [weights] value is the start and must lie inside its bounds)
//
// Bad input throws std::invalid_argument "FILE:LINE: key 'synthesis.grid_points': must be an
// integer ≥ 2" (no line for JSON; "command line: --grid: ..." for flags).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/synthesis/gain_scheduling.h"

namespace gyrosyn::synthesis {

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

struct JobSpec {
  std::string source = "<defaults>";  ///< where the job came from, for messages
  /// Rotor file, resolved against the job file's folder; empty = compiled-in MBC500 stand-in.
  std::string rotor;

  // [reduction]
  model::ReductionMethod method = model::ReductionMethod::kModal;
  int modes_per_plane = 3;  ///< r ≥ 1 (≤ 2n, checked against the rotor by CheckModesPerPlane)

  // [weights]
  Weights weights;

  // [synthesis]
  int grid_points = 21;  ///< ≥ 2
  double rate = 26.1;    ///< ν, rad/s², ≥ 0
  LyapunovStructure lyapunov = LyapunovStructure::kAffine;
  GammaMode gamma_mode = GammaMode::kPhysical;
  std::string solver = "ipopt";
  bool certify = false;

  // [simulation]
  double acceleration = 26.1;       ///< rad/s², > 0
  std::string controller = "both";  ///< "gs" | "lq" | "both"
  double current_limit = 0.0;       ///< A, 0 = none

  // [tuning]
  std::string tuning_algorithm = "bobyqa";    ///< "bobyqa" | "cobyla" | "sbplx" | "neldermead"
  int max_evals = 50;                         ///< ≥ 1
  std::string tuning_objective = "response";  ///< "response" | "gamma" (see tuning.h)
  double stability_margin = 1.0;  ///< s⁻¹, ≥ 0: full-model max Re ≤ −margin at every speed
  double tuning_current_limit = 0.0;  ///< A, ≥ 0: peak response current limit; 0 = bias current b
  int response_points = 41;           ///< frozen-response speeds in [0, pmax], ≥ 2
  TuningBounds tuning_bounds;         ///< tuned weights; none at all = all four, ×/÷ 10 of start

  /// Where each given key came from, e.g. "reduction.modes_per_plane" →
  /// "job.toml:4: key 'reduction.modes_per_plane'" or "command line: --modes-per-plane".
  std::map<std::string, std::string> origins;
  /// origins[key], or "SOURCE: key 'KEY'" when the key was defaulted.
  std::string Origin(const std::string& key) const;

  /// The synthesis part (grid, rate, structure, γ mode, weights, solver).
  SynthesisOptions ToSynthesisOptions() const;
  /// As a JSON object with exactly the SPEC §9 keys (round-trips through ParseJobJson).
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

/// Command-line overrides; unset fields keep the job's value. Each is validated with the same
/// rules as the job key, the message naming the flag.
struct JobOverrides {
  std::optional<std::string> rotor;             ///< --rotor (relative to the current directory)
  std::optional<std::string> method;            ///< --method
  std::optional<int> modes_per_plane;           ///< --modes-per-plane
  std::optional<int> grid_points;               ///< --grid
  std::optional<double> rate;                   ///< --rate
  std::optional<std::string> lyapunov;          ///< --lyapunov
  std::optional<std::string> gamma_mode;        ///< --gamma-mode
  std::optional<std::string> solver;            ///< --solver
  std::optional<bool> certify;                  ///< --certify
  std::optional<double> acceleration;           ///< --accel
  std::optional<std::string> controller;        ///< --controller
  std::optional<std::string> tuning_algorithm;  ///< --algorithm
  std::optional<int> max_evals;                 ///< --max-evals
  std::optional<std::string> tuning_objective;  ///< --objective
  std::optional<double> stability_margin;       ///< --stability-margin
  std::optional<double> tuning_current_limit;   ///< --current-limit (tune)
  std::optional<int> response_points;           ///< --response-points
};
void ApplyOverrides(const JobOverrides& overrides, JobSpec* job);

/// Throws std::invalid_argument unless 1 ≤ r ≤ max_modes (= 2n for the rotor), naming `where`
/// (e.g. "job.toml:4: key 'reduction.modes_per_plane'" or "--modes-per-plane").
void CheckModesPerPlane(int r, int max_modes, const std::string& where);

}  // namespace gyrosyn::synthesis
