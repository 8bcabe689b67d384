// Campbell diagram of the full model (SPEC §2.2, §2.5): eigenvalues of A(p) = A0 + p·A1 for
// speeds p ∈ [0, pmax], each mode labelled by its whirl direction.
//
// Whirl direction. For an eigenpair (λ = σ + jω, ω > 0, x = [q_h; q_v; …]) the position parts
// give h(t) = Re(φ_h e^{λt}), v(t) = Re(φ_v e^{λt}), and
//   whirl_hv = −2 Σ Im(conj(φ_h,i) φ_v,i) / Σ (|φ_h,i|² + |φ_v,i|²) ∈ [−1, 1]
// (sum over all DOFs of the plane) is +1 for a circular whirl turning from h towards v
// (φ_v = −j φ_h, i.e. v(t) = h(t − π/(2ω))), −1 for one turning from v towards h, 0 for a planar
// mode. FORWARD means co-rotating with the spin. With G(p) = p·[[0, −Jp], [Jp, 0]] of eq. (1)
// acting on slope DOFs (θ = dw/dx in both planes, identical beam matrices), the spin turns from
// v towards h: a free disk's nutation ω = p Jp/Jd and every rising Campbell branch have
// whirl_hv = −1. So forward ⇔ whirl_hv < 0 here (`spin_hv` below). NOTE: SPEC §2.2's sentence
// "forward whirl turns from h towards v" contradicts its own G(p) sign; the raw whirl_hv is
// reported so either reading can be applied.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {

enum class WhirlKind {
  kForward,   ///< oscillatory, co-rotating with the spin
  kBackward,  ///< oscillatory, counter-rotating
  kPlanar,    ///< oscillatory, |whirl_hv| below threshold (e.g. every mode at p = 0)
  kRigid,     ///< real stable eigenvalue (AMB-suspended rigid mode, non-oscillatory)
  kUnstable,  ///< Re λ > 0 (whatever its whirl)
};
std::string ToString(WhirlKind kind);

struct CampbellMode {
  std::complex<double> eigenvalue;  ///< λ, 1/s
  double frequency = 0.0;           ///< Im λ ≥ 0, rad/s
  double damping_ratio = 0.0;       ///< −Re λ / |λ|
  double whirl_hv = 0.0;            ///< see header comment; +1 = circular h → v
  WhirlKind kind = WhirlKind::kPlanar;
};

struct CampbellOptions {
  int speeds = 51;                ///< number of speeds, equally spaced in [0, pmax] inclusive
  double whirl_threshold = 0.05;  ///< |whirl_hv| below this → planar
  double max_frequency = 0.0;     ///< rad/s; keep modes with Im λ ≤ this (0 = all)
  /// Spin direction in the (h, v) plane: −1 = v → h (the sign implied by G(p) of SPEC eq. (1)).
  int spin_hv = -1;
  bool IsValid(std::string* error) const;
};

struct CampbellDiagram {
  std::vector<double> speeds;                    ///< rad/s
  std::vector<std::vector<CampbellMode>> modes;  ///< per speed: Im λ ≥ 0 only, ascending ω
};

/// Campbell diagram of the full model of `rotor` over [0, pmax]. Throws std::invalid_argument
/// for invalid options.
CampbellDiagram ComputeCampbell(const RotorModel& rotor, const CampbellOptions& options = {});
/// Same for a plant in full-model coordinates (x = [q_h; q_v; q̇_h; q̇_v], method "full").
CampbellDiagram ComputeCampbell(const LpvPlant& full, const CampbellOptions& options = {});

/// Classifies one eigenpair of a full-model A(p) (eigenvector in full-model coordinates).
CampbellMode ClassifyMode(std::complex<double> eigenvalue, const Eigen::VectorXcd& eigenvector,
                          const CampbellOptions& options = {});

/// CSV columns (one row per mode and speed): p, mode, re, im, frequency, damping_ratio, whirl_hv,
/// direction (+1 forward, −1 backward, 0 planar/rigid), unstable (0/1).
std::vector<std::string> CampbellCsvHeader();
std::vector<std::vector<double>> CampbellCsvRows(const CampbellDiagram& diagram);

/// Gnuplot script for the diagram read from `csv_path`: ω vs p, forward/backward/planar/unstable
/// in different colours, the 1× synchronous line ω = p.
std::string CampbellGnuplotScript(const std::string& csv_path, double pmax, double max_frequency);

}  // namespace gyrosyn::model
