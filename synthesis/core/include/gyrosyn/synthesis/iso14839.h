// ISO 14839-3 stability margin of an AMB control loop (docs/synthesis.md, "ISO 14839-3").
//
// The standard breaks the loop of ONE control axis at its actuator input (the excitation of
// the injection test is added to that axis' controller output), keeps every other loop closed,
// and judges the sensitivity function of that axis,
//
//   S_jj(s) = [(I − C_K(s) G(s))⁻¹]_jj = 1 / (1 + g_j(s)),
//
// G(s) the plant (currents u → sensor displacements y), C_K(s) the controller (y → u, this
// repository's sign convention u = +C_K y) and g_j the open-loop transfer of axis j with the
// other axes closed. Its peak over frequency gives the zone:
//   A: peak < 3 (9.5 dB), B: < 4 (12 dB), C: < 5 (14 dB), D: ≥ 5 (or an unstable loop).
//
// The loop is handled in state-space form: injection d at the actuator inputs, e = u_c + d the
// signal the plant receives,  z' = A z + B d,  e = C z + d,  so S(λ) = I + C (λI − A)⁻¹ B with
// λ = jω (continuous) or λ = e^{jωTs} (sampled loop, ω up to the Nyquist frequency π/Ts).
//
// Peak search: the loop is balanced first (LAPACK DGEBAL's diagonal similarity; FE states span
// decades), and one Hessenberg reduction of it serves the eigen-decomposition and the direct
// solves. The eigenvalues λ_i = V diag V⁻¹ give the modal form S_jj(λ) = 1 + Σ_i r_ij / (λ − λ_i)
// (cheap per frequency; direct Hessenberg solves are used instead when V is ill-conditioned).
// The grid is logarithmic (points_per_decade) from
// 10⁻² × the slowest pole magnitude to 10 × the fastest (continuous) or π/Ts (sampled), plus
// points at ω_i + β_i·{0, ±¼, ±½, ±1, ±1.5, ±3} around every pole (ω_i = |Im s_i|, β_i = |Re s_i|,
// s_i = log(λ_i)/Ts for sampled loops), so a mode of damping ζ is resolved however light it is.
// The largest grid local maxima (refined_maxima, each within a factor 2 of the axis' largest)
// are then refined by golden section between their neighbours, and the best one is polished and
// re-evaluated by direct solves (the modal values only locate it).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace gyrosyn::synthesis {

enum class IsoZone { kA = 0, kB = 1, kC = 2, kD = 3 };
/// "A" | "B" | "C" | "D".
std::string ToString(IsoZone zone);
/// Throws std::invalid_argument naming the accepted values.
IsoZone ParseIsoZone(const std::string& name);
/// Upper peak limits of zones A, B, C (zone D: ≥ kIsoZoneLimits[2]).
inline constexpr double kIsoZoneLimits[3] = {3.0, 4.0, 5.0};
/// The zone of a sensitivity peak (NaN or ∞, i.e. an unstable loop: D).
IsoZone IsoZoneOf(double peak);

/// The name of control axis j of u = [i_h…; i_v…] with nu/2 bearings: "h1", …, "v1", ….
std::string AxisName(int axis, int inputs);

/// S(λ) = I + C (λI − A)⁻¹ B, (nu×nu).
struct SensitivityLoop {
  Eigen::MatrixXd A;         ///< closed loop (m×m)
  Eigen::MatrixXd B;         ///< injection at the actuator inputs (m×nu)
  Eigen::MatrixXd C;         ///< what the plant receives minus d (nu×m)
  double sample_time = 0.0;  ///< s; 0 = continuous (λ = jω), else λ = e^{jωTs}
  int inputs() const { return static_cast<int>(B.cols()); }
};

/// The continuous loop of the observer-based controller (gyrosyn/synthesis/verification.h) on
/// the true plant: z = [x; x̂], A = ObserverClosedLoop(...), B = [Bt; 0], C = [0, K]
/// (the controller's observer is driven by its own command u_c = K x̂, not by the injection).
SensitivityLoop ObserverSensitivityLoop(const Eigen::MatrixXd& closed_loop,
                                        const Eigen::MatrixXd& truth_B, const Eigen::MatrixXd& K);

/// S(λ(ω)) (nu×nu) by a direct solve: Hessenberg reduction of A, then Gaussian elimination
/// with partial pivoting on λI − H (backward stable; O(m²) per frequency once A is reduced).
Eigen::MatrixXcd SensitivityAt(const SensitivityLoop& loop, double omega);

struct SensitivityPeakOptions {
  int points_per_decade = 20;
  int refine_iterations = 40;  ///< golden-section steps per refined maximum (0.618⁴⁰ ≈ 4e-9)
  int refined_maxima = 4;      ///< largest grid maxima refined per axis
};

struct AxisPeak {
  double peak = 0.0;       ///< max_ω |S_jj|
  double frequency = 0.0;  ///< rad/s where it is attained
};
struct SensitivityPeaks {
  bool stable = false;  ///< closed loop asymptotically stable (else peak = ∞)
  /// false when the QR algorithm failed (practically never): pole_bound is then unknown
  bool eigenvalues_ok = true;
  /// max Re λ_i (continuous, s⁻¹) or max |λ_i| (sampled) of the closed-loop eigenvalues.
  double pole_bound = 0.0;
  double peak = 0.0;  ///< max over the axes
  int worst_axis = 0;
  double frequency = 0.0;      ///< rad/s of the peak
  std::vector<AxisPeak> axes;  ///< per axis
  bool direct = false;         ///< the grid used direct solves (ill-conditioned eigenvectors)
  int evaluations = 0;         ///< frequencies evaluated
};
SensitivityPeaks SensitivityPeak(const SensitivityLoop& loop,
                                 const SensitivityPeakOptions& options = {});

/// |S_jj(λ(ω))| at `omegas` for axis j (direct solves, one Hessenberg reduction; for plots and
/// tests).
std::vector<double> SensitivityMagnitude(const SensitivityLoop& loop, int axis,
                                         const std::vector<double>& omegas);

/// The ISO margin of one controller over a set of speeds (plain data; gains.json `iso14839`).
struct IsoSpeedMargin {
  double p = 0.0;          ///< rad/s
  double peak = 0.0;       ///< max over axes (∞ when the loop is unstable)
  int axis = 0;            ///< the worst axis at this speed
  double frequency = 0.0;  ///< rad/s
};
struct IsoMargin {
  bool checked = false;
  double peak = 0.0;  ///< max over speeds and axes
  IsoZone zone = IsoZone::kD;
  double worst_speed = 0.0;      ///< rad/s
  int worst_axis = 0;            ///< index into u
  double worst_frequency = 0.0;  ///< rad/s
  std::vector<IsoSpeedMargin> per_speed;
  /// Adds one speed's peaks (keeps the worst).
  void Add(double p, const SensitivityPeaks& peaks);
};

}  // namespace gyrosyn::synthesis
