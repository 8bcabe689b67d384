// Gain-scheduled LQ synthesis from parameter-dependent LMIs (docs/synthesis.md).
//
// Normalised speed θ = p / pmax ∈ [0, 1]; X(θ) = X0 + θ XP, Y(θ) = Y0 + θ YP, K(θ) = Y X⁻¹,
// u = K x. For every grid θ_k and rate vertex θ̇ ∈ {−ν/pmax, +ν/pmax}:
//   LMI1: [[−He(A(θ)X + B Y) + θ̇ XP, X Qhᵀ, Yᵀ], [Qh X, I, 0], [Y, 0, R⁻¹]] ≻ 0
//   LMI2: [[Z, B_wᵀ], [B_w, X(θ)]] ≻ 0,   minimise γ = trace(Z).
// Weights: Qh = [C / y_ref; Cv / v_ref], R = I / i_ref². B_w = B / ki (physical) or I (paper).
// Solved in scaled coordinates x̃ = T x (LpvPlant::state_scale); results are in plant coordinates.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/solvers/sdp_problem.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/synthesis/status.h"

namespace gyrosyn::synthesis {

/// A broken rule of a setting: `field` is the setting's job key ("synthesis.grid_points"),
/// `rule` says what it must be and what it was ("must be an integer ≥ 2 …, got 1").
struct FieldError {
  std::string field;
  std::string rule;
  std::string ToString() const { return field + ": " + rule; }
};

enum class LyapunovStructure { kAffine, kConstant, kPaper };
enum class GammaMode { kPhysical, kPaper };
std::string ToString(LyapunovStructure s);  ///< "affine" | "constant" | "paper"
std::string ToString(GammaMode m);          ///< "physical" | "paper"
/// Throw std::invalid_argument naming the accepted values.
LyapunovStructure ParseLyapunovStructure(const std::string& name);
GammaMode ParseGammaMode(const std::string& name);
std::vector<std::string> LyapunovStructureNames();
std::vector<std::string> GammaModeNames();

/// Largest synthesis grid (a bound on the work of one design: two LMI blocks per point).
inline constexpr int kMaxGridPoints = 2001;

/// Physical weights (docs/synthesis.md); defaults in docs/formats.md (job keys).
struct Weights {
  double displacement_ref = 1e-4;  ///< y_ref, m
  double velocity_ref = 0.1;       ///< v_ref, m/s
  double current_ref = 0.5;        ///< i_ref, A
  double sensor_noise = 1e-4;      ///< σ_y, m (observer only)
};

struct SynthesisOptions {
  int grid_points = 21;  ///< equally spaced in [0, pmax] inclusive, ≥ 2
  double rate = 26.1;    ///< ν, bound on |dp/dt|, rad/s², ≥ 0
  LyapunovStructure lyapunov = LyapunovStructure::kAffine;
  GammaMode gamma_mode = GammaMode::kPhysical;
  Weights weights;
  /// A backend of the solver registry (solvers::SdpSolverNames(): ipopt, newton, fast,
  /// fast-barrier, csdp, sdpa, dsdp), given the structured LMI problem; the native backends
  /// solve it in its structured form, the external programs get its SDPA export.
  std::string solver = "ipopt";
  /// Extra synthesis speeds (rad/s) beyond the uniform grid (used by --certify refinement).
  std::vector<double> extra_speeds;
  /// Design speed of the conventional LQ baseline (state feedback and observer at one fixed
  /// speed, lq.h), rad/s; finite ≥ 0 here, ≤ p_max checked where the rotor is known.
  double lq_speed = 1042.0;
  /// Run control, not part of the problem: called once per solver iteration (phase, iteration,
  /// objective, gap) and polled for cancellation (status kCancelled). Passed to the SDP solver.
  std::function<void(const solvers::SdpProgress&)> progress;
  const std::atomic<bool>* cancel = nullptr;
  /// Threads of the native backends' Newton/Schur matrix assembly (SdpOptions::threads, 1 …
  /// 256); run control too: γ is bit-identical for any count.
  int threads = 1;
  /// Broken rules, fields named by their job keys: "synthesis.grid_points" (2 … kMaxGridPoints),
  /// "synthesis.rate" (finite ≥ 0), "weights.*" (finite > 0), "synthesis.solver" (a registered
  /// solver), "synthesis.extra_speeds" (finite ≥ 0), "synthesis.lq_speed" (finite ≥ 0),
  /// "synthesis.threads" (1 … 256). Empty = valid.
  std::vector<FieldError> Check() const;
  /// Throws std::invalid_argument with the first broken rule of Check().
  void Validate() const;
};

/// The LMIs as an SDP (SDPA convention, optimal value = γ) plus how to read a solution back.
struct GainScheduledLmi {
  solvers::SdpProblem sdp;
  std::vector<double> speeds;  ///< synthesis grid p_k (rad/s), ascending
  Eigen::VectorXd scale;       ///< T diagonal used (x̃ = T x)
  Eigen::MatrixXd Bw;          ///< (n×nw) disturbance input in plant coordinates
  int n = 0, nu = 0, nw = 0;
};
GainScheduledLmi BuildGainScheduledLmi(const model::LpvPlant& plant, const SynthesisOptions& opts);

/// Decision variables in plant coordinates.
struct LyapunovSolution {
  Eigen::MatrixXd X0, XP, Y0, YP, Z;
  /// K(p) = Y(θ) X(θ)⁻¹ with θ = p / pmax.
  Eigen::MatrixXd Gain(double p, double pmax) const;
};

struct SynthesisResult {
  /// kOk when the solver reached optimal (or inaccurate but certified at the grid points),
  /// kCancelled, or kSolverFailed (details in `solver`).
  Status status;
  bool ok() const { return status.ok(); }
  std::string note;    ///< when ok: how it got there (warm start used or not, fallback taken)
  double gamma = 0.0;  ///< trace(Z), the guaranteed cost bound
  solvers::SdpResult solver;       ///< backend result (status, time, iterations, gap)
  LyapunovSolution solution;       ///< plant coordinates
  std::vector<double> speeds;      ///< grid p_k
  std::vector<Eigen::MatrixXd> K;  ///< K(p_k), plant coordinates, (nu×n)
};

/// Builds and solves. `warm_start` (may be null) is a previous solution of a related problem
/// (same plant size), used to start the barrier solvers.
SynthesisResult SynthesiseGainScheduled(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                        const LyapunovSolution* warm_start = nullptr);

/// Minimum eigenvalues of LMI1 (over both rate vertices) and LMI2 at speed p for a solution.
/// Evaluated in the scaled coordinates of the synthesis (x̃ = T x, Z = Dz Z̃ Dz): a congruence of
/// the plant-coordinate LMIs, so the signs agree and the values are well conditioned. Throws
/// std::invalid_argument for p outside [0, pmax] or a solution of the wrong size.
struct LmiCheck {
  double lmi1_min_eig = 0.0;
  double lmi2_min_eig = 0.0;
};
LmiCheck CheckLmis(const model::LpvPlant& plant, const SynthesisOptions& opts,
                   const LyapunovSolution& solution, double p);

}  // namespace gyrosyn::synthesis
