#include "gyrosyn/synthesis/lq.h"

#include <cassert>
#include <cmath>
#include <sstream>

#include "gyrosyn/model/state_space.h"
#include "parallel_for.h"

namespace gyrosyn::synthesis {
namespace {

// Diagonal T of x̃ = T x; identity when the plant offers no scaling.
Eigen::VectorXd Scale(const model::LpvPlant& plant) {
  const int n = plant.states();
  if (plant.state_scale.size() != n) return Eigen::VectorXd::Ones(n);
  Eigen::VectorXd t = plant.state_scale;
  for (int i = 0; i < n; ++i) {
    if (!(std::isfinite(t(i)) && t(i) > 0.0)) t(i) = 1.0;
  }
  return t;
}

std::string At(double p) {
  std::ostringstream s;
  s << "p = " << p << " rad/s";
  return s.str();
}

}  // namespace

Eigen::MatrixXd StateWeight(const model::LpvPlant& plant, const Weights& weights) {
  const int ny = plant.outputs();
  const int n = plant.states();
  const bool has_velocity = plant.Cv.rows() == ny && plant.Cv.cols() == n;
  Eigen::MatrixXd qh(has_velocity ? 2 * ny : ny, n);
  qh.topRows(ny) = plant.C / weights.displacement_ref;
  if (has_velocity) qh.bottomRows(ny) = plant.Cv / weights.velocity_ref;
  return qh;
}

Eigen::MatrixXd InputWeight(const model::LpvPlant& plant, const Weights& weights) {
  const int nu = plant.inputs();
  return Eigen::MatrixXd::Identity(nu, nu) / (weights.current_ref * weights.current_ref);
}

Eigen::MatrixXd DisturbanceInput(const model::LpvPlant& plant, GammaMode mode) {
  if (mode == GammaMode::kPaper) return Eigen::MatrixXd::Identity(plant.states(), plant.states());
  assert(plant.ki > 0.0);
  return plant.B / plant.ki;
}

LqrDesign DesignLqr(const model::LpvPlant& plant, const Weights& weights, double p) {
  LqrDesign out;
  out.p = p;
  const Eigen::VectorXd t = Scale(plant);
  const Eigen::VectorXd tinv = t.cwiseInverse();
  // Scaled: Ã = T A T⁻¹, B̃ = T B, Q̃ = T⁻ᵀ Q T⁻¹ (Qh̃ = Qh T⁻¹).
  const Eigen::MatrixXd a = t.asDiagonal() * plant.A(p) * tinv.asDiagonal();
  const Eigen::MatrixXd b = t.asDiagonal() * plant.B;
  const Eigen::MatrixXd qh = StateWeight(plant, weights) * tinv.asDiagonal();
  const Eigen::MatrixXd q = qh.transpose() * qh;
  const Eigen::MatrixXd r = InputWeight(plant, weights);
  const model::CareResult care = model::SolveCare(a, b, q, r);
  if (!care.ok) {
    out.status = Status::Failure(StatusCode::kNoStabilisingSolution,
                                 "LQR Riccati equation at " + At(p) + ": " + care.message);
    return out;
  }
  out.P = t.asDiagonal() * care.P * t.asDiagonal();
  out.P = 0.5 * (out.P + out.P.transpose()).eval();
  out.K = care.K * t.asDiagonal();
  out.status = out.P.allFinite() && out.K.allFinite()
                   ? Status::Ok()
                   : Status::Failure(StatusCode::kNoStabilisingSolution,
                                     "LQR Riccati solution at " + At(p) + " is not finite");
  return out;
}

ObserverDesign DesignObserver(const model::LpvPlant& plant, const Weights& weights, double p) {
  ObserverDesign out;
  out.p = p;
  const Eigen::VectorXd t = Scale(plant);
  const Eigen::VectorXd tinv = t.cwiseInverse();
  const int ny = plant.outputs();
  // Filter equation by duality: the regulator CARE with (Ãᵀ, C̃ᵀ, W̃, V), C̃ = C T⁻¹,
  // W̃ = T W Tᵀ. Its K_f = −V⁻¹ C̃ S̃, so L̃ = S̃ C̃ᵀ V⁻¹ = −K_fᵀ.
  const Eigen::MatrixXd a = t.asDiagonal() * plant.A(p) * tinv.asDiagonal();
  const Eigen::MatrixXd c = plant.C * tinv.asDiagonal();
  const Eigen::MatrixXd bw = t.asDiagonal() * DisturbanceInput(plant, GammaMode::kPhysical);
  const Eigen::MatrixXd w = bw * bw.transpose();
  const double sigma2 = weights.sensor_noise * weights.sensor_noise;
  const Eigen::MatrixXd v = sigma2 * Eigen::MatrixXd::Identity(ny, ny);
  const model::CareResult care = model::SolveCare(a.transpose(), c.transpose(), w, v);
  if (!care.ok) {
    out.status = Status::Failure(StatusCode::kNoStabilisingSolution,
                                 "filter Riccati equation at " + At(p) + ": " + care.message);
    return out;
  }
  out.S = tinv.asDiagonal() * care.P * tinv.asDiagonal();
  out.S = 0.5 * (out.S + out.S.transpose()).eval();
  const Eigen::MatrixXd l_scaled = care.P * c.transpose() / sigma2;
  out.L = tinv.asDiagonal() * l_scaled;
  out.status = out.S.allFinite() && out.L.allFinite()
                   ? Status::Ok()
                   : Status::Failure(StatusCode::kNoStabilisingSolution,
                                     "filter Riccati solution at " + At(p) + " is not finite");
  return out;
}

LqrLowerBound PointwiseLqrBound(const model::LpvPlant& plant, const Weights& weights,
                                const Eigen::MatrixXd& Bw, const std::vector<double>& speeds,
                                int threads) {
  assert(Bw.rows() == plant.states());
  LqrLowerBound out;
  out.speeds = speeds;
  out.gamma_lower_bound = -1.0;
  // Every speed alone on `threads` threads; combined in speed order (the first failure wins).
  std::vector<LqrDesign> designs(speeds.size());
  internal::ParallelFor(threads, speeds.size(), nullptr,
                        [&](size_t k) { designs[k] = DesignLqr(plant, weights, speeds[k]); });
  for (size_t k = 0; k < speeds.size(); ++k) {
    const double p = speeds[k];
    const LqrDesign& lqr = designs[k];
    if (!lqr.ok()) {
      out.status = lqr.status;
      return out;
    }
    const double value = (Bw.transpose() * lqr.P * Bw).trace();
    out.pointwise.push_back(value);
    if (value > out.gamma_lower_bound) {
      out.gamma_lower_bound = value;
      out.p_at_max = p;
    }
  }
  assert(!speeds.empty() && "PointwiseLqrBound: no speeds");
  out.status = Status::Ok();
  return out;
}

double RelativeGap(double gamma, double gamma_lower_bound) {
  return (gamma - gamma_lower_bound) / gamma_lower_bound;
}

ObserverSchedule DesignObserverSchedule(const model::LpvPlant& plant, const Weights& weights,
                                        const std::vector<double>& speeds, int threads) {
  ObserverSchedule out;
  std::vector<ObserverDesign> designs(speeds.size());
  internal::ParallelFor(threads, speeds.size(), nullptr,
                        [&](size_t k) { designs[k] = DesignObserver(plant, weights, speeds[k]); });
  for (ObserverDesign& obs : designs) {
    if (!obs.ok()) {
      out.status = obs.status;
      return out;
    }
    out.L.push_back(std::move(obs.L));
  }
  out.status = Status::Ok();
  return out;
}

ConventionalLq DesignConventionalLq(const model::LpvPlant& plant, const Weights& weights,
                                    double p) {
  ConventionalLq out;
  out.p = p;
  const LqrDesign lqr = DesignLqr(plant, weights, p);
  if (!lqr.ok()) {
    out.status = Status::Failure(StatusCode::kNoStabilisingSolution,
                                 "conventional LQ: " + lqr.status.message());
    return out;
  }
  const ObserverDesign obs = DesignObserver(plant, weights, p);
  if (!obs.ok()) {
    out.status = Status::Failure(StatusCode::kNoStabilisingSolution,
                                 "conventional LQ observer: " + obs.status.message());
    return out;
  }
  out.K = lqr.K;
  out.L = obs.L;
  out.status = Status::Ok();
  return out;
}

}  // namespace gyrosyn::synthesis
