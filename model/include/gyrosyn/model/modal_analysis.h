// Rotordynamic analysis of the uncontrolled full model (docs/rotors.md): complex modes at a
// frozen speed with their whirl direction and mode shapes, critical speeds, and the undamped
// critical-speed map. Works with or without magnetic bearings (AMBs contribute only their
// negative stiffness: no control is applied).
//
// Model (docs/model.md), both planes, q = [q_h; q_v] (4n DOFs):
//   M2 q̈ + (C2 + p G) q̇ + K2 q = 0,  M2 = blkdiag(M, M),  G = [[0, −Jp], [Jp, 0]],
//   K2 = [[Kh, Khv], [Kvh, Kv]],  C2 = [[C_m + Ch, Chv], [Cvh, C_m + Cv]].
// Eigenvalues λ of A(p) = [[0, I], [−M2⁻¹K2, −M2⁻¹(C2 + pG)]] are computed by shift-invert,
// (A − σI)⁻¹ with σ = −1 s⁻¹, so the low modes are accurate to rounding even next to very stiff
// supports: a dense eigensolver for small models (≤ kDenseModalStates states, or ≤
// kDenseModalNodes nodes when more than a quarter of all modes is wanted), otherwise Arnoldi
// (Spectra) on a sparse LU of K2 + σ(C2 + pG) + σ²M2 (the low-rank modal damping by Woodbury).
//
// Whirl. A mode's displacement at node i is h_i(t) = Re(a e^{λt}), v_i(t) = Re(b e^{λt}). At the
// node of largest orbit (|a|² + |b|² largest; the slopes θ when the mode has no displacement, e.g.
// the nutation of a single disk)
//   whirl_hv = −2 Im(conj(a) b) / (|a|² + |b|²) ∈ [−1, 1]
// is +1 for a circular orbit turning from h towards v, −1 from v towards h, 0 for a straight line.
// Under G(p) = p·[[0, −Jp], [Jp, 0]] the spin turns from v towards h, so FORWARD whirl (co-rotating
// with the spin, the rising Campbell branches, h(t) = v(t − π/(2ω))) has whirl_hv < 0;
// |whirl_hv| < threshold is PLANAR (at p = 0 every mode of an isotropic rotor, elliptical orbits on
// anisotropic supports). Real eigenvalues (non-oscillating) are planar.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {

/// Size limits of ModesAtSpeed's dense path (see the file comment).
inline constexpr int kDenseModalStates = 160;
inline constexpr int kDenseModalNodes = 100;

enum class Whirl { kForward, kBackward, kPlanar };
/// "forward" | "backward" | "planar".
std::string ToString(Whirl whirl);

/// The orbit at the node of largest amplitude (see the file comment).
struct WhirlMeasure {
  double whirl_hv = 0.0;     ///< +1 circular h → v, −1 circular v → h, 0 planar
  int node = -1;             ///< 0-based node of the largest orbit
  bool from_slopes = false;  ///< the displacements vanish: judged on the slopes θ
};
/// `qh`, `qv`: complex DOF amplitudes of one plane each, [w1 θ1 … wn θn] (2n).
WhirlMeasure MeasureWhirl(const Eigen::VectorXcd& qh, const Eigen::VectorXcd& qv);
/// Forward when whirl_hv has the sign of `spin_hv` (−1: the spin turns v → h), planar below
/// `threshold`.
Whirl ClassifyWhirl(double whirl_hv, double threshold = 0.05, int spin_hv = -1);

/// One eigenpair of A(p) (for a complex pair: the member with Im λ > 0).
struct RotorMode {
  std::complex<double> eigenvalue;  ///< λ, 1/s
  double frequency = 0.0;           ///< |λ|, rad/s
  double damped_frequency = 0.0;    ///< Im λ ≥ 0, rad/s (what a Campbell diagram plots)
  double damping_ratio = 0.0;       ///< −Re λ / |λ| (< 0: unstable)
  bool oscillatory = true;          ///< Im λ > 0 (false: a real eigenvalue)
  WhirlMeasure orbit;
  Whirl whirl = Whirl::kPlanar;
  /// Mode shape, DOF amplitudes per plane (2n each), scaled so that the largest orbit
  /// semi-major axis over the nodes is 1 and the larger component at the whirl node is real > 0.
  Eigen::VectorXcd shape_h, shape_v;
};

/// Eigensolver of ModesAtSpeed: automatic (see the file comment), or forced.
enum class ModalSolver { kAuto, kDense, kArnoldi };

struct ModesAtSpeedOptions {
  int count = 12;                 ///< lowest modes (by |λ|) returned
  double max_frequency = 0.0;     ///< > 0: instead return every mode with |λ| ≤ this
  double whirl_threshold = 0.05;  ///< |whirl_hv| below this → planar
  bool shapes = true;             ///< fill shape_h / shape_v
  ModalSolver solver = ModalSolver::kAuto;
  bool IsValid(std::string* error) const;
};

/// Modes of the full model frozen at speed p (rad/s), ascending |λ|. Rigid-body zeros of a free
/// rotor (fewer than two nodes carry supports or AMBs) are excluded: |λ| below 100 times the
/// rounding level shown by the two rigid free–free modes of (K0, M), at least 1e-5 s⁻¹. Throws
/// std::invalid_argument for bad options or p, std::runtime_error when the eigensolver fails.
std::vector<RotorMode> ModesAtSpeed(const RotorModel& rotor, double p,
                                    const ModesAtSpeedOptions& options = {});

/// Orbit of one node of a mode: semi-axes (m, or rad for slopes) of the ellipse traced by
/// (Re(a e^{jωt}), Re(b e^{jωt})), and the signed semi-major axis (sign of Re(conj(z_ref)ᵀ z_i)
/// against the orbit at the whirl node, so that a bending mode's sign changes show).
struct NodeOrbit {
  double major = 0.0, minor = 0.0, signed_major = 0.0;
};
std::vector<NodeOrbit> ModeOrbits(const RotorMode& mode);

/// A crossing of a Campbell branch with the excitation line ω = order·p.
struct CriticalSpeed {
  int order = 1;               ///< 1 = synchronous (unbalance), 2 = twice per revolution
  double speed = 0.0;          ///< p*, rad/s
  double frequency = 0.0;      ///< Im λ at p* (= order·p*), rad/s
  double damping_ratio = 0.0;  ///< of that mode at p*
  double whirl_hv = 0.0;
  Whirl whirl = Whirl::kForward;
};

struct CriticalSpeedOptions {
  std::vector<int> orders{1};  ///< excitation orders, each ≥ 1
  int speeds = 41;             ///< grid over [0, max_speed] used to track the branches
  double max_speed = 0.0;      ///< rad/s; 0 = the rotor's p_max
  double whirl_threshold = 0.05;
  bool IsValid(std::string* error) const;
};

/// Critical speeds up to max_speed: each Campbell branch (Im λ(p) of one mode, tracked over the
/// grid by nearest eigenvalue) is intersected with ω = order·p and the root refined to 1e-10
/// relative (Illinois regula falsi). Listed: crossings whose mode whirls forward or planar (what
/// an unbalance or another co-rotating excitation drives); backward crossings are left out.
/// Sorted by speed.
std::vector<CriticalSpeed> ComputeCriticalSpeeds(const RotorModel& rotor,
                                                 const CriticalSpeedOptions& options = {});

/// Undamped critical-speed map: the rotor's bearings — its AMBs, or without AMBs its passive
/// supports — replaced by isotropic springs of stiffness k; everything else that is not shaft or
/// disk is left out (other supports, damping, cross coupling, AMB negative stiffness, control).
/// For each k the forward synchronous critical speeds, i.e. ω = p with forward circular whirl:
///   K(k) φ = p² (M − Jp) φ,  K(k) = K0 + k Σ_j e_j e_jᵀ.
struct CriticalSpeedMapOptions {
  double k_min = 0.0, k_max = 0.0;  ///< N/m; 0 = automatic: [1e-3, 1e3]·m ω₁² (ω₁ first
                                    ///< flexible free–free frequency, m the rotor mass)
  int points = 61;                  ///< stiffness values, log-spaced, ends included
  int count = 4;                    ///< critical speeds per stiffness (the lowest)
  bool IsValid(std::string* error) const;
};
struct CriticalSpeedMap {
  std::vector<int> nodes;                   ///< 1-based nodes whose stiffness is varied
  std::vector<double> stiffness;            ///< N/m, ascending
  std::vector<std::vector<double>> speeds;  ///< per stiffness: ascending critical speeds, rad/s
  /// Mean direct stiffness (k_h + k_v)/2 of the supports at those nodes (0 for AMB nodes).
  double actual_stiffness = 0.0;
};
/// Throws std::invalid_argument when fewer than two nodes can carry the springs, for bad options,
/// or when the rotor is too large for the dense symmetric eigensolver (more than 2000 nodes).
CriticalSpeedMap ComputeCriticalSpeedMap(const RotorModel& rotor,
                                         const CriticalSpeedMapOptions& options = {});

}  // namespace gyrosyn::model
