// Speed-independent reduction (docs/model.md): split the rotor into horizontal and vertical planes
// without gyro terms (and without the supports' cross coupling), reduce each plane, reconnect the
// gyro links and the cross-coupled supports exactly:
//   A0 = [[A_h, −B_w,h (Khv C_d,v + Chv C_z,v)], [−B_w,v (Kvh C_d,h + Cvh C_z,h), A_v]],
//   A1 = [[0, B_w,h Jp C_z,v], [−B_w,v Jp C_z,h, 0]].
// The conventional comparator reduces the full model at one fixed speed instead.
// Every entry point refuses a rotor without magnetic bearings (std::invalid_argument).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {

enum class ReductionMethod { kModal, kBalanced, kCoprime };
std::string ToString(ReductionMethod method);
/// "modal" | "balanced" | "coprime"; throws std::invalid_argument otherwise.
ReductionMethod ParseReductionMethod(const std::string& name);
/// Every method, in the order above (their names are ToString of each).
const std::vector<ReductionMethod>& AllReductionMethods();

/// One plane without gyro terms, as an LTI system with the gyro channel kept:
///   ẋ = A x + Bu u + Bw w,  y = Cy x (sensors),  z = Cz x (DOF velocities q̇),
///   zd = Cd x (DOF displacements q), yv = Cyv x.
struct PlaneModel {
  Eigen::MatrixXd A, Bu, Bw, Cy, Cz, Cyv, Cd;
  Eigen::VectorXd omega2;  ///< modal reduction only: retained ω_i² (ascending; < 0 unstable)
};

/// Per-plane modal model (docs/model.md); `plane` 0 = horizontal, 1 = vertical.
PlaneModel ModalPlane(const RotorModel& rotor, int plane, int modes);

/// Reduced LPV plant with `modes_per_plane` = r per plane (order 2r per plane, 4r in total).
/// For balanced/coprime the plane order is also 2r. Throws std::invalid_argument if r is out of
/// range (1 ≤ r ≤ 2n).
LpvPlant ReduceRotor(const RotorModel& rotor, ReductionMethod method, int modes_per_plane);

/// Conventional method ([6], docs/model.md): balanced truncation of the full model at fixed speed
/// p, unstable part kept whole (SLICOT AB09MD), to `order` states in total.
LpvPlant ReduceConventional(const RotorModel& rotor, double p, int order);

}  // namespace gyrosyn::model
