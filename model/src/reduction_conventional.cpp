// The conventional comparator ([6], docs/model.md): balanced truncation of the full model at one
// fixed speed p, unstable part kept whole (SLICOT AB09MD), redone for every p.
//
// The truncation is computed for the current → sensor channel u → y only. The unbalance input
// Bd and the sensor-velocity output Cv are carried along with a negligible weight, so they are
// projected by the same truncation without influencing it.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::model {

LpvPlant ReduceConventional(const RotorModel& rotor, double p, int order) {
  RequireMagneticBearings(rotor, "the conventional reduction");
  if (!std::isfinite(p) || p < 0.0) {
    throw std::invalid_argument(rotor.spec.source + ": conventional reduction speed p = " +
                                std::to_string(p) + " rad/s: must be finite and >= 0");
  }
  const LpvPlant full = FullModel(rotor);
  const int nx = full.states();
  if (order < 1 || order > nx) {
    throw std::invalid_argument(rotor.spec.source + ": conventional reduction order " +
                                std::to_string(order) + ": must be in 1.." + std::to_string(nx));
  }
  const Eigen::MatrixXd A = full.A(p);
  // Poles AB09MD keeps whole: Re λ ≥ −√eps (its boundary for ALPHA = 0).
  const double boundary = -std::sqrt(std::numeric_limits<double>::epsilon());
  int unstable = 0;
  const Eigen::VectorXcd ev = Eigenvalues(A);
  for (int i = 0; i < ev.size(); ++i)
    if (ev(i).real() >= boundary) ++unstable;
  if (order < unstable) {
    throw std::invalid_argument(
        rotor.spec.source + ": conventional reduction order " + std::to_string(order) +
        ": the full model has " + std::to_string(unstable) +
        " unstable poles at p = " + std::to_string(p) +
        " rad/s, which are kept whole: need order >= " + std::to_string(unstable));
  }

  constexpr double kPassive = 1e-6;
  const int nu = full.inputs(), ny = full.outputs();
  const int nd = static_cast<int>(full.Bd.cols()), nv = static_cast<int>(full.Cv.rows());
  StateSpace sys;
  sys.A = A;
  sys.B.resize(nx, nu + nd);
  sys.B << full.B, kPassive * full.Bd;
  sys.C.resize(ny + nv, nx);
  sys.C << full.C, kPassive * full.Cv;
  sys.D = Eigen::MatrixXd::Zero(ny + nv, nu + nd);
  const ReductionResult res = BalancedTruncation(sys, order);
  if (!res.ok) {
    throw std::runtime_error(rotor.spec.source + ": conventional reduction at p = " +
                             std::to_string(p) + " rad/s failed: " + res.message);
  }

  LpvPlant plant;
  plant.A0 = res.reduced.A;
  plant.A1 = Eigen::MatrixXd::Zero(order, order);
  plant.B = res.reduced.B.leftCols(nu);
  plant.Bd = res.reduced.B.rightCols(nd) / kPassive;
  plant.C = res.reduced.C.topRows(ny);
  plant.Cv = res.reduced.C.bottomRows(nv) / kPassive;
  plant.pmax = full.pmax;
  plant.ki = full.ki;
  plant.modes_per_plane = 0;
  plant.method = "conventional";
  plant.state_scale = Eigen::VectorXd::Ones(order);
  return plant;
}

}  // namespace gyrosyn::model
