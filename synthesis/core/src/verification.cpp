#include "gyrosyn/synthesis/verification.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>

#include "gyrosyn/model/state_space.h"
#include "gyrosyn/synthesis/deployment.h"

#include "parallel_for.h"

namespace gyrosyn::synthesis {
namespace {

std::string SpeedList(const std::vector<double>& speeds, size_t max_items = 12) {
  std::ostringstream s;
  s.precision(6);
  for (size_t i = 0; i < speeds.size() && i < max_items; ++i) s << (i ? ", " : "") << speeds[i];
  if (speeds.size() > max_items) s << ", … (" << speeds.size() << " speeds)";
  return s.str();
}

std::string Sci(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

}  // namespace

std::vector<double> DenseVerificationSpeeds(double pmax, int grid_points, int density) {
  assert(grid_points >= 2 && density >= 1);
  const int m = (grid_points - 1) * density + 1;
  std::vector<double> speeds(m);
  for (int k = 0; k < m; ++k) speeds[k] = k == m - 1 ? pmax : pmax * k / (m - 1);
  return speeds;
}

Eigen::MatrixXd ObserverClosedLoop(const model::LpvPlant& truth, double p,
                                   const model::LpvPlant& design, double p_observer,
                                   const Eigen::MatrixXd& K, const Eigen::MatrixXd& L) {
  const int nt = truth.states();
  const int nr = design.states();
  assert(K.rows() == truth.inputs() && K.cols() == nr);
  assert(L.rows() == nr && L.cols() == truth.outputs());
  assert(design.inputs() == truth.inputs() && design.outputs() == truth.outputs());
  Eigen::MatrixXd acl(nt + nr, nt + nr);
  acl.topLeftCorner(nt, nt) = truth.A(p);
  acl.topRightCorner(nt, nr).noalias() = truth.B * K;
  acl.bottomLeftCorner(nr, nt).noalias() = L * truth.C;
  acl.bottomRightCorner(nr, nr) = design.A(p_observer) + design.B * K - L * design.C;
  return acl;
}

LmiScan ScanLmis(const model::LpvPlant& plant, const SynthesisOptions& opts,
                 const LyapunovSolution& solution, const std::vector<double>& speeds,
                 const VerificationOptions& vopts) {
  LmiScan scan;
  scan.speeds = speeds;
  scan.min_eig = std::numeric_limits<double>::infinity();
  std::vector<bool> violated(speeds.size(), false);
  // Every speed alone on vopts.threads threads, combined below in speed order.
  std::vector<LmiCheck> checks(speeds.size());
  internal::ParallelFor(vopts.threads, speeds.size(), vopts.cancel,
                        [&](size_t k) { checks[k] = CheckLmis(plant, opts, solution, speeds[k]); });
  if (vopts.cancel != nullptr && vopts.cancel->load()) {
    scan.cancelled = true;
    return scan;
  }
  for (size_t k = 0; k < speeds.size(); ++k) {
    const double p = speeds[k];
    const LmiCheck& check = checks[k];
    const double threshold = -vopts.lmi_tolerance;
    scan.lmi1_min_eig.push_back(check.lmi1_min_eig);
    scan.lmi2_min_eig.push_back(check.lmi2_min_eig);
    const double worst = std::min(check.lmi1_min_eig, check.lmi2_min_eig);
    scan.min_eig = std::min(scan.min_eig, worst);
    // NaN (a broken solution) counts as a violation.
    violated[k] = !(worst >= threshold);
    if (violated[k]) scan.violation_speeds.push_back(p);
  }
  // One representative per violating stretch: its most negative point.
  for (size_t k = 0; k < speeds.size();) {
    if (!violated[k]) {
      ++k;
      continue;
    }
    size_t best = k;
    double best_value = std::numeric_limits<double>::infinity();
    for (; k < speeds.size() && violated[k]; ++k) {
      const double v = std::min(scan.lmi1_min_eig[k], scan.lmi2_min_eig[k]);
      if (!(v >= best_value)) {
        best_value = v;
        best = k;
      }
    }
    scan.violation_minima.push_back(speeds[best]);
  }
  if (speeds.empty()) scan.min_eig = 0.0;
  return scan;
}

std::vector<std::string> CheckStoredQuantities(const GainTable& table,
                                               const VerificationOptions& vopts) {
  std::vector<std::string> problems;
  const LyapunovSolution& sol = table.solution;
  const int n = table.states();
  if (sol.X0.rows() != n || sol.Z.size() == 0) {
    problems.push_back("no Lyapunov solution of the plant's size is stored");
    return problems;
  }
  const double gamma = table.gamma, trace = sol.Z.trace();
  if (!(std::isfinite(gamma) && gamma > 0.0)) {
    problems.push_back("gamma = " + Sci(gamma) + " is not a positive finite number");
  } else if (!(std::abs(gamma - trace) <= 1e-6 * std::max(std::abs(gamma), std::abs(trace)))) {
    problems.push_back("gamma = " + Sci(gamma) + " differs from trace(Z) = " + Sci(trace));
  }
  const double bound = table.gamma_lower_bound;
  if (!std::isfinite(bound) || bound < 0.0 ||
      (std::isfinite(gamma) && bound > gamma * (1 + 1e-9))) {
    problems.push_back("gamma_lower_bound = " + Sci(bound) +
                       " is not in [0, gamma = " + Sci(gamma) + "]");
  }
  // K(p_k) against the gain the stored solution gives.
  double worst = 0.0, worst_p = 0.0;
  for (size_t k = 0; k < table.speeds.size() && k < table.K.size(); ++k) {
    const Eigen::MatrixXd expected = sol.Gain(table.speeds[k], table.plant.pmax);
    const double scale = std::max(expected.norm(), std::numeric_limits<double>::min());
    const double err = (table.K[k] - expected).norm() / scale;
    if (!(err <= worst)) {
      worst = std::isfinite(err) ? err : std::numeric_limits<double>::infinity();
      worst_p = table.speeds[k];
    }
  }
  if (!(worst <= 1e-6)) {
    problems.push_back("K(p) differs from Y(p) X(p)^-1 by " + Sci(worst) +
                       " (relative) at p = " + Sci(worst_p) + " rad/s");
  }
  // The LMIs at the synthesis grid points, where the solver enforced them.
  std::vector<double> violated;
  for (double p : table.grid) {
    if (!(p >= 0.0 && p <= table.plant.pmax)) continue;
    const LmiCheck c = CheckLmis(table.plant, table.options, sol, p);
    if (!(std::min(c.lmi1_min_eig, c.lmi2_min_eig) >= -vopts.lmi_tolerance)) violated.push_back(p);
  }
  if (!violated.empty()) {
    problems.push_back("the LMIs are violated at " + std::to_string(violated.size()) +
                       " synthesis grid point(s), p = " + SpeedList(violated));
  }
  return problems;
}

VerificationReport VerifyGainTable(const GainTable& table, const model::LpvPlant* full,
                                   const VerificationOptions& vopts) {
  const model::LpvPlant& plant = table.plant;
  VerificationReport rep;
  // (0) the stored quantities the verdict relies on.
  rep.inconsistencies = CheckStoredQuantities(table, vopts);
  const std::vector<double> speeds =
      DenseVerificationSpeeds(plant.pmax, table.options.grid_points, vopts.density);

  // (1) LMIs between the grid points.
  const LmiScan scan = ScanLmis(plant, table.options, table.solution, speeds, vopts);
  if (scan.cancelled) {
    rep.cancelled = true;
    return rep;
  }
  rep.lmi_min_eig = scan.min_eig;
  rep.lmi_ok = scan.ok();
  rep.lmi_violation_speeds = scan.violation_speeds;

  const bool have_lq = table.lq.K.size() != 0 && table.lq.L.size() != 0;
  rep.full_checked = full != nullptr;
  rep.lq_checked = full != nullptr && have_lq;
  if (full != nullptr) {
    assert(full->inputs() == plant.inputs() && full->outputs() == plant.outputs());
  }
  rep.reduced_max_real = -std::numeric_limits<double>::infinity();
  rep.full_max_real = rep.full_checked ? -std::numeric_limits<double>::infinity() : 0.0;
  rep.lq_full_max_real = rep.lq_checked ? -std::numeric_limits<double>::infinity() : 0.0;

  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const bool shared = vopts.full_poles != nullptr && vopts.full_poles->speeds == speeds &&
                      vopts.full_poles->gs_max_real.size() == speeds.size();
  const bool shared_lq = shared && vopts.full_poles->lq_max_real.size() == speeds.size();
  const bool partial = shared && vopts.full_poles->exact.size() == speeds.size();
  // Every speed alone (shared among vopts.threads threads), combined below in speed order.
  std::vector<SpeedVerification> points(speeds.size());
  internal::ParallelFor(vopts.threads, speeds.size(), vopts.cancel, [&](size_t k) {
    const double p = speeds[k];
    SpeedVerification& pt = points[k];
    pt.p = p;
    pt.lmi1_min_eig = scan.lmi1_min_eig[k];
    pt.lmi2_min_eig = scan.lmi2_min_eig[k];
    const Eigen::MatrixXd K = table.GainAt(p);
    const Eigen::MatrixXd L = table.ObserverGainAt(p);
    // (2) reduced plant with the scheduled observer-based controller.
    pt.reduced_max_real = model::MaxRealPart(ObserverClosedLoop(plant, p, plant, p, K, L));
    // (3) full model, scheduled controller and the LTI LQ controller (read from full_poles
    // when they were computed with the deployment checks).
    if (full != nullptr) {
      const double gs_known = shared ? vopts.full_poles->gs_max_real[k] : kNaN;
      pt.full_max_real = std::isnan(gs_known)
                             ? model::MaxRealPart(ObserverClosedLoop(*full, p, plant, p, K, L))
                             : gs_known;
      if (have_lq) {
        const double lq_known = shared_lq ? vopts.full_poles->lq_max_real[k] : kNaN;
        pt.lq_full_max_real = std::isnan(lq_known)
                                  ? model::MaxRealPart(ObserverClosedLoop(
                                        *full, p, plant, table.lq.p, table.lq.K, table.lq.L))
                                  : lq_known;
      }
    }
  });
  if (vopts.cancel != nullptr && vopts.cancel->load()) {
    rep.cancelled = true;
    return rep;
  }
  for (const SpeedVerification& pt : points) {
    const double p = pt.p;
    if (!(pt.reduced_max_real < 0.0)) rep.reduced_unstable_speeds.push_back(p);
    rep.reduced_max_real = std::max(rep.reduced_max_real, pt.reduced_max_real);
    if (full != nullptr) {
      if (!(pt.full_max_real < 0.0)) rep.full_unstable_speeds.push_back(p);
      rep.full_max_real = std::max(rep.full_max_real, pt.full_max_real);
      if (have_lq) {
        if (!(pt.lq_full_max_real < 0.0)) rep.lq_unstable_speeds.push_back(p);
        rep.lq_full_max_real = std::max(rep.lq_full_max_real, pt.lq_full_max_real);
      }
    }
    rep.points.push_back(pt);
  }
  if (full != nullptr) {
    const std::vector<bool>& exact = vopts.full_poles->exact;
    rep.full_exact_speeds = partial ? static_cast<int>(std::count(exact.begin(), exact.end(), true))
                                    : static_cast<int>(speeds.size());
    if (partial) rep.full_poles_error = vopts.full_poles->error;
  }
  rep.reduced_stable = rep.reduced_unstable_speeds.empty();
  rep.full_stable = rep.full_checked && rep.full_unstable_speeds.empty();
  rep.lq_full_stable = rep.lq_checked && rep.lq_unstable_speeds.empty();
  return rep;
}

VerificationSummary VerificationReport::Summary() const {
  VerificationSummary s;
  s.lmi_min_eig = lmi_min_eig;
  s.reduced_max_real = reduced_max_real;
  s.full_max_real = full_max_real;
  s.lmi_ok = lmi_ok;
  s.reduced_stable = reduced_stable;
  s.full_checked = full_checked;
  s.full_stable = full_stable;
  s.dense_points = static_cast<int>(points.size());
  s.lmi_violation_speeds = lmi_violation_speeds;
  s.full_unstable_speeds = full_unstable_speeds;
  s.verdict = verdict();
  return s;
}

std::string VerificationReport::Report() const {
  std::ostringstream s;
  s << "verification on " << points.size() << " speeds:\n";
  if (consistent()) {
    s << "  (0) stored K, gamma, bound  consistent with the Lyapunov solution\n";
  } else {
    for (const std::string& line : inconsistencies) s << "  (0) INCONSISTENT: " << line << "\n";
  }
  s << "  (1) LMI min eigenvalue      " << Sci(lmi_min_eig)
    << (lmi_ok ? "  ok" : "  VIOLATED at p = " + SpeedList(lmi_violation_speeds)) << "\n";
  s << "  (2) reduced closed loop     max Re = " << Sci(reduced_max_real) << " 1/s"
    << (reduced_stable ? "  stable" : "  UNSTABLE at p = " + SpeedList(reduced_unstable_speeds))
    << "\n";
  if (!full_checked) {
    s << "  (3) full model              not checked (no full model)\n";
  } else {
    s << "  (3) full model, GS          max Re = " << Sci(full_max_real) << " 1/s"
      << (full_stable ? "  stable" : "  UNSTABLE") << "\n";
    if (full_exact_speeds < static_cast<int>(points.size())) {
      s << "      (full model at " << full_exact_speeds << " of " << points.size()
        << " speeds, the verification model elsewhere: measured error " << Sci(full_poles_error)
        << " 1/s there; every other speed lies more than " << kUndecidedErrorFactor
        << " times that below zero and below the worst)\n";
    }
    if (lq_checked) {
      s << "      full model, LQ          max Re = " << Sci(lq_full_max_real) << " 1/s"
        << (lq_full_stable ? "  stable" : "  UNSTABLE") << "\n";
    }
  }
  if (full_checked && !full_stable) {
    s << "\n"
      << "  ************************************************************************\n"
      << "  WARNING: SPILLOVER — the gain-scheduled controller designed on the reduced\n"
      << "  model DESTABILISES THE FULL MODEL (max Re = " << Sci(full_max_real) << " 1/s)\n"
      << "  at p = " << SpeedList(full_unstable_speeds) << " rad/s.\n"
      << "  Increase modes_per_plane or change the weights before using these gains.\n"
      << "  ************************************************************************\n";
  }
  if (lq_checked && !lq_full_stable) {
    s << "  WARNING: the conventional LQ controller destabilises the full model at p = "
      << SpeedList(lq_unstable_speeds) << " rad/s.\n";
  }
  const std::string v = verdict();
  if (v == "passed") {
    s << "  verdict: PASSED (LMIs hold on the dense grid, every closed loop is stable)\n";
  } else if (v == "not_certified") {
    s << "  verdict: NOT CERTIFIED — every closed loop is stable, but the LMIs fail between\n"
      << "  the synthesis grid points (min eigenvalue " << Sci(lmi_min_eig) << "), so γ is\n"
      << "  guaranteed only for the grid speeds. `gyrosyn synth --certify` adds speeds until the\n"
      << "  dense check passes.\n";
  } else {
    s << (consistent() ? "  verdict: FAILED (a closed loop is unstable)\n"
                       : "  verdict: FAILED (the stored gains, γ or bound do not follow from the "
                         "stored solution)\n");
  }
  return s.str();
}

std::string VerificationReport::verdict() const {
  if (!stable() || !consistent()) return "failed";
  return lmi_ok ? "passed" : "not_certified";
}

}  // namespace gyrosyn::synthesis
