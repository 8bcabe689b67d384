#include "gyrosyn/synthesis/bearing_perturbation.h"

#include <cmath>
#include <cstdio>

namespace gyrosyn::synthesis {
namespace {

std::string Percent(double scale) {
  char buf[32];
  const double pct = 100.0 * (scale - 1.0);
  std::snprintf(buf, sizeof buf, "%s%g %%", pct < 0 ? "−" : "+", std::abs(pct));
  return buf;
}

}  // namespace

model::RotorModel PerturbBearings(const model::RotorModel& rotor, double ki_scale,
                                  double kx_scale) {
  model::RotorModel out = rotor;
  const double dkx_h = (kx_scale - 1.0) * rotor.bearings.kx_h;
  const double dkx_v = (kx_scale - 1.0) * rotor.bearings.kx_v;
  for (int j = 0; j < rotor.num_bearings(); ++j) {
    Eigen::Index dof = 0;
    rotor.F.col(j).cwiseAbs().maxCoeff(&dof);
    // Kh holds −kx at the bearing DOF: a larger negative stiffness lowers it further.
    out.Kh.coeffRef(dof, dof) -= dkx_h;
    out.Kv.coeffRef(dof, dof) -= dkx_v;
  }
  out.F *= ki_scale;
  out.bearings.ki *= ki_scale;
  out.bearings.kx_h *= kx_scale;
  out.bearings.kx_v *= kx_scale;
  return out;
}

std::string PerturbationCorner::Name() const {
  if (ki_scale == 1.0 && kx_scale == 1.0) return "nominal";
  return "ki " + Percent(ki_scale) + ", kx " + Percent(kx_scale);
}

}  // namespace gyrosyn::synthesis
