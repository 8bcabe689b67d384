#include "gyrosyn/synthesis/design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/synthesis/lq.h"

namespace gyrosyn::synthesis {
namespace {

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string FormatTrials(const std::vector<OrderTrial>& trials);

}  // namespace

std::string DesignOutcome::Summary() const {
  std::ostringstream out;
  if (!ok()) {
    out << "  failed: " << status.message() << "\n";
    return out.str();
  }
  const auto& s = synthesis.solver;
  out << "  γ = " << Fmt("%.10g", table.gamma) << ", pointwise-LQR lower bound "
      << Fmt("%.10g", table.gamma_lower_bound) << " (at p = " << bound.p_at_max << " rad/s), gap "
      << Fmt("%.3f", 100.0 * RelativeGap(table.gamma, table.gamma_lower_bound)) << " %\n"
      << "  solver " << s.backend << ": " << solvers::ToString(s.status) << ", "
      << Fmt("%.3f", s.seconds) << " s, " << s.iterations << " iterations, gap "
      << Fmt("%.3g", s.duality_gap) << "\n";
  if (table.solver.solves > 1) {
    out << "  " << table.solver.solves
        << " solves in total: " << Fmt("%.3f", table.solver.total_seconds) << " s, "
        << table.solver.total_iterations << " iterations\n";
  }
  if (certify_message != "off") out << "  certify: " << certify_message << "\n";
  if (!order_selection.empty()) {
    out << FormatTrials(order_selection) << "  chosen r = " << plant.modes_per_plane << "\n";
  }
  out << verification.Report();
  out << DeploymentReport(table);
  out << FormatStageSeconds(table.stage_seconds);
  return out.str();
}

std::vector<FieldError> DesignSettings::Check() const {
  std::vector<FieldError> errors;
  if (!reduction.automatic_order && reduction.modes_per_plane < 1) {
    errors.push_back({"reduction.modes_per_plane", "must be an integer ≥ 1 or \"auto\", got " +
                                                       std::to_string(reduction.modes_per_plane)});
  }
  if (reduction.cutoff && (!std::isfinite(*reduction.cutoff) || *reduction.cutoff <= 0.0)) {
    errors.push_back({"reduction.cutoff", "must be a finite frequency > 0 (rad/s), got " +
                                              Fmt("%.17g", *reduction.cutoff)});
  }
  if (!std::isfinite(reduction.stability_margin) || reduction.stability_margin < 0.0) {
    errors.push_back({"reduction.stability_margin", "must be a finite number ≥ 0 (1/s), got " +
                                                        Fmt("%.17g", reduction.stability_margin)});
  }
  for (FieldError& e : synthesis.Check()) errors.push_back(std::move(e));
  for (FieldError& e : deployment.Check()) errors.push_back(std::move(e));
  return errors;
}

namespace {

// One design at the fixed order settings.reduction.modes_per_plane.
DesignOutcome DesignAtOrder(const model::RotorModel& rotor, const DesignSettings& settings,
                            const DesignRunOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  // Polled between the stages and, through VerificationOptions, once per verification speed.
  auto cancelled = [&] { return options.cancel != nullptr && options.cancel->load(); };
  VerificationOptions vopts;
  vopts.cancel = options.cancel;
  vopts.threads = settings.synthesis.threads;
  DesignOutcome out;
  StageSeconds& times = out.table.stage_seconds;
  auto clock = std::chrono::steady_clock::now();
  // Seconds since the previous call (or the start): each stage's wall time.
  auto lap = [&clock] {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - clock).count();
    clock = now;
    return s;
  };
  auto stop = [&out] {
    out.status = Status::Failure(StatusCode::kCancelled, "cancelled");
    return out;
  };

  // --- input (std::invalid_argument propagates) ---
  const std::vector<FieldError> errors = settings.Check();
  if (!errors.empty()) throw std::invalid_argument(errors.front().ToString());
  out.rotor_spec = rotor.spec;
  const int r = settings.reduction.modes_per_plane;
  if (r > rotor.dofs_per_plane) {
    throw std::invalid_argument("reduction.modes_per_plane: must be an integer in [1, " +
                                std::to_string(rotor.dofs_per_plane) +
                                "] (1 ≤ r ≤ 2n for this rotor), got " + std::to_string(r));
  }
  const SynthesisOptions& opts = settings.synthesis;
  if (opts.lq_speed > rotor.spec.max_speed) {
    throw std::invalid_argument("synthesis.lq_speed: must lie in [0, p_max] = [0, " +
                                Fmt("%.17g", rotor.spec.max_speed) +
                                "] rad/s for this rotor, got " + Fmt("%.17g", opts.lq_speed));
  }
  // The deployment checks' model, resolved before the solve so that a bad value fails early.
  const int verification_modes =
      options.deployment_checks
          ? VerificationModes(settings.deployment.verification_modes, rotor, r)
          : 0;
  if (cancelled()) return stop();
  out.plant = model::ReduceRotor(rotor, settings.reduction.method, r);
  if (cancelled()) return stop();
  out.full = model::FullModel(rotor);
  times.reduction = lap();
  log("rotor " + out.rotor_spec.name + " (" + out.rotor_spec.source + "), " + out.plant.method +
      " r = " + std::to_string(out.plant.modes_per_plane) + " (" +
      std::to_string(out.plant.states()) + " states), grid " + std::to_string(opts.grid_points) +
      ", rate " + Fmt("%g", opts.rate) + " rad/s², " + ToString(opts.lyapunov) + " Lyapunov, γ " +
      ToString(opts.gamma_mode) + ", solver " + opts.solver);

  if (options.on_lmi) options.on_lmi(BuildGainScheduledLmi(out.plant, opts));
  lap();  // the export is not a stage of the design

  // --- synthesis ---
  SynthesisOptions used = opts;
  SynthesisOptions solve_opts = opts;
  solve_opts.progress = options.progress;
  solve_opts.cancel = options.cancel;
  double total_seconds = 0.0;
  int total_iterations = 0;
  int solves = 1;
  if (settings.certify) {
    CertifiedSynthesis cert = SynthesiseCertified(out.plant, solve_opts, options.certify_rounds,
                                                  vopts, options.warm_start);
    if (cert.cancelled) return stop();
    out.synthesis = std::move(cert.result);
    used = cert.options;
    used.progress = nullptr;
    used.cancel = nullptr;
    total_seconds = cert.total_seconds;
    total_iterations = cert.total_iterations;
    solves = cert.rounds + 1;
    out.certify_message = cert.message;
    log("certify: " + cert.message);
  } else {
    out.synthesis = SynthesiseGainScheduled(out.plant, solve_opts, options.warm_start);
    total_seconds = out.synthesis.solver.seconds;
    total_iterations = out.synthesis.solver.iterations;
  }
  const SynthesisResult& result = out.synthesis;
  times.solve = lap();
  if (result.status.code() == StatusCode::kCancelled || cancelled()) return stop();
  if (!result.ok()) {
    const auto& s = result.solver;
    out.status =
        Status::Failure(StatusCode::kSolverFailed,
                        "solver " + s.backend + " status " + solvers::ToString(s.status) +
                            (s.backend_status.empty() ? "" : " (" + s.backend_status + ")") + ": " +
                            result.status.message());
    return out;
  }

  const Eigen::MatrixXd bw = DisturbanceInput(out.plant, opts.gamma_mode);
  out.bound = PointwiseLqrBound(out.plant, opts.weights, bw, result.speeds, opts.threads);
  if (!out.bound.ok()) {
    out.status =
        Status::Failure(out.bound.status.code(), "lower bound: " + out.bound.status.message());
    return out;
  }
  times.lower_bound = lap();
  if (cancelled()) return stop();
  const ObserverSchedule observers =
      DesignObserverSchedule(out.plant, opts.weights, result.speeds, opts.threads);
  times.observers = lap();
  if (!observers.ok()) {
    out.status =
        Status::Failure(observers.status.code(), "observer: " + observers.status.message());
    return out;
  }
  if (cancelled()) return stop();
  const ConventionalLq lq = DesignConventionalLq(out.plant, opts.weights, opts.lq_speed);
  times.lq = lap();
  if (!lq.ok()) {
    out.status = Status::Failure(lq.status.code(), "conventional LQ: " + lq.status.message());
    return out;
  }

  GainTable& table = out.table;
  table.speeds = result.speeds;
  table.K = result.K;
  table.L = observers.L;
  table.grid = result.speeds;
  table.gamma = result.gamma;
  table.gamma_lower_bound = out.bound.gamma_lower_bound;
  table.options = used;
  table.plant = out.plant;
  table.rotor_name = out.rotor_spec.name;
  table.solution = result.solution;
  table.solver.name = result.solver.backend;
  table.solver.status = solvers::ToString(result.solver.status);
  table.solver.seconds = result.solver.seconds;
  table.solver.iterations = result.solver.iterations;
  table.solver.duality_gap = result.solver.duality_gap;
  table.solver.solves = solves;
  table.solver.total_seconds = total_seconds;
  table.solver.total_iterations = total_iterations;
  table.lq.p = lq.p;
  table.lq.K = lq.K;
  table.lq.L = lq.L;
  if (options.output_grid > 0) {
    std::string why;
    if (!RefineOutputGrid(options.output_grid, &table, &why)) {
      out.status = Status::Failure(StatusCode::kNoStabilisingSolution, "output grid: " + why);
      return out;
    }
  }

  times.lq += lap();  // the output grid re-designs L: counted with the LQ/observer gains
  // --- verification (always) ---
  if (cancelled()) return stop();
  log("verifying on " +
      std::to_string(
          DenseVerificationSpeeds(table.plant.pmax, table.options.grid_points, vopts.density)
              .size()) +
      " speeds");
  // With the deployment checks, the nominal full-model loops are eigendecomposed once for both
  // the ISO margins and verification check 3 (the same matrices).
  NominalLoops nominal;
  FullModelPoles poles;
  if (options.deployment_checks) {
    std::optional<model::LpvPlant> verification;
    if (verification_modes > 0) {
      verification = VerificationPlant(rotor, verification_modes);
      log("verification model: modal, " + std::to_string(verification_modes) +
          " modes per plane (" + std::to_string(verification->states()) + " of the full model's " +
          std::to_string(out.full.states()) +
          " states) for the deployment checks; full-model poles at " +
          (settings.deployment.full_poles == FullPoles::kAll
               ? std::string("every speed")
               : std::string("every ") + std::to_string(kFullPolesStride) +
                     "th speed, the worst speeds and wherever the verification model is "
                     "undecided"));
    }
    nominal =
        CheckNominalLoops(table, out.full, options.cancel, settings.synthesis.threads,
                          verification ? &*verification : nullptr, settings.deployment.full_poles);
    if (!nominal.checked) return stop();
    poles = nominal.poles();
    vopts.full_poles = &poles;
  }
  times.nominal_loops = lap();
  out.verification = VerifyGainTable(table, &out.full, vopts);
  times.verification = lap();
  vopts.full_poles = nullptr;
  if (out.verification.cancelled) return stop();
  table.verification = out.verification.Summary();
  table.verification.certify = out.certify_message;
  table.lq.full_max_real = out.verification.lq_full_max_real;
  table.lq.full_stable = out.verification.lq_full_stable;
  // --- deployment checks: ISO 14839-3, sampled data, bearing constants ---
  if (!options.deployment_checks) {
    out.status = Status::Ok();
    return out;
  }
  log("deployment checks: ISO 14839-3" +
      std::string(settings.deployment.sample_time ? ", sampled loop" : "") +
      (settings.deployment.perturb_ki > 0 || settings.deployment.perturb_kx > 0
           ? ", bearing-constant box"
           : ""));
  DeploymentSettings deployment = settings.deployment;
  deployment.threads = settings.synthesis.threads;
  if (!RunDeploymentChecks(deployment, rotor, out.full, &table, options.cancel, &nominal)) {
    return stop();
  }
  times.deployment = lap();
  out.status = Status::Ok();
  return out;
}

// Number of plane modes (zero speed, no gyro; ω² < 0 counts: the AMBs' unstable rigid modes)
// below `cutoff` in the plane with more of them, at least 1, at most 2n.
int FirstOrderForCutoff(const model::RotorModel& rotor, double cutoff) {
  const int max_r = rotor.dofs_per_plane;
  int count = std::min(max_r, 8);
  for (;;) {
    int below = 0;
    bool all_below = true;
    for (int plane = 0; plane < 2; ++plane) {
      const Eigen::VectorXd w2 = model::ModalPlane(rotor, plane, count).omega2;
      int k = 0;
      for (int i = 0; i < w2.size(); ++i) {
        if (w2(i) < cutoff * cutoff) ++k;
      }
      below = std::max(below, k);
      all_below = all_below && k == w2.size();
    }
    if (!all_below || count == max_r) return std::max(1, below);
    count = std::min(max_r, 2 * count);
  }
}

// The modal plant's state layout is, per plane, [η_1..η_r, η̇_1..η̇_r] with the planes stacked,
// and the modes of order r are the first r of order r + 1. A solution of order r becomes a start
// of order r' > r: X padded on the new modes with diag(c, c ω_i²) (the energy metric of the
// undamped mode, scaled to the old X), Y padded with zeros, Z kept. The solver uses it only when
// it is strictly feasible (SynthesiseGainScheduled).
LyapunovSolution EmbedModalSolution(const LyapunovSolution& old, int r, int r_new,
                                    const model::LpvPlant& plant_new) {
  const int n_old = 4 * r, n_new = 4 * r_new;
  std::vector<int> map(n_old);
  for (int i = 0; i < n_old; ++i) {
    const int plane = i / (2 * r), j = i % (2 * r);
    map[i] = plane * 2 * r_new + (j < r ? j : j - r + r_new);
  }
  auto pad_x = [&](const Eigen::MatrixXd& X, bool diagonal_fill) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n_new, n_new);
    if (X.size() == 0) return Eigen::MatrixXd();
    for (int a = 0; a < n_old; ++a)
      for (int b = 0; b < n_old; ++b) out(map[a], map[b]) = X(a, b);
    if (!diagonal_fill) return out;
    double c = 0.0;
    for (int a = 0; a < n_old; ++a) {
      const int plane = a / (2 * r), j = a % (2 * r);
      if (j < r) c += X(a, a) / (2.0 * r);
      (void)plane;
    }
    c *= 1e-3;
    for (int plane = 0; plane < 2; ++plane) {
      for (int m = r; m < r_new; ++m) {
        const int pos = plane * 2 * r_new + m, vel = pos + r_new;
        const double w2 = std::max(1.0, std::abs(plant_new.A0(vel, pos)));
        out(pos, pos) = c;
        out(vel, vel) = c * w2;
      }
    }
    return out;
  };
  LyapunovSolution s;
  s.X0 = pad_x(old.X0, true);
  s.XP = pad_x(old.XP, false);
  auto pad_y = [&](const Eigen::MatrixXd& Y) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(Y.rows(), n_new);
    for (int a = 0; a < n_old; ++a) out.col(map[a]) = Y.col(a);
    return out;
  };
  s.Y0 = pad_y(old.Y0);
  s.YP = old.YP.size() ? pad_y(old.YP) : Eigen::MatrixXd();
  s.Z = old.Z;
  return s;
}

std::string FormatTrials(const std::vector<OrderTrial>& trials) {
  std::ostringstream out;
  out << "  order search (accepted: the GS loop on the full model is stable with the margin)\n"
      << "    r   γ             full max Re λ (1/s)   stable   seconds   warm\n";
  for (const OrderTrial& t : trials) {
    char line[200];
    std::snprintf(line, sizeof line, "    %-3d %-13.6g %-21.6g %-8s %-9.2f %s", t.modes_per_plane,
                  t.gamma, t.full_max_real, t.full_stable ? "yes" : "no", t.seconds,
                  t.warm_started ? "yes" : "no");
    out << line;
    if (!t.note.empty()) out << "   " << t.note;
    out << "\n";
  }
  return out.str();
}

// reduction.modes_per_plane = "auto" (docs/synthesis.md#automatic-order-selection).
DesignOutcome DesignAutomaticOrder(const model::RotorModel& rotor, const DesignSettings& settings,
                                   const DesignRunOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const double cutoff = settings.reduction.cutoff.value_or(rotor.spec.max_speed);
  const double margin = settings.reduction.stability_margin;
  const int max_r = rotor.dofs_per_plane;
  const int first = FirstOrderForCutoff(rotor, cutoff);
  log("order search: r from " + std::to_string(first) + " (plane modes below " + Fmt("%g", cutoff) +
      " rad/s) up to " + std::to_string(max_r) + ", margin " + Fmt("%g", margin) + " s⁻¹");
  std::vector<OrderTrial> trials;
  LyapunovSolution warm;
  int warm_order = 0;
  DesignOutcome last;
  for (int r = first; r <= max_r; ++r) {
    DesignSettings s = settings;
    s.reduction.automatic_order = false;
    s.reduction.modes_per_plane = r;
    DesignRunOptions o = options;
    o.warm_start = nullptr;
    LyapunovSolution start;
    if (warm_order > 0 && settings.reduction.method == model::ReductionMethod::kModal) {
      start =
          EmbedModalSolution(warm, warm_order, r, model::ReduceRotor(rotor, s.reduction.method, r));
      o.warm_start = &start;
    } else if (r == first) {
      o.warm_start = options.warm_start;  // the caller's, used only if the size fits
    }
    const auto begin = std::chrono::steady_clock::now();
    DesignOutcome d = DesignAtOrder(rotor, s, o);
    OrderTrial t;
    t.modes_per_plane = r;
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    t.warm_started = d.synthesis.note.find("warm-started") != std::string::npos;
    if (d.cancelled()) {
      d.order_selection = trials;
      return d;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    t.gamma = d.ok() ? d.table.gamma : nan;
    t.full_max_real = d.ok() && d.verification.full_checked ? d.verification.full_max_real : nan;
    t.full_stable = d.ok() && d.verification.full_checked && t.full_max_real <= -margin;
    if (!d.ok()) {
      t.note = d.status.message();
    } else if (!t.full_stable) {
      t.note = "full-model GS loop max Re λ " + Fmt("%.4g", t.full_max_real) + " > −" +
               Fmt("%g", margin) + " s⁻¹";
    }
    trials.push_back(t);
    log("order search: r = " + std::to_string(r) + ": γ " + Fmt("%.6g", t.gamma) +
        ", full-model max Re λ " + Fmt("%.4g", t.full_max_real) + " s⁻¹ → " +
        (t.full_stable ? "accepted" : "rejected") + " (" + Fmt("%.2f", t.seconds) + " s" +
        (t.warm_started ? ", warm-started" : "") + ")");
    if (t.full_stable) {
      d.order_selection = trials;
      d.table.order_selection = trials;
      return d;
    }
    if (d.synthesis.ok() && settings.reduction.method == model::ReductionMethod::kModal) {
      warm = d.synthesis.solution;
      warm_order = r;
    }
    last = std::move(d);
  }
  DesignOutcome out = std::move(last);
  out.order_selection = trials;
  out.status =
      Status::Failure(StatusCode::kNoStabilisingSolution,
                      "no order r in [" + std::to_string(first) + ", " + std::to_string(max_r) +
                          "] gives a gain-scheduled loop stable on the full model with margin " +
                          Fmt("%g", margin) + " s⁻¹\n" + FormatTrials(trials));
  return out;
}

}  // namespace

DesignOutcome DesignController(const model::RotorModel& rotor, const DesignSettings& settings,
                               const DesignRunOptions& options) {
  const std::vector<FieldError> errors = settings.Check();
  if (!errors.empty()) throw std::invalid_argument(errors.front().ToString());
  if (settings.reduction.automatic_order) return DesignAutomaticOrder(rotor, settings, options);
  return DesignAtOrder(rotor, settings, options);
}

std::string FormatStageSeconds(const StageSeconds& t) {
  std::ostringstream out;
  out << "  time " << Fmt("%.3f", t.total()) << " s: reduction " << Fmt("%.3f", t.reduction)
      << ", solve " << Fmt("%.3f", t.solve) << ", lower bound " << Fmt("%.3f", t.lower_bound)
      << ", observers " << Fmt("%.3f", t.observers) << ", LQ " << Fmt("%.3f", t.lq);
  if (t.nominal_loops > 0.0) out << ", nominal loops " << Fmt("%.3f", t.nominal_loops);
  out << ", verification " << Fmt("%.3f", t.verification);
  if (t.deployment > 0.0) out << ", deployment checks " << Fmt("%.3f", t.deployment);
  out << "\n";
  return out.str();
}

std::string FormatOrderSelection(const std::vector<OrderTrial>& trials) {
  return FormatTrials(trials);
}

}  // namespace gyrosyn::synthesis
