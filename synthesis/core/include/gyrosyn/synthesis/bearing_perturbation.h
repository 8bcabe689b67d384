// Robustness to the AMB constants (docs/synthesis.md, "Robustness to the bearing constants").
//
// The linearised bearing force is f = ki·i + kx·x (current gain ki, N/A; negative stiffness kx,
// N/m). The controller stays the nominal one; the TRUE plant (the full model) is rebuilt with
// ki → (1 + δ_ki)·ki and kx → (1 + δ_kx)·kx at every bearing, in both planes, for the corners
// (±δ_ki, ±δ_kx) of the box and the nominal point.
#pragma once

#include <string>
#include <vector>

#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/iso14839.h"

namespace gyrosyn::synthesis {

/// The rotor with scaled bearing constants: F → ki_scale·F, and the AMB negative stiffness of Kh,
/// Kv at the bearing DOFs → kx_scale·kx (bearings.ki, kx_h, kx_v scaled alike).
model::RotorModel PerturbBearings(const model::RotorModel& rotor, double ki_scale, double kx_scale);

/// One corner of the box: closed-loop stability and ISO margin of both controllers.
struct PerturbationCorner {
  double ki_scale = 1.0, kx_scale = 1.0;
  bool gs_stable = false, lq_stable = false;
  double gs_max_real = 0.0, lq_max_real = 0.0;  ///< s⁻¹, max over speeds
  IsoMargin gs_iso, lq_iso;                     ///< per_speed left empty (summary only)
  std::string Name() const;                     ///< "ki +10 %, kx −20 %" / "nominal"
};
struct PerturbationSummary {
  bool checked = false;
  double ki = 0.0, kx = 0.0;                ///< relative half-widths δ_ki, δ_kx
  std::vector<PerturbationCorner> corners;  ///< nominal first, then the four corners
  int worst_gs = 0, worst_lq = 0;           ///< index of the worst corner (largest peak)
};

}  // namespace gyrosyn::synthesis
