// Sampled-data implementation of the observer-based controllers (docs/synthesis.md,
// "Sampled-data implementation"): what a DSP running at the sample time Ts executes.
//
// Exact zero-order-hold (ZOH) discretisation of the observer's plant model at speed p,
//   Φ = e^{A(p) Ts},  [Γ  L_d] = ∫₀^Ts e^{A(p) τ} dτ [B  L]
// (one matrix exponential of [[A, B, L], [0, 0, 0]] Ts), i.e. the input u and the innovation
// y_k − C x̂_k held over the sample. With the DSP's one-sample computation delay the command
// computed from the sample y_k is applied from t_{k+1} on:
//   u_k            applied during [t_k, t_{k+1}) (computed at step k − 1),
//   x̂_{k+1} = Φ x̂_k + Γ u_k + L_d (y_k − C x̂_k),
//   u_{k+1} = K x̂_{k+1}.
// Controller state z = [x̂ (n); u (nu)]. The scheduled controller uses Φ(p), Γ(p), L_d(p), K(p)
// interpolated linearly in p between the table speeds (exact at them, clamped outside) — the
// same rule as the continuous table and the C header's gyrosyn_step (gains.h).
//
// The sampled loop on the true plant (full model, ZOH at Ts: Φt, Γt; y = Ct x):
//   x_{k+1} = Φt x_k + Γt (u_k + d_k)
//   z_{k+1} = Acz z_k + Bcz y_k,   Acz = [[Φ − L_d C, Γ], [K(Φ − L_d C), K Γ]],  Bcz = [L_d; K L_d]
// with d the ISO 14839-3 injection at the actuator inputs (gyrosyn/synthesis/iso14839.h); the
// loop is stable when every eigenvalue of its matrix lies inside the unit circle. Inter-sample
// behaviour is not judged (the sensitivity is that of the sampled signals).
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/synthesis/iso14839.h"

namespace gyrosyn::synthesis {

/// Φ = e^{A Ts}, Γ = ∫₀^Ts e^{A τ} dτ B (Eigen's matrix exponential, Padé with scaling and
/// squaring, of the augmented matrix).
struct ZohDiscretisation {
  Eigen::MatrixXd Phi, Gamma;
};
ZohDiscretisation ZohDiscretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double Ts);

/// A discrete observer-based controller, tabulated in p (one row for an LTI controller).
struct DiscreteController {
  double sample_time = 0.0;                        ///< Ts, s
  std::vector<double> speeds;                      ///< p_k, rad/s, ascending
  std::vector<Eigen::MatrixXd> Phi, Gamma, Ld, K;  ///< (n×n), (n×nu), (n×ny), (nu×n)
  Eigen::MatrixXd C;                               ///< (ny×n), the observer's output map

  bool empty() const { return speeds.empty(); }
  int states() const { return static_cast<int>(C.cols()); }
  int outputs() const { return static_cast<int>(C.rows()); }
  int inputs() const { return K.empty() ? 0 : static_cast<int>(K.front().rows()); }
  /// Matrices at p (linear interpolation, clamped).
  void At(double p, Eigen::MatrixXd* Phi_p, Eigen::MatrixXd* Gamma_p, Eigen::MatrixXd* Ld_p,
          Eigen::MatrixXd* K_p) const;
  /// One controller step: `u` = the command to apply during this sample (state's u part),
  /// then the state advances with the measurement `y` at speed p. state has n + nu entries.
  void Step(Eigen::VectorXd* state, const Eigen::VectorXd& y, double p, Eigen::VectorXd* u) const;
  /// Acz, Bcz of the header comment at p.
  void ClosedLoopParts(double p, Eigen::MatrixXd* Acz, Eigen::MatrixXd* Bcz) const;
};

/// The discrete controller of the continuous observer-based controller (A(p), B, C, K, L).
/// `observer_speeds` are the speeds at which the observer model is frozen (for the scheduled
/// controller the table speeds; one speed for the LTI LQ controller).
struct ContinuousObserverTable {
  std::vector<double> speeds;
  std::vector<Eigen::MatrixXd> A, K, L;
  Eigen::MatrixXd B, C;
};
DiscreteController DiscretiseObserverController(const ContinuousObserverTable& table, double Ts);

/// The sampled loop (header comment) of `controller` at speed p_controller on the true plant
/// already discretised at the same Ts, as an ISO sensitivity loop (sample_time = Ts):
/// state [x; x̂; u], injection at the plant's inputs, C = [0, 0, I].
SensitivityLoop SampledSensitivityLoop(const ZohDiscretisation& truth, const Eigen::MatrixXd& Ct,
                                       const DiscreteController& controller, double p_controller);

}  // namespace gyrosyn::synthesis
