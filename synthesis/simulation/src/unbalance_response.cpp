#include "gyrosyn/simulation/unbalance_response.h"

#include <cassert>
#include <cmath>
#include <stdexcept>

#include "gyrosyn/model/state_space.h"

namespace gyrosyn::synthesis {

std::vector<double> UniformSpeeds(double p0, double p1, int count) {
  if (count < 2) throw std::invalid_argument("speed grid: count must be ≥ 2");
  std::vector<double> speeds(count);
  for (int k = 0; k < count; ++k) {
    speeds[k] = k == count - 1 ? p1 : p0 + (p1 - p0) * k / (count - 1);
  }
  return speeds;
}

UnbalanceResponsePoint FrozenUnbalanceResponseAt(const model::LpvPlant& full,
                                                 const Unbalance& unbalance,
                                                 const ObserverController& controller, double p) {
  using cd = std::complex<double>;
  const int n = full.states(), nr = controller.design.states();
  const int nz = n + nr;
  UnbalanceResponsePoint pt;
  pt.p = p;
  const Eigen::MatrixXd acl = LoopMatrix(full, controller, p);
  pt.max_real = model::MaxRealPart(acl);
  pt.stable = pt.max_real < 0.0;

  // Force phasors at s = jp, turning with the spin (v → h, forward whirl): F_h = U p² e^{jφ0},
  // F_v = j F_h, i.e. f_v = Re{j U p² e^{j(pt + φ0)}} = −U p² sin(pt + φ0).
  const cd fh = unbalance.magnitude * p * p * std::polar(1.0, unbalance.phase);
  const cd fv = cd(0.0, 1.0) * fh;
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(nz);
  rhs.head(n) = full.Bd.col(0).cast<cd>() * fh + full.Bd.col(1).cast<cd>() * fv;
  Eigen::MatrixXcd m = -acl.cast<cd>();
  m.diagonal().array() += cd(0.0, p);
  const Eigen::VectorXcd zz = m.partialPivLu().solve(rhs);

  Eigen::MatrixXd K, L;
  double p_obs = 0.0;
  controller.At(p, &K, &L, &p_obs);
  pt.y = full.C.cast<cd>() * zz.head(n);
  pt.u = K.cast<cd>() * zz.tail(nr);
  pt.y_amplitude = pt.y.cwiseAbs();
  pt.u_amplitude = pt.u.cwiseAbs();
  return pt;
}

UnbalanceResponse FrozenUnbalanceResponse(const model::LpvPlant& full, const Unbalance& unbalance,
                                          const ObserverController& controller,
                                          const std::vector<double>& speeds, int monitor_output) {
  controller.Validate(full, "unbalance response");
  if (monitor_output < 0 || monitor_output >= full.outputs()) {
    throw std::invalid_argument("unbalance response: monitor_output: must be in [0, " +
                                std::to_string(full.outputs()) + ")");
  }
  UnbalanceResponse out;
  out.controller = controller.name;
  out.all_stable = true;
  for (double p : speeds) {
    if (!std::isfinite(p) || p < 0.0) {
      throw std::invalid_argument("unbalance response: speeds must be finite and ≥ 0");
    }
    UnbalanceResponsePoint pt = FrozenUnbalanceResponseAt(full, unbalance, controller, p);
    if (!pt.stable) {
      out.all_stable = false;
      out.unstable_speeds.push_back(p);
    } else {
      const double a = pt.y_amplitude(monitor_output);
      if (a > out.peak_displacement) {
        out.peak_displacement = a;
        out.peak_speed = p;
      }
      const double c = pt.u_amplitude.size() ? pt.u_amplitude.maxCoeff() : 0.0;
      if (c > out.peak_current) {
        out.peak_current = c;
        out.peak_current_speed = p;
      }
    }
    out.points.push_back(std::move(pt));
  }
  return out;
}

}  // namespace gyrosyn::synthesis
