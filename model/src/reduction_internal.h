// Internal pieces shared by the reduction sources (not a public header).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model::internal {

/// Mass-normalised modes of one plane, K φ = ω² M φ with K = Kh or Kv (AMB stiffness included),
/// the `count` smallest ω² (ascending), Φᵀ M Φ = I, each column sign-fixed so that its first
/// component of (nearly) largest magnitude is positive.
struct PlaneModes {
  Eigen::VectorXd omega2;  ///< (count) ω², ascending; < 0 for AMB-unstable modes
  Eigen::MatrixXd phi;     ///< (2n×count)
};
PlaneModes ComputePlaneModes(const RotorModel& rotor, int plane, int count);

/// Φᵀ (C_m + C_plane) Φ for the modal damping C_m = (M Φd) diag(c) (M Φd)ᵀ (without forming it)
/// plus the direct support damping of `plane` (0 = Ch, 1 = Cv).
Eigen::MatrixXd ProjectedDamping(const RotorModel& rotor, const Eigen::MatrixXd& phi, int plane);

/// Throws std::invalid_argument unless 1 ≤ r ≤ 2n.
void CheckModesPerPlane(const RotorModel& rotor, int modes_per_plane);

/// One reduced plane in its own coordinates x_p, gyro channel excluded.
struct PlaneBlocks {
  Eigen::MatrixXd A, Bu, Cy, Cyv;  ///< dynamics, current input, sensor position/velocity
  Eigen::VectorXd bd;              ///< unbalance force input (zero when the rotor has none)
};
/// The LPV plant of two reduced planes, x = [x_h; x_v]:
/// A0 = [[A_h, couple_hv], [couple_vh, A_v]] (speed-independent cross coupling of the passive
/// supports, empty = none), A1 = [[0, gyro_hv], [−gyro_vh, 0]] (the horizontal plane receives
/// +p Jp q̇_v, the vertical −p Jp q̇_h, docs/model.md), block-diagonal B, C, Cv,
/// Bd = [bd_h, bd_v]; pmax, ki, r, method set, state_scale = 1 (callers with a better scaling
/// overwrite it).
LpvPlant ConnectPlanes(const RotorModel& rotor, const PlaneBlocks& h, const PlaneBlocks& v,
                       const Eigen::MatrixXd& gyro_hv, const Eigen::MatrixXd& gyro_vh,
                       const Eigen::MatrixXd& couple_hv, const Eigen::MatrixXd& couple_vh,
                       int modes_per_plane, const std::string& method);

/// Nodes (0-based displacement DOFs, ascending) of the cross-coupled supports.
std::vector<int> CrossCoupledDofs(const RotorModel& rotor);

/// Per-plane balanced (`coprime` false: AB09MD, unstable part kept) or coprime-factor balanced
/// (AB09FD) truncation to order 2r per plane, gyro channel kept, exact gyro reconnection.
LpvPlant ReduceBalancedPlanes(const RotorModel& rotor, bool coprime, int modes_per_plane);

}  // namespace gyrosyn::model::internal
