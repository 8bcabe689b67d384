// Frozen-speed unbalance response in the frequency domain (docs/model.md#unbalance,
// docs/synthesis.md): for each speed p the closed loop [x; x̂] of the FULL model with the
// observer-based controller at p (see simulation.h; the LQ controller is LTI) is driven by the
// steady rotating unbalance (ṗ = 0):
//   f_h = U p² cos(p t + φ0) = Re{F_h e^{jpt}},  f_v = −U p² sin(p t + φ0) = Re{F_v e^{jpt}},
//   F_h = U p² e^{jφ0},  F_v = j U p² e^{jφ0}
// (the force turns with the spin, from v towards h, and drives the forward whirl; docs/model.md).
// The steady state is Z = (jp I − A_cl(p))⁻¹ [Bd F; 0]; amplitudes are |C x| and |K x̂| phasors.
// A steady state only exists when the frozen loop is stable: every point carries the loop's
// largest eigenvalue real part and a `stable` flag, and unstable points are listed.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/simulation/run_up.h"

namespace gyrosyn::synthesis {

struct UnbalanceResponsePoint {
  double p = 0.0;               ///< rad/s
  Eigen::VectorXcd y;           ///< (ny) sensor displacement phasors, m
  Eigen::VectorXcd u;           ///< (nu) current phasors, A
  Eigen::VectorXd y_amplitude;  ///< |y_i|, m
  Eigen::VectorXd u_amplitude;  ///< |u_i|, A
  double max_real = 0.0;        ///< largest real part of the frozen loop's eigenvalues, s⁻¹
  bool stable = false;          ///< max_real < 0
};

struct UnbalanceResponse {
  std::string controller;
  std::vector<UnbalanceResponsePoint> points;
  bool all_stable = false;
  std::vector<double> unstable_speeds;  ///< rad/s
  double peak_displacement = 0.0;       ///< max over stable points of |y_monitor|, m
  double peak_speed = 0.0;              ///< rad/s
  double peak_current = 0.0;            ///< max over stable points and channels of |u_i|, A
  double peak_current_speed = 0.0;
};

/// `count` equally spaced speeds in [p0, p1] inclusive (count ≥ 2).
std::vector<double> UniformSpeeds(double p0, double p1, int count);

/// Steady-state response at one frozen speed.
UnbalanceResponsePoint FrozenUnbalanceResponseAt(const model::LpvPlant& full,
                                                 const Unbalance& unbalance,
                                                 const ObserverController& controller, double p);

/// The response on `speeds`; `monitor_output` selects the sensor of the reported peak.
/// Throws std::invalid_argument on inconsistent sizes.
UnbalanceResponse FrozenUnbalanceResponse(const model::LpvPlant& full, const Unbalance& unbalance,
                                          const ObserverController& controller,
                                          const std::vector<double>& speeds,
                                          int monitor_output = 0);

}  // namespace gyrosyn::synthesis
