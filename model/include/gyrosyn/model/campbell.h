// Campbell diagram of the full model (docs/rotors.md): eigenvalues of A(p) = A0 + p·A1 for
// speeds p ∈ [0, pmax], each mode labelled by its whirl direction.
//
// Whirl direction: as in gyrosyn/model/modal_analysis.h (MeasureWhirl), judged by the orbit of the
// mode's displacement at the node of largest amplitude (slopes when it has no displacement):
//   whirl_hv = −2 Im(conj(a) b) / (|a|² + |b|²) ∈ [−1, 1]
// with a, b the h and v amplitudes there: +1 for a circular whirl turning from h towards v
// (φ_v = −j φ_h, i.e. v(t) = h(t − π/(2ω))), −1 for one turning from v towards h, 0 for a planar
// mode. FORWARD means co-rotating with the spin. With G(p) = p·[[0, −Jp], [Jp, 0]] of eq. (1)
// acting on slope DOFs (θ = dw/dx in both planes, identical beam matrices), the spin turns from
// v towards h: a free disk's nutation ω = p Jp/Jd and every rising Campbell branch have
// whirl_hv = −1, so forward ⇔ whirl_hv < 0 (`spin_hv` = −1 below). The same labels appear in
// `gyrosyn model`'s modes_at_speed and critical speeds.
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
  int whirl_node = -1;              ///< 0-based node whose orbit was judged
  WhirlKind kind = WhirlKind::kPlanar;
};

struct CampbellOptions {
  int speeds = 51;                ///< number of speeds, equally spaced in [0, pmax] inclusive
  double whirl_threshold = 0.05;  ///< |whirl_hv| below this → planar
  double max_frequency = 0.0;     ///< rad/s; keep modes with Im λ ≤ this (0 = all)
  /// Spin direction in the (h, v) plane: −1 = v → h (the sign implied by G(p) = p·[[0, −Jp], [Jp,
  /// 0]]).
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

/// A point marked on the Campbell plot: a critical speed (p, ω) with its excitation order.
struct CampbellMarker {
  double speed = 0.0, frequency = 0.0;
  int order = 1;
};

/// Gnuplot script for the diagram read from `csv_path`: ω vs p, forward/backward/planar/unstable
/// in different colours, the excitation lines ω = k·p for every order in `orders` (1× always) and
/// the critical speeds in `critical` marked.
std::string CampbellGnuplotScript(const std::string& csv_path, double pmax, double max_frequency,
                                  const std::vector<CampbellMarker>& critical = {},
                                  const std::vector<int>& orders = {1});

}  // namespace gyrosyn::model
