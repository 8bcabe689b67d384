#include "gyrosyn/synthesis/deployment.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/state_space.h"
#include "gyrosyn/synthesis/verification.h"
#include "parallel_for.h"

namespace gyrosyn::synthesis {
namespace {

bool Cancelled(const std::atomic<bool>* cancel) { return cancel != nullptr && cancel->load(); }

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

Eigen::MatrixXd ContinuousLoopMatrix(const GainTable& table, const model::LpvPlant& full,
                                     ControllerKind kind, double p, Eigen::MatrixXd* K) {
  if (kind == ControllerKind::kGainScheduled) {
    *K = table.GainAt(p);
    return ObserverClosedLoop(full, p, table.plant, p, *K, table.ObserverGainAt(p));
  }
  *K = table.lq.K;
  return ObserverClosedLoop(full, p, table.plant, table.lq.p, table.lq.K, table.lq.L);
}

bool Passes(const SampledCheck& c, IsoZone max_zone) {
  return c.checked && c.stable && static_cast<int>(c.iso.zone) <= static_cast<int>(max_zone);
}

// A corner's figures from the checks of its two controllers (the margins without the per-speed
// lists; the whole margins in *gs_iso / *lq_iso when given).
void FillCorner(const ContinuousCheck& gs, const ContinuousCheck* lq, PerturbationCorner* corner,
                IsoMargin* gs_iso = nullptr, IsoMargin* lq_iso = nullptr) {
  auto fill = [](const ContinuousCheck& c, bool* stable, double* max_real, IsoMargin* iso,
                 IsoMargin* whole) {
    *stable = c.stable;
    *max_real = c.max_real;
    if (whole != nullptr) *whole = c.iso;
    *iso = c.iso;
    iso->per_speed.clear();
  };
  fill(gs, &corner->gs_stable, &corner->gs_max_real, &corner->gs_iso, gs_iso);
  if (lq != nullptr) fill(*lq, &corner->lq_stable, &corner->lq_max_real, &corner->lq_iso, lq_iso);
}

// Both controllers (LQ only if the table has one) on `full` at `speeds`, into `corner`. False
// when cancelled.
bool CheckCorner(const GainTable& table, const model::LpvPlant& full,
                 const std::vector<double>& speeds, const std::atomic<bool>* cancel, int threads,
                 PerturbationCorner* corner) {
  const ContinuousCheck gs =
      CheckContinuousLoop(table, full, ControllerKind::kGainScheduled, speeds, cancel, threads);
  if (Cancelled(cancel)) return false;
  if (table.lq.K.size() == 0) {
    FillCorner(gs, nullptr, corner);
    return true;
  }
  const ContinuousCheck lq =
      CheckContinuousLoop(table, full, ControllerKind::kLq, speeds, cancel, threads);
  if (Cancelled(cancel)) return false;
  FillCorner(gs, &lq, corner);
  return true;
}

std::string MarginLine(const char* label, const IsoMargin& m, int inputs) {
  if (!m.checked) return "";
  std::ostringstream s;
  s << "  " << label << "peak |S| = " << Fmt("%.4g", m.peak) << " ("
    << Fmt("%.2f", 20.0 * std::log10(m.peak)) << " dB), zone " << ToString(m.zone)
    << ", worst at p = " << Fmt("%.6g", m.worst_speed) << " rad/s, axis "
    << AxisName(m.worst_axis, inputs) << ", ω = " << Fmt("%.6g", m.worst_frequency) << " rad/s\n";
  return s.str();
}

}  // namespace

std::vector<FieldError> DeploymentSettings::Check() const {
  std::vector<FieldError> errors;
  if (sample_time && !(*sample_time > 0.0 && *sample_time <= 0.1)) {
    errors.push_back({"synthesis.sample_time",
                      "must be a number in (0, 0.1] s, got " + Fmt("%.17g", *sample_time)});
  }
  if (!(perturb_ki >= 0.0 && perturb_ki <= 0.9)) {
    errors.push_back({"verification.perturb_ki",
                      "must be a fraction in [0, 0.9], got " + Fmt("%.17g", perturb_ki)});
  }
  if (!(perturb_kx >= 0.0 && perturb_kx <= 0.9)) {
    errors.push_back({"verification.perturb_kx",
                      "must be a fraction in [0, 0.9], got " + Fmt("%.17g", perturb_kx)});
  }
  if (verification_modes < kVerificationModesAuto) {
    errors.push_back(
        {"verification.model_modes", "must be an integer ≥ 1, \"auto\" or \"full\", got " +
                                         std::to_string(verification_modes)});
  }
  return errors;
}

int VerificationModes(int requested, const model::RotorModel& rotor, int design_modes) {
  const int max_r = rotor.dofs_per_plane;
  if (requested == kVerificationModesFull) return 0;
  if (requested == kVerificationModesAuto) {
    if (4 * max_r <= kAutoFullModelStates) return 0;  // the full model has 8n = 4·(2n) states
    const int r = std::min(max_r, std::max(2 * design_modes, 12));
    return r == max_r ? 0 : r;
  }
  const std::string rule = VerificationModesRule(requested, rotor, design_modes);
  if (!rule.empty()) throw std::invalid_argument("verification.model_modes: " + rule);
  return requested;
}

std::string VerificationModesRule(int requested, const model::RotorModel& rotor, int design_modes) {
  const int low = std::max(1, design_modes), high = rotor.dofs_per_plane;
  if (requested >= low && requested <= high) return "";
  return "must be an integer in [r, 2n] = [" + std::to_string(low) + ", " + std::to_string(high) +
         "] for this design and rotor (at least the design's modes per plane), \"auto\" or "
         "\"full\", got " +
         std::to_string(requested);
}

model::LpvPlant VerificationPlant(const model::RotorModel& rotor, int modes) {
  if (modes == 0) return model::FullModel(rotor);
  return model::ReduceRotor(rotor, model::ReductionMethod::kModal, modes);
}

ContinuousCheck CheckContinuousLoop(const GainTable& table, const model::LpvPlant& full,
                                    ControllerKind kind, const std::vector<double>& speeds,
                                    const std::atomic<bool>* cancel, int threads) {
  ContinuousCheck out;
  out.max_real = -std::numeric_limits<double>::infinity();
  // Each speed alone (pure functions of the table and the model), shared among the threads by
  // a counter; the results are combined below in speed order, whatever the thread count.
  std::vector<SensitivityPeaks> peaks(speeds.size());
  internal::ParallelFor(threads, speeds.size(), cancel, [&](size_t k) {
    Eigen::MatrixXd K;
    const Eigen::MatrixXd acl = ContinuousLoopMatrix(table, full, kind, speeds[k], &K);
    peaks[k] = SensitivityPeak(ObserverSensitivityLoop(acl, full.B, K));
  });
  if (Cancelled(cancel)) {
    out.iso.checked = false;
    return out;
  }
  out.per_speed_max_real.resize(speeds.size());
  for (size_t k = 0; k < speeds.size(); ++k) {
    out.max_real = std::max(out.max_real, peaks[k].pole_bound);
    out.per_speed_max_real[k] =
        peaks[k].eigenvalues_ok ? peaks[k].pole_bound : std::numeric_limits<double>::quiet_NaN();
    out.iso.Add(speeds[k], peaks[k]);
  }
  out.stable = out.max_real < 0.0;
  return out;
}

IsoMargin ContinuousIsoMargin(const GainTable& table, const model::LpvPlant& full,
                              ControllerKind kind, const std::vector<double>& speeds,
                              const std::atomic<bool>* cancel) {
  return CheckContinuousLoop(table, full, kind, speeds, cancel).iso;
}

SampledDesign DiscretiseGainTable(const GainTable& table, double Ts) {
  SampledDesign out;
  ContinuousObserverTable gs;
  gs.speeds = table.speeds;
  for (size_t k = 0; k < table.speeds.size(); ++k) gs.A.push_back(table.plant.A(table.speeds[k]));
  gs.K = table.K;
  gs.L = table.L;
  gs.B = table.plant.B;
  gs.C = table.plant.C;
  out.gs = DiscretiseObserverController(gs, Ts);
  if (table.lq.K.size() != 0) {
    ContinuousObserverTable lq;
    lq.speeds = {table.lq.p};
    lq.A = {table.plant.A(table.lq.p)};
    lq.K = {table.lq.K};
    lq.L = {table.lq.L};
    lq.B = table.plant.B;
    lq.C = table.plant.C;
    out.lq = DiscretiseObserverController(lq, Ts);
  }
  return out;
}

SampledCheck CheckSampledLoop(const DiscreteController& controller, bool scheduled,
                              const model::LpvPlant& full, const std::vector<double>& speeds,
                              const std::atomic<bool>* cancel) {
  SampledCheck out;
  out.sample_time = controller.sample_time;
  out.max_abs_eig = 0.0;
  for (double p : speeds) {
    if (Cancelled(cancel)) return SampledCheck{};
    const ZohDiscretisation truth = ZohDiscretise(full.A(p), full.B, controller.sample_time);
    const SensitivityLoop loop = SampledSensitivityLoop(truth, full.C, controller,
                                                        scheduled ? p : controller.speeds.front());
    const SensitivityPeaks peaks = SensitivityPeak(loop);
    out.max_abs_eig = std::max(out.max_abs_eig, peaks.pole_bound);
    if (!peaks.stable) out.unstable_speeds.push_back(p);
    out.iso.Add(p, peaks);
  }
  out.stable = out.unstable_speeds.empty();
  out.checked = true;
  return out;
}

MaxSampleTime FindMaxSampleTime(const GainTable& table, const model::LpvPlant& full,
                                const std::vector<double>& speeds, IsoZone max_zone,
                                double rel_tol) {
  MaxSampleTime out;
  out.max_zone = max_zone;
  constexpr double kMin = 1e-6, kMax = 0.1;
  auto check = [&](double Ts) {
    ++out.evaluations;
    return CheckSampledLoop(DiscretiseGainTable(table, Ts).gs, true, full, speeds);
  };
  double lo = 0.0, hi = 0.0;
  SampledCheck at_lo;
  double Ts = 1e-4;
  SampledCheck c = check(Ts);
  if (Passes(c, max_zone)) {
    lo = Ts;
    at_lo = c;
    while (hi == 0.0) {
      if (lo >= kMax) {
        out.found = false;
        out.sample_time = lo;
        out.at_limit = at_lo;
        out.message = "still stable in zone " + ToString(max_zone) + " at the bound 0.1 s";
        return out;
      }
      Ts = std::min(2.0 * lo, kMax);
      c = check(Ts);
      if (Passes(c, max_zone)) {
        lo = Ts;
        at_lo = c;
      } else {
        hi = Ts;
      }
    }
  } else {
    hi = Ts;
    while (lo == 0.0) {
      Ts = hi / 2.0;
      if (Ts < kMin) {
        out.found = false;
        out.failing = hi;
        out.message =
            "not stable in zone " + ToString(max_zone) + " even at " + Fmt("%g", hi) + " s";
        return out;
      }
      c = check(Ts);
      if (Passes(c, max_zone)) {
        lo = Ts;
        at_lo = c;
      } else {
        hi = Ts;
      }
    }
  }
  while (hi / lo > 1.0 + rel_tol) {
    Ts = std::sqrt(lo * hi);
    c = check(Ts);
    if (Passes(c, max_zone)) {
      lo = Ts;
      at_lo = c;
    } else {
      hi = Ts;
    }
  }
  out.found = true;
  out.sample_time = lo;
  out.failing = hi;
  out.at_limit = at_lo;
  out.message = "largest Ts with a stable sampled GS loop in zone ≤ " + ToString(max_zone) + ": " +
                Fmt("%.4g", lo * 1e6) + " µs (fails at " + Fmt("%.4g", hi * 1e6) + " µs; " +
                std::to_string(out.evaluations) + " evaluations)";
  return out;
}

PerturbationSummary CheckBearingBox(const GainTable& table, const model::RotorModel& rotor,
                                    double ki, double kx, const std::vector<double>& speeds,
                                    const std::atomic<bool>* cancel,
                                    const PerturbationCorner* nominal, int threads,
                                    int verification_modes) {
  PerturbationSummary out;
  out.ki = ki;
  out.kx = kx;
  std::vector<std::pair<double, double>> scales = {{1.0, 1.0}};
  for (double si : {-1.0, 1.0}) {
    for (double sx : {-1.0, 1.0}) scales.push_back({1.0 + si * ki, 1.0 + sx * kx});
  }
  for (const auto& [ki_scale, kx_scale] : scales) {
    if (nominal != nullptr && ki_scale == 1.0 && kx_scale == 1.0) {
      out.corners.push_back(*nominal);
      continue;
    }
    PerturbationCorner corner;
    corner.ki_scale = ki_scale;
    corner.kx_scale = kx_scale;
    const model::LpvPlant truth =
        VerificationPlant(PerturbBearings(rotor, ki_scale, kx_scale), verification_modes);
    if (!CheckCorner(table, truth, speeds, cancel, threads, &corner)) return PerturbationSummary{};
    out.corners.push_back(corner);
  }
  auto worse = [](const IsoMargin& a, double a_re, const IsoMargin& b, double b_re) {
    if (a.peak != b.peak) return !(a.peak <= b.peak);
    return a_re > b_re;
  };
  for (size_t i = 1; i < out.corners.size(); ++i) {
    const auto& c = out.corners[i];
    const auto& wg = out.corners[out.worst_gs];
    if (worse(c.gs_iso, c.gs_max_real, wg.gs_iso, wg.gs_max_real)) out.worst_gs = int(i);
    const auto& wl = out.corners[out.worst_lq];
    if (worse(c.lq_iso, c.lq_max_real, wl.lq_iso, wl.lq_max_real)) out.worst_lq = int(i);
  }
  out.checked = true;
  return out;
}

FullModelPoles NominalLoops::poles() const {
  if (!model.reduced) return {speeds, gs.per_speed_max_real, lq.per_speed_max_real, {}, 0.0};
  const bool all = std::find(exact.begin(), exact.end(), false) == exact.end();
  return {speeds, full_gs_max_real, full_lq_max_real, all ? std::vector<bool>{} : exact,
          std::max(model.gs_max_real_error, model.lq_max_real_error)};
}

std::vector<std::string> FullPolesNames() { return {"grid", "all"}; }

std::string ToString(FullPoles mode) { return mode == FullPoles::kAll ? "all" : "grid"; }

FullPoles ParseFullPoles(const std::string& name) {
  if (name == "grid") return FullPoles::kGrid;
  if (name == "all") return FullPoles::kAll;
  throw std::invalid_argument("verification.full_poles: must be \"grid\" or \"all\", got '" + name +
                              "'");
}

std::vector<size_t> FullPoleSpeeds(size_t count, int stride, const std::vector<size_t>& worst) {
  std::vector<size_t> at;
  if (count == 0) return at;
  const size_t step = static_cast<size_t>(std::max(1, stride));
  for (size_t k = 0; k < count; k += step) at.push_back(k);
  at.push_back(count - 1);
  for (size_t k : worst) {
    if (k < count) at.push_back(k);
  }
  std::sort(at.begin(), at.end());
  at.erase(std::unique(at.begin(), at.end()), at.end());
  return at;
}

std::vector<size_t> UndecidedPoleSpeeds(const std::vector<double>& reduced,
                                        const std::vector<bool>& exact, double error,
                                        double worst) {
  const double below = std::min(0.0, worst) - kUndecidedErrorFactor * error;
  std::vector<size_t> at;
  for (size_t k = 0; k < reduced.size(); ++k) {
    if (k < exact.size() && exact[k]) continue;
    if (std::isnan(reduced[k]) || !(reduced[k] < below)) at.push_back(k);
  }
  return at;
}

namespace {

// |a − b| of two peaks, either of which may be ∞ (an unstable loop): 0 when both are.
double PeakDifference(double a, double b) {
  if (std::isinf(a) && std::isinf(b)) return 0.0;
  return std::abs(a - b);
}

// The verification model's measured error (NominalLoops::model) and the full model's poles:
// at every dense speed (kAll), or at FullPoleSpeeds and then UndecidedPoleSpeeds (kGrid).
bool MeasureVerificationModel(const GainTable& table, const model::LpvPlant& full,
                              const model::LpvPlant& verification, FullPoles full_poles,
                              const std::atomic<bool>* cancel, int threads, NominalLoops* out) {
  const std::vector<double>& speeds = out->speeds;
  const bool have_lq = table.lq.K.size() != 0;
  VerificationModelReport& m = out->model;
  m.reduced = true;
  m.modes_per_plane = verification.modes_per_plane;
  m.states = verification.states();
  m.full_states = full.states();
  m.full_poles = ToString(full_poles);
  m.dense_speeds = static_cast<int>(speeds.size());
  // The full model's closed-loop eigenvalues, eigenvalues only (no Schur vectors, no
  // eigenvectors, no sensitivity), at the speeds `at`; the verification model's values stand
  // at the others until computed.
  out->full_gs_max_real = out->gs.per_speed_max_real;
  if (have_lq) out->full_lq_max_real = out->lq.per_speed_max_real;
  out->exact.assign(speeds.size(), false);
  auto compute = [&](const std::vector<size_t>& at) {
    internal::ParallelFor(threads, at.size(), cancel, [&](size_t i) {
      const size_t k = at[i];
      Eigen::MatrixXd K;
      out->full_gs_max_real[k] = model::MaxRealPart(
          ContinuousLoopMatrix(table, full, ControllerKind::kGainScheduled, speeds[k], &K));
      if (have_lq) {
        out->full_lq_max_real[k] = model::MaxRealPart(
            ContinuousLoopMatrix(table, full, ControllerKind::kLq, speeds[k], &K));
      }
    });
    for (size_t k : at) out->exact[k] = true;
    return !Cancelled(cancel);
  };
  auto max_error = [&](const std::vector<double>& reduced, const std::vector<double>& exact) {
    double e = 0.0;
    for (size_t k = 0; k < exact.size(); ++k) {
      if (!out->exact[k] || std::isnan(reduced[k])) continue;  // nothing to compare there
      e = std::max(e, std::abs(reduced[k] - exact[k]));
    }
    return e;
  };
  auto argmax = [](const std::vector<double>& v) {
    size_t best = 0;
    for (size_t k = 1; k < v.size(); ++k) {
      if (v[k] > v[best] || std::isnan(v[best])) best = k;
    }
    return best;
  };
  if (full_poles == FullPoles::kAll) {
    std::vector<size_t> all(speeds.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = k;
    if (!compute(all)) return false;
  } else {
    std::vector<size_t> worst = {argmax(out->gs.per_speed_max_real)};
    if (have_lq) worst.push_back(argmax(out->lq.per_speed_max_real));
    if (!compute(FullPoleSpeeds(speeds.size(), kFullPolesStride, worst))) return false;
    // Where the verification model decides neither stability nor the worst value, given its
    // error measured so far, the full model decides; again while the error grows (each round
    // adds a speed or stops). Both controllers are computed at every such speed.
    auto exact_max = [&](const std::vector<double>& v) {
      double w = -std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < v.size(); ++k) {
        if (out->exact[k] && !std::isnan(v[k])) w = std::max(w, v[k]);
      }
      return w;
    };
    for (;;) {
      const double error =
          std::max(max_error(out->gs.per_speed_max_real, out->full_gs_max_real),
                   have_lq ? max_error(out->lq.per_speed_max_real, out->full_lq_max_real) : 0.0);
      std::vector<size_t> undecided = UndecidedPoleSpeeds(out->gs.per_speed_max_real, out->exact,
                                                          error, exact_max(out->full_gs_max_real));
      if (have_lq) {
        for (size_t k : UndecidedPoleSpeeds(out->lq.per_speed_max_real, out->exact, error,
                                            exact_max(out->full_lq_max_real))) {
          undecided.push_back(k);
        }
        std::sort(undecided.begin(), undecided.end());
        undecided.erase(std::unique(undecided.begin(), undecided.end()), undecided.end());
      }
      if (undecided.empty()) break;
      if (!compute(undecided)) return false;
    }
  }
  m.exact_pole_speeds = static_cast<int>(std::count(out->exact.begin(), out->exact.end(), true));
  m.gs_max_real_error = max_error(out->gs.per_speed_max_real, out->full_gs_max_real);
  if (have_lq) m.lq_max_real_error = max_error(out->lq.per_speed_max_real, out->full_lq_max_real);
  // Sensitivity peaks of the full model where they matter most: both ends of the range and the
  // speeds of the worst nominal peaks.
  std::vector<size_t> at = {0, speeds.size() - 1};
  auto index_of = [&](double p) {
    return static_cast<size_t>(std::lower_bound(speeds.begin(), speeds.end(), p) - speeds.begin());
  };
  at.push_back(index_of(out->gs.iso.worst_speed));
  if (have_lq) at.push_back(index_of(out->lq.iso.worst_speed));
  std::sort(at.begin(), at.end());
  at.erase(std::unique(at.begin(), at.end()), at.end());
  at.erase(std::remove_if(at.begin(), at.end(), [&](size_t k) { return k >= speeds.size(); }),
           at.end());
  std::vector<double> gs_peak(at.size(), 0.0), lq_peak(at.size(), 0.0);
  internal::ParallelFor(threads, at.size(), cancel, [&](size_t i) {
    Eigen::MatrixXd K;
    const double p = speeds[at[i]];
    Eigen::MatrixXd acl = ContinuousLoopMatrix(table, full, ControllerKind::kGainScheduled, p, &K);
    gs_peak[i] = SensitivityPeak(ObserverSensitivityLoop(acl, full.B, K)).peak;
    if (have_lq) {
      acl = ContinuousLoopMatrix(table, full, ControllerKind::kLq, p, &K);
      lq_peak[i] = SensitivityPeak(ObserverSensitivityLoop(acl, full.B, K)).peak;
    }
  });
  if (Cancelled(cancel)) return false;
  for (size_t i = 0; i < at.size(); ++i) {
    m.peak_speeds.push_back(speeds[at[i]]);
    m.gs_peak_error =
        std::max(m.gs_peak_error, PeakDifference(out->gs.iso.per_speed[at[i]].peak, gs_peak[i]));
    if (have_lq) {
      m.lq_peak_error =
          std::max(m.lq_peak_error, PeakDifference(out->lq.iso.per_speed[at[i]].peak, lq_peak[i]));
    }
  }
  return true;
}

}  // namespace

NominalLoops CheckNominalLoops(const GainTable& table, const model::LpvPlant& full,
                               const std::atomic<bool>* cancel, int threads,
                               const model::LpvPlant* verification, FullPoles full_poles) {
  NominalLoops out;
  out.speeds = DenseVerificationSpeeds(table.plant.pmax, table.options.grid_points);
  const model::LpvPlant& truth = verification != nullptr ? *verification : full;
  out.gs = CheckContinuousLoop(table, truth, ControllerKind::kGainScheduled, out.speeds, cancel,
                               threads);
  if (Cancelled(cancel)) return NominalLoops{};
  if (table.lq.K.size() != 0) {
    out.lq = CheckContinuousLoop(table, truth, ControllerKind::kLq, out.speeds, cancel, threads);
    if (Cancelled(cancel)) return NominalLoops{};
  }
  out.model.states = out.model.full_states = full.states();
  if (verification != nullptr &&
      !MeasureVerificationModel(table, full, *verification, full_poles, cancel, threads, &out)) {
    return NominalLoops{};
  }
  out.checked = true;
  return out;
}

bool RunDeploymentChecks(const DeploymentSettings& settings, const model::RotorModel& rotor,
                         const model::LpvPlant& full, GainTable* table,
                         const std::atomic<bool>* cancel, const NominalLoops* given) {
  const std::vector<double> speeds =
      DenseVerificationSpeeds(table->plant.pmax, table->options.grid_points);
  const int modes =
      VerificationModes(settings.verification_modes, rotor, table->plant.modes_per_plane);
  // The verification model (the full model itself unless it is reduced).
  std::optional<model::LpvPlant> reduced;
  if (modes > 0) reduced = VerificationPlant(rotor, modes);
  const model::LpvPlant& truth = reduced ? *reduced : full;
  NominalLoops computed;
  if (given == nullptr || !given->checked || given->speeds != speeds ||
      given->model.modes_per_plane != modes) {
    computed = CheckNominalLoops(*table, full, cancel, settings.threads,
                                 reduced ? &*reduced : nullptr, settings.full_poles);
    if (!computed.checked) return false;
    given = &computed;
  }
  table->verification_model = given->model;
  PerturbationCorner nominal;
  const bool have_lq = table->lq.K.size() != 0;
  FillCorner(given->gs, have_lq ? &given->lq : nullptr, &nominal, &table->iso_gs, &table->iso_lq);
  if (given->model.reduced) {
    // The nominal point's stability is known exactly: the full model's poles.
    auto worst = [](const std::vector<double>& v) {
      double m = -std::numeric_limits<double>::infinity();
      for (double x : v) m = std::max(m, x);
      return m;
    };
    nominal.gs_max_real = worst(given->full_gs_max_real);
    nominal.gs_stable = nominal.gs_max_real < 0.0;
    if (have_lq) {
      nominal.lq_max_real = worst(given->full_lq_max_real);
      nominal.lq_stable = nominal.lq_max_real < 0.0;
    }
  }
  if (settings.sample_time) {
    table->sampled = DiscretiseGainTable(*table, *settings.sample_time);
    table->sampled.gs_check = CheckSampledLoop(table->sampled.gs, true, truth, speeds, cancel);
    if (Cancelled(cancel)) return false;
    if (!table->sampled.lq.empty()) {
      table->sampled.lq_check = CheckSampledLoop(table->sampled.lq, false, truth, speeds, cancel);
      if (Cancelled(cancel)) return false;
    }
  } else {
    table->sampled = SampledDesign{};
  }
  if (settings.perturb_ki > 0.0 || settings.perturb_kx > 0.0) {
    table->perturbation = CheckBearingBox(*table, rotor, settings.perturb_ki, settings.perturb_kx,
                                          speeds, cancel, &nominal, settings.threads, modes);
    if (Cancelled(cancel)) return false;
  } else {
    table->perturbation = PerturbationSummary{};
  }
  return true;
}

std::string DeploymentReport(const GainTable& t) {
  std::ostringstream s;
  const int nu = t.inputs();
  const VerificationModelReport& vm = t.verification_model;
  if (t.iso_gs.checked) {
    s << "ISO 14839-3 (sensitivity per AMB axis, " << (vm.reduced ? "verification" : "full")
      << " model; A < 3, B < 4, C < 5, D):\n"
      << MarginLine("GS: ", t.iso_gs, nu) << MarginLine("LQ: ", t.iso_lq, nu);
  }
  if (vm.reduced) {
    std::string at;
    for (double p : vm.peak_speeds) at += (at.empty() ? "" : ", ") + Fmt("%.6g", p);
    s << "  verification model: modal, " << vm.modes_per_plane << " modes per plane (" << vm.states
      << " of the full model's " << vm.full_states << " states; verification.model_modes)\n"
      << "    measured error against the full model, nominal loops: max Re λ "
      << Fmt("%.3g", vm.gs_max_real_error) << " s⁻¹ (GS), " << Fmt("%.3g", vm.lq_max_real_error)
      << " s⁻¹ (LQ) at "
      << (vm.exact_pole_speeds == vm.dense_speeds
              ? std::string("every dense speed")
              : std::to_string(vm.exact_pole_speeds) + " of " + std::to_string(vm.dense_speeds) +
                    " dense speeds (verification.full_poles = grid)")
      << "; peak |S| " << Fmt("%.3g", vm.gs_peak_error) << " (GS), "
      << Fmt("%.3g", vm.lq_peak_error) << " (LQ) at p = " << at << " rad/s\n";
  }
  if (!t.sampled.empty()) {
    const auto line = [&](const char* label, const SampledCheck& c) {
      if (!c.checked) return;
      s << "  sampled " << label << " at Ts = " << Fmt("%.4g", c.sample_time * 1e6)
        << " µs: " << (c.stable ? "stable" : "UNSTABLE") << " (spectral radius "
        << Fmt("%.8f", c.max_abs_eig) << ")";
      if (c.stable) {
        s << ", peak |S| = " << Fmt("%.4g", c.iso.peak) << ", zone " << ToString(c.iso.zone);
      }
      s << "\n";
    };
    line("GS", t.sampled.gs_check);
    line("LQ", t.sampled.lq_check);
  }
  const PerturbationSummary& b = t.perturbation;
  if (b.checked) {
    s << "  bearing constants ki ±" << Fmt("%g", 100 * b.ki) << " %, kx ±" << Fmt("%g", 100 * b.kx)
      << " % (nominal + 4 corners):\n";
    // On a verification model, a corner whose max Re λ lies within ten times the model's
    // measured nominal error (the larger of both controllers') of zero is not decided here.
    const double error = std::max(vm.gs_max_real_error, vm.lq_max_real_error);
    auto undecided = [&](double max_real) {
      return vm.reduced && std::abs(max_real) <= kUndecidedErrorFactor * error;
    };
    bool any_undecided = false;
    for (size_t i = 0; i < b.corners.size(); ++i) {
      const auto& c = b.corners[i];
      // The nominal point (first) carries the full model's poles: always decided.
      const bool gs_open = i > 0 && undecided(c.gs_max_real);
      const bool lq_open = i > 0 && undecided(c.lq_max_real);
      any_undecided |= gs_open || lq_open;
      s << "    " << c.Name() << ": GS " << (c.gs_stable ? "" : "UNSTABLE, ")
        << (gs_open ? "UNDECIDED, " : "") << "peak " << Fmt("%.4g", c.gs_iso.peak) << " zone "
        << ToString(c.gs_iso.zone) << "; LQ " << (c.lq_stable ? "" : "UNSTABLE, ")
        << (lq_open ? "UNDECIDED, " : "") << "peak " << Fmt("%.4g", c.lq_iso.peak) << " zone "
        << ToString(c.lq_iso.zone) << "\n";
    }
    if (any_undecided) {
      s << "    UNDECIDED: max Re λ within " << Fmt("%g", kUndecidedErrorFactor)
        << "× the verification model's error of 0; check with --verification-modes full\n";
    }
    s << "    worst corner: GS " << b.corners[b.worst_gs].Name() << ", LQ "
      << b.corners[b.worst_lq].Name() << "\n";
  }
  return s.str();
}

}  // namespace gyrosyn::synthesis
