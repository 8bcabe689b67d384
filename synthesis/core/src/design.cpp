#include "gyrosyn/synthesis/design.h"

#include <cstdio>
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
  out << verification.Report();
  out << DeploymentReport(table);
  return out.str();
}

std::vector<FieldError> DesignSettings::Check() const {
  std::vector<FieldError> errors;
  if (reduction.modes_per_plane < 1) {
    errors.push_back({"reduction.modes_per_plane",
                      "must be an integer ≥ 1, got " + std::to_string(reduction.modes_per_plane)});
  }
  for (FieldError& e : synthesis.Check()) errors.push_back(std::move(e));
  for (FieldError& e : deployment.Check()) errors.push_back(std::move(e));
  return errors;
}

DesignOutcome DesignController(const model::RotorModel& rotor, const DesignSettings& settings,
                               const DesignRunOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  // Polled between the stages and, through VerificationOptions, once per verification speed.
  auto cancelled = [&] { return options.cancel != nullptr && options.cancel->load(); };
  VerificationOptions vopts;
  vopts.cancel = options.cancel;
  DesignOutcome out;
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
  if (cancelled()) return stop();
  out.plant = model::ReduceRotor(rotor, settings.reduction.method, r);
  if (cancelled()) return stop();
  out.full = model::FullModel(rotor);
  log("rotor " + out.rotor_spec.name + " (" + out.rotor_spec.source + "), " + out.plant.method +
      " r = " + std::to_string(out.plant.modes_per_plane) + " (" +
      std::to_string(out.plant.states()) + " states), grid " + std::to_string(opts.grid_points) +
      ", rate " + Fmt("%g", opts.rate) + " rad/s², " + ToString(opts.lyapunov) + " Lyapunov, γ " +
      ToString(opts.gamma_mode) + ", solver " + opts.solver);

  if (options.on_lmi) options.on_lmi(BuildGainScheduledLmi(out.plant, opts));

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
  out.bound = PointwiseLqrBound(out.plant, opts.weights, bw, result.speeds);
  if (!out.bound.ok()) {
    out.status =
        Status::Failure(out.bound.status.code(), "lower bound: " + out.bound.status.message());
    return out;
  }
  if (cancelled()) return stop();
  const ObserverSchedule observers = DesignObserverSchedule(out.plant, opts.weights, result.speeds);
  if (!observers.ok()) {
    out.status =
        Status::Failure(observers.status.code(), "observer: " + observers.status.message());
    return out;
  }
  if (cancelled()) return stop();
  const ConventionalLq lq = DesignConventionalLq(out.plant, opts.weights);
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

  // --- verification (always) ---
  if (cancelled()) return stop();
  log("verifying on " +
      std::to_string(
          DenseVerificationSpeeds(table.plant.pmax, table.options.grid_points, vopts.density)
              .size()) +
      " speeds");
  out.verification = VerifyGainTable(table, &out.full, vopts);
  if (out.verification.cancelled) return stop();
  table.verification = out.verification.Summary();
  table.verification.certify = out.certify_message;
  table.lq.full_max_real = out.verification.lq_full_max_real;
  table.lq.full_stable = out.verification.lq_full_stable;
  // --- deployment checks: ISO 14839-3, sampled data, bearing constants (always) ---
  log("deployment checks: ISO 14839-3" +
      std::string(settings.deployment.sample_time ? ", sampled loop" : "") +
      (settings.deployment.perturb_ki > 0 || settings.deployment.perturb_kx > 0
           ? ", bearing-constant box"
           : ""));
  if (!RunDeploymentChecks(settings.deployment, rotor, out.full, &table, options.cancel)) {
    return stop();
  }
  out.status = Status::Ok();
  return out;
}

}  // namespace gyrosyn::synthesis
