// Affine LPV plants in rotor speed (docs/model.md):
//   ẋ = (A0 + p·A1) x + B u,  y = C x,  p ∈ [0, pmax] rad/s.
// The same struct holds the full FE model (8n states) and reduced plants (4r states for modal).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

namespace gyrosyn::model {

struct RotorModel;

struct LpvPlant {
  Eigen::MatrixXd A0;  ///< (n×n) speed-independent part
  Eigen::MatrixXd A1;  ///< (n×n) gyroscopic part, per rad/s
  Eigen::MatrixXd B;   ///< (n×nu) current inputs, A; u = [i_h…; i_v…]
  Eigen::MatrixXd C;   ///< (ny×n) sensor displacements, m; y = [y_h; y_v]
  Eigen::MatrixXd Cv;  ///< (ny×n) sensor velocities, m/s (used by the weight Qh, docs/synthesis.md)
  Eigen::MatrixXd Bd;       ///< (n×2) unbalance force input [f_h; f_v] at the unbalance node, N
                            ///< (zero columns when the rotor has no unbalance element)
  double pmax = 0.0;        ///< rad/s
  double ki = 0.0;          ///< AMB current gain, N/A; bearing-force input is B / ki
  int modes_per_plane = 0;  ///< r (0 for the full model)
  std::string method;       ///< "full" | "modal" | "balanced" | "coprime" | "conventional"
  /// Suggested diagonal state scaling T (x̃ = T x) for well-conditioned LMIs (docs/synthesis.md):
  /// |ω_i| on modal positions, 1 on velocities; all ones when no better scaling is known.
  Eigen::VectorXd state_scale;
  /// Indices of states that are modal positions ξ of either plane (docs/synthesis.md, `paper`
  /// structure); empty when the coordinates are not modal. For modal plants with r modes per plane
  /// the state order is x_s = [ξ_h(r); ξ̇_h(r); ξ_v(r); ξ̇_v(r)].
  std::vector<int> position_states;

  int states() const { return static_cast<int>(A0.rows()); }
  int inputs() const { return static_cast<int>(B.cols()); }
  int outputs() const { return static_cast<int>(C.rows()); }
  Eigen::MatrixXd A(double p) const { return A0 + p * A1; }
};

/// The full model (docs/model.md), x = [q_h; q_v; q̇_h; q̇_v] (8n states). Dense: meant for meshes up
/// to a few hundred nodes.
LpvPlant FullModel(const RotorModel& rotor);

}  // namespace gyrosyn::model
