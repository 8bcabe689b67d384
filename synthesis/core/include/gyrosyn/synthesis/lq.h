// Frozen-speed LQ designs on an LPV plant (docs/synthesis.md: lower bound, observer and
// conventional controller). All Riccati equations are solved by model::SolveCare (SLICOT), in the
// plant's modal-scaled coordinates x̃ = T x (LpvPlant::state_scale) and mapped back: P = T P̃ T, K =
// K̃ T, S = T⁻¹ S̃ T⁻¹, L = T⁻¹ L̃. Results are in plant coordinates.
//
//   regulator: Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0,  Q = Qhᵀ Qh,  K = −R⁻¹ Bᵀ P  (u = K x)
//   filter:    A S + S Aᵀ − S Cᵀ V⁻¹ C S + W = 0,  W = B_w B_wᵀ (B_w = B / ki),  V = σ_y² I,
//              L = S Cᵀ V⁻¹  (x̂' = A x̂ + B u + L (y − C x̂))
//
// Numerical failure (no stabilising solution) is a status (`ok`, `message`), not an exception.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "gyrosyn/synthesis/status.h"

namespace gyrosyn::synthesis {

/// Qh = [C / y_ref; Cv / v_ref]  ((2·ny)×n), docs/synthesis.md.
Eigen::MatrixXd StateWeight(const model::LpvPlant& plant, const Weights& weights);
/// R = I / i_ref²  (nu×nu).
Eigen::MatrixXd InputWeight(const model::LpvPlant& plant, const Weights& weights);
/// B_w of docs/synthesis.md in plant coordinates: B / ki (physical, n×nu) or I (paper, n×n).
Eigen::MatrixXd DisturbanceInput(const model::LpvPlant& plant, GammaMode mode);

struct LqrDesign {
  Status status;  ///< kOk, or kNoStabilisingSolution with the Riccati solver's message
  bool ok() const { return status.ok(); }
  double p = 0.0;     ///< rad/s
  Eigen::MatrixXd P;  ///< (n×n) stabilising Riccati solution
  Eigen::MatrixXd K;  ///< (nu×n), u = K x
};
/// LQR at frozen speed p with the docs/synthesis.md weights.
LqrDesign DesignLqr(const model::LpvPlant& plant, const Weights& weights, double p);

struct ObserverDesign {
  Status status;  ///< kOk, or kNoStabilisingSolution with the Riccati solver's message
  bool ok() const { return status.ok(); }
  double p = 0.0;     ///< rad/s
  Eigen::MatrixXd S;  ///< (n×n) filter Riccati solution (error covariance)
  Eigen::MatrixXd L;  ///< (n×ny)
};
/// Kalman-filter observer gain at frozen speed p (docs/synthesis.md, eq. 21).
ObserverDesign DesignObserver(const model::LpvPlant& plant, const Weights& weights, double p);

/// γ_lb = max_k trace(B_wᵀ P_k B_w) over `speeds` (docs/synthesis.md): for frozen speeds no
/// controller of the LMI family can do better, so γ ≥ γ_lb. The speeds are shared among
/// `threads` threads, each alone: the result does not depend on the count.
struct LqrLowerBound {
  Status status;  ///< kOk, or kNoStabilisingSolution with the Riccati solver's message
  bool ok() const { return status.ok(); }
  double gamma_lower_bound = 0.0;
  double p_at_max = 0.0;  ///< speed attaining the maximum, rad/s
  std::vector<double> speeds;
  std::vector<double> pointwise;  ///< trace(B_wᵀ P_k B_w) per speed
};
LqrLowerBound PointwiseLqrBound(const model::LpvPlant& plant, const Weights& weights,
                                const Eigen::MatrixXd& Bw, const std::vector<double>& speeds,
                                int threads = 1);
/// (γ − γ_lb) / γ_lb.
double RelativeGap(double gamma, double gamma_lower_bound);

/// Observer gains L(p_k) at every speed (shared among `threads` threads, each alone); the status
/// of the first failure in speed order.
struct ObserverSchedule {
  Status status;  ///< kOk, or kNoStabilisingSolution with the Riccati solver's message
  bool ok() const { return status.ok(); }
  std::vector<Eigen::MatrixXd> L;
};
ObserverSchedule DesignObserverSchedule(const model::LpvPlant& plant, const Weights& weights,
                                        const std::vector<double>& speeds, int threads = 1);

/// The conventional controller (docs/synthesis.md): LQ state feedback + observer at a fixed speed.
/// The default design speed, the paper's first critical speed; a design takes it from the job key
/// synthesis.lq_speed (SynthesisOptions::lq_speed).
inline constexpr double kConventionalSpeed = 1042.0;  ///< rad/s
struct ConventionalLq {
  Status status;  ///< kOk, or kNoStabilisingSolution with the Riccati solver's message
  bool ok() const { return status.ok(); }
  double p = kConventionalSpeed;
  Eigen::MatrixXd K;  ///< (nu×n)
  Eigen::MatrixXd L;  ///< (n×ny)
};
ConventionalLq DesignConventionalLq(const model::LpvPlant& plant, const Weights& weights,
                                    double p = kConventionalSpeed);

}  // namespace gyrosyn::synthesis
