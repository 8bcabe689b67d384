// Small hand-made modal LPV plants for the synthesis tests (no rotor model needed).
//
// r modes per plane with ω_i² (the first one negative: an unstable AMB mode), modal damping,
// nb bearings per plane; state order x = [ξ_h(r); ξ̇_h(r); ξ_v(r); ξ̇_v(r)] as for ReduceRotor,
// gyro coupling ξ̈_h += p G ξ̇_v, ξ̈_v −= p Gᵀ ξ̇_h (skew A1 on the velocities,
// docs/model.md#plane-reduction).
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"

namespace gyrosyn::testing {

/// rows × cols matrix of independent standard normal entries, drawn column by column.
inline Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = normal(*rng);
  }
  return m;
}

inline model::LpvPlant MakeModalTestPlant(int r, int nb = 2, double pmax = 1571.0) {
  model::LpvPlant plant;
  const int n = 4 * r, nu = 2 * nb;
  plant.A0 = Eigen::MatrixXd::Zero(n, n);
  plant.A1 = Eigen::MatrixXd::Zero(n, n);
  plant.B = Eigen::MatrixXd::Zero(n, nu);
  plant.C = Eigen::MatrixXd::Zero(nu, n);
  plant.Cv = Eigen::MatrixXd::Zero(nu, n);
  plant.Bd = Eigen::MatrixXd::Zero(n, 2);
  plant.state_scale = Eigen::VectorXd::Ones(n);
  const double ki = 25.0;
  for (int plane = 0; plane < 2; ++plane) {
    const int off = 2 * r * plane;
    for (int i = 0; i < r; ++i) {
      // ω² in (rad/s)²: one unstable mode, then flexible modes; planes differ slightly.
      const double w2 = i == 0 ? -(200.0 + 40.0 * plane) * (200.0 + 40.0 * plane)
                               : std::pow(1000.0 * i + 30.0 * plane, 2);
      plant.A0(off + i, off + r + i) = 1.0;
      plant.A0(off + r + i, off + i) = -w2;
      plant.A0(off + r + i, off + r + i) = -2.0 * 0.005 * std::sqrt(std::abs(w2));
      plant.state_scale(off + i) = std::sqrt(std::abs(w2));
      plant.position_states.push_back(off + i);
      for (int j = 0; j < nb; ++j) {
        // Mode shape at bearing j (deterministic, well conditioned).
        const double phi = std::cos(0.7 * (i + 1) * (j + 1) + 0.3 * plane) * (1.0 + 0.2 * i);
        plant.B(off + r + i, nb * plane + j) = ki * phi;
        plant.C(nb * plane + j, off + i) = phi;
        plant.Cv(nb * plane + j, off + r + i) = phi;
      }
    }
  }
  // Skew gyro coupling between the velocity states of the two planes.
  Eigen::MatrixXd G(r, r);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < r; ++j) G(i, j) = 0.02 * std::cos(1.3 * i + 0.4 * j) + (i == j ? 0.05 : 0);
  }
  plant.A1.block(r, 3 * r, r, r) = G;
  plant.A1.block(3 * r, r, r, r) = -G.transpose();
  plant.pmax = pmax;
  plant.ki = ki;
  plant.modes_per_plane = r;
  plant.method = "modal";
  return plant;
}

}  // namespace gyrosyn::testing
