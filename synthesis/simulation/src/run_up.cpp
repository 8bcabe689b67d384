#include "gyrosyn/simulation/run_up.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/verification.h"

extern "C" {
// LAPACK: balance a general matrix (JOB = 'S': diagonal scaling only), A ← D⁻¹ A D.
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t job_len);
}

namespace gyrosyn::synthesis {

namespace {
constexpr std::pair<ControllerChoice, const char*> kControllerNames[] = {
    {ControllerChoice::kGs, "gs"},
    {ControllerChoice::kLq, "lq"},
    {ControllerChoice::kBoth, "both"}};
}  // namespace

std::string ToString(ControllerChoice choice) {
  for (const auto& [value, name] : kControllerNames) {
    if (value == choice) return name;
  }
  return "both";
}

ControllerChoice ParseControllerChoice(const std::string& name) {
  for (const auto& [value, n] : kControllerNames) {
    if (name == n) return value;
  }
  throw std::invalid_argument("controller: unknown value '" + name + "' (expected gs, lq or both)");
}

std::vector<std::string> ControllerChoiceNames() {
  std::vector<std::string> names;
  for (const auto& entry : kControllerNames) names.push_back(entry.second);
  return names;
}
namespace {

constexpr double kTwoPi = 6.283185307179586;

std::string Num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

std::string Shape(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "×" + std::to_string(m.cols());
}

// exp(M) computed on the LAPACK-balanced matrix: exp(M) = D exp(D⁻¹ M D) D⁻¹. Loop matrices of
// the full model mix position rows (entries ~ω²) and velocity rows (~1); balancing keeps the
// Padé approximant accurate.
Eigen::MatrixXd BalancedExp(Eigen::MatrixXd m) {
  const int n = static_cast<int>(m.rows());
  Eigen::VectorXd scale(n);
  int ilo = 0, ihi = 0, info = 0;
  const char job = 'S';
  dgebal_(&job, &n, m.data(), &n, &ilo, &ihi, scale.data(), &info, 1);
  if (info != 0) scale.setOnes();  // m untouched by a failing dgebal: plain exponential
  const Eigen::MatrixXd e = m.exp();
  return scale.asDiagonal() * e * scale.cwiseInverse().asDiagonal();
}

// The loop pieces at one frozen speed: z' = A_ol z + Bu u_applied + Bg g, z = [x; x̂].
struct LoopPieces {
  Eigen::MatrixXd a_open;  // [[A(p), 0], [L C, A_r(p̂) − L C_r]]
  Eigen::MatrixXd b_u;     // [B; B_r]
  Eigen::MatrixXd k;       // K (nu×n_r)
};

LoopPieces BuildLoop(const model::LpvPlant& full, const ObserverController& c, double p) {
  Eigen::MatrixXd K, L;
  double p_obs = 0.0;
  c.At(p, &K, &L, &p_obs);
  const int n = full.states(), nr = c.design.states(), nu = full.inputs();
  LoopPieces out;
  out.a_open = Eigen::MatrixXd::Zero(n + nr, n + nr);
  out.a_open.topLeftCorner(n, n) = full.A(p);
  out.a_open.bottomLeftCorner(nr, n).noalias() = L * full.C;
  out.a_open.bottomRightCorner(nr, nr) = c.design.A(p_obs);
  out.a_open.bottomRightCorner(nr, nr).noalias() -= L * c.design.C;
  out.b_u.resize(n + nr, nu);
  out.b_u.topRows(n) = full.B;
  out.b_u.bottomRows(nr) = c.design.B;
  out.k = K;
  return out;
}

// Exact discretisation over a sub-step h of the loop driven by the unbalance oscillator
// w' = p̄ [[0, 1], [−1, 0]] w, w = [cos φ; −sin φ] (the force turns with the spin, v → h;
// Van Loan): returns Φ and Γ_g with z(h) = Φ z + Γ_g g, g being the force
// U·[[p², −α], [α, p²]] w = [f_h; f_v] at the step start (that matrix commutes with the rotation,
// so the force itself follows the oscillator).
// With `open` the feedback is cut and the currents enter as a held input: z(h) = Φ z + Γ_u u +
// Γ_g g.
struct Discretisation {
  Eigen::MatrixXd phi, gamma_g, gamma_u;
};

Discretisation Discretise(const LoopPieces& loop, const Eigen::MatrixXd& bd, double p_bar, double h,
                          bool open) {
  const int nz = static_cast<int>(loop.a_open.rows());
  const int nu = static_cast<int>(loop.b_u.cols());
  const int nr = static_cast<int>(loop.k.cols());
  const int n = nz - nr;
  const int extra_u = open ? nu : 0;
  const int m = nz + extra_u + 2;
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(m, m);
  big.topLeftCorner(nz, nz) = loop.a_open;
  if (open) {
    big.block(0, nz, nz, nu) = loop.b_u;
  } else {
    big.block(0, n, nz, nr).noalias() += loop.b_u * loop.k;
  }
  big.block(0, nz + extra_u, n, 2) = bd;
  big(m - 2, m - 1) = p_bar;
  big(m - 1, m - 2) = -p_bar;
  const Eigen::MatrixXd e = BalancedExp(big * h);
  Discretisation d;
  d.phi = e.topLeftCorner(nz, nz);
  if (open) d.gamma_u = e.block(0, nz, nz, nu);
  d.gamma_g = e.block(0, nz + extra_u, nz, 2);
  return d;
}

}  // namespace

Unbalance RotorUnbalance(const model::RotorModel& rotor) {
  Unbalance u;
  if (rotor.unbalance_dof >= 0) {
    u.magnitude = rotor.spec.unbalance_magnitude;
    u.phase = rotor.spec.unbalance_phase;
  }
  return u;
}

void ObserverController::At(double p, Eigen::MatrixXd* K_out, Eigen::MatrixXd* L_out,
                            double* p_observer) const {
  assert(!speeds.empty() && speeds.size() == K.size() && speeds.size() == L.size());
  if (speeds.size() == 1) {
    *K_out = K.front();
    *L_out = L.front();
  } else {
    *K_out = InterpolateLinear(speeds, K, p);
    *L_out = InterpolateLinear(speeds, L, p);
  }
  *p_observer = scheduled ? p : fixed_speed;
}

void ObserverController::Validate(const model::LpvPlant& full, const std::string& source) const {
  const std::string who = source + ": controller '" + name + "': ";
  const int nr = design.states(), nu = design.inputs(), ny = design.outputs();
  if (nr <= 0) throw std::invalid_argument(who + "empty design plant");
  if (design.A1.rows() != nr || design.A1.cols() != nr) {
    throw std::invalid_argument(who + "plant.A1 must be " + std::to_string(nr) + "×" +
                                std::to_string(nr) + ", got " + Shape(design.A1));
  }
  if (design.C.cols() != nr || design.B.rows() != nr) {
    throw std::invalid_argument(who + "plant B/C do not match A0 (" + std::to_string(nr) +
                                " states)");
  }
  if (nu != full.inputs()) {
    throw std::invalid_argument(who + "the gain table's plant has " + std::to_string(nu) +
                                " current inputs but the rotor's full model has " +
                                std::to_string(full.inputs()) +
                                " (gains designed for another rotor?)");
  }
  if (ny != full.outputs()) {
    throw std::invalid_argument(who + "the gain table's plant has " + std::to_string(ny) +
                                " sensors but the rotor's full model has " +
                                std::to_string(full.outputs()) +
                                " (gains designed for another rotor?)");
  }
  if (speeds.empty() || speeds.size() != K.size() || speeds.size() != L.size()) {
    throw std::invalid_argument(
        who + "needs one K and one L per schedule speed (" + std::to_string(speeds.size()) +
        " speeds, " + std::to_string(K.size()) + " K, " + std::to_string(L.size()) + " L)");
  }
  for (size_t k = 0; k < speeds.size(); ++k) {
    if (!std::isfinite(speeds[k]) || (k > 0 && !(speeds[k] > speeds[k - 1]))) {
      throw std::invalid_argument(who + "schedule speeds must be finite and strictly ascending");
    }
    if (K[k].rows() != nu || K[k].cols() != nr) {
      throw std::invalid_argument(who + "K at p = " + Num(speeds[k]) + " must be " +
                                  std::to_string(nu) + "×" + std::to_string(nr) + ", got " +
                                  Shape(K[k]));
    }
    if (L[k].rows() != nr || L[k].cols() != ny) {
      throw std::invalid_argument(who + "L at p = " + Num(speeds[k]) + " must be " +
                                  std::to_string(nr) + "×" + std::to_string(ny) + ", got " +
                                  Shape(L[k]));
    }
    if (!K[k].allFinite() || !L[k].allFinite()) {
      throw std::invalid_argument(who + "non-finite gains at p = " + Num(speeds[k]));
    }
  }
  if (full.Bd.rows() != full.states() || full.Bd.cols() != 2) {
    throw std::invalid_argument(source + ": full model: Bd must be " +
                                std::to_string(full.states()) + "×2, got " + Shape(full.Bd));
  }
}

ObserverController GainScheduledController(const GainTable& table) {
  ObserverController c;
  c.name = "gs";
  c.design = table.plant;
  c.speeds = table.speeds;
  c.K = table.K;
  c.L = table.L;
  c.scheduled = true;
  return c;
}

ObserverController ConventionalController(const GainTable& table) {
  if (table.lq.K.size() == 0 || table.lq.L.size() == 0) {
    throw std::invalid_argument("gain table: key 'lq': no conventional LQ controller stored");
  }
  ObserverController c;
  c.name = "lq";
  c.design = table.plant;
  c.speeds = {table.lq.p};
  c.K = {table.lq.K};
  c.L = {table.lq.L};
  c.scheduled = false;
  c.fixed_speed = table.lq.p;
  return c;
}

Eigen::MatrixXd LoopMatrix(const model::LpvPlant& full, const ObserverController& controller,
                           double p) {
  Eigen::MatrixXd K, L;
  double p_obs = 0.0;
  controller.At(p, &K, &L, &p_obs);
  return ObserverClosedLoop(full, p, controller.design, p_obs, K, L);
}

double RunUpOptions::Duration(double pmax) const {
  if (acceleration > 0.0) return (FinalSpeed(pmax) - p0) / acceleration;
  return duration;
}

bool RunUpOptions::IsValid(double pmax, std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const double pend = FinalSpeed(pmax);
  if (!(std::isfinite(p0) && p0 >= 0.0)) return fail("p0: must be finite and ≥ 0, got " + Num(p0));
  if (!(std::isfinite(acceleration) && acceleration >= 0.0)) {
    return fail("acceleration: must be finite and ≥ 0, got " + Num(acceleration));
  }
  if (acceleration > 0.0 && !(std::isfinite(pend) && pend > p0)) {
    return fail("p1: must be > p0 = " + Num(p0) + " for a run-up, got " + Num(pend));
  }
  if (acceleration == 0.0 && !(std::isfinite(duration) && duration > 0.0)) {
    return fail("duration: must be > 0 at constant speed (acceleration = 0), got " + Num(duration));
  }
  if (!(std::isfinite(speed_step) && speed_step > 0.0)) {
    return fail("speed_step: must be > 0, got " + Num(speed_step));
  }
  if (samples_per_revolution < 4) {
    return fail("samples_per_revolution: must be ≥ 4, got " +
                std::to_string(samples_per_revolution));
  }
  if (!(std::isfinite(max_step) && max_step > 0.0)) {
    return fail("max_step: must be > 0, got " + Num(max_step));
  }
  if (!(std::isfinite(current_limit) && current_limit >= 0.0)) {
    return fail("current_limit: must be ≥ 0 (0 = none), got " + Num(current_limit));
  }
  if (!(divergence_bound > 0.0)) {
    return fail("divergence_bound: must be > 0, got " + Num(divergence_bound));
  }
  if (output_samples < 2) {
    return fail("output_samples: must be ≥ 2, got " + std::to_string(output_samples));
  }
  // Sub-steps needed: revolutions × samples plus the max_step floor.
  const double T = Duration(pmax);
  const double revolutions = (p0 * T + 0.5 * acceleration * T * T) / kTwoPi;
  const double steps = revolutions * samples_per_revolution + T / max_step;
  if (!(steps < 2e9)) {
    return fail("the run would need about " + Num(steps) +
                " sub-steps (acceleration too small or duration too long)");
  }
  return true;
}

std::string RunUpResult::BriefReport() const {
  std::ostringstream s;
  s.precision(4);
  s << controller << ": " << message << "; peak |y| " << peak_displacement * 1e6
    << " µm at p = " << peak_speed << " rad/s, peak current " << peak_current << " A";
  if (saturated_steps > 0) s << ", saturated " << saturated_seconds << " s";
  s << " (" << steps << " steps, " << discretisations << " exponentials, " << wall_seconds << " s)";
  return s.str();
}

RunUpResult SimulateRunUp(const model::LpvPlant& full, const Unbalance& unbalance,
                          const ObserverController& controller, const RunUpOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(full.pmax, &error)) throw std::invalid_argument("simulation: " + error);
  controller.Validate(full, "simulation");
  const int n = full.states(), nr = controller.design.states();
  const int nu = full.inputs(), ny = full.outputs();
  const int nz = n + nr;
  if (options.monitor_output < 0 || options.monitor_output >= ny) {
    throw std::invalid_argument("simulation: monitor_output: must be in [0, " + std::to_string(ny) +
                                "), got " + std::to_string(options.monitor_output));
  }
  if (options.initial_state.size() != 0 && options.initial_state.size() != n) {
    throw std::invalid_argument("simulation: initial_state: expected " + std::to_string(n) +
                                " entries, got " + std::to_string(options.initial_state.size()));
  }
  if (options.initial_estimate.size() != 0 && options.initial_estimate.size() != nr) {
    throw std::invalid_argument("simulation: initial_estimate: expected " + std::to_string(nr) +
                                " entries, got " + std::to_string(options.initial_estimate.size()));
  }
  if (!std::isfinite(unbalance.magnitude) || !std::isfinite(unbalance.phase)) {
    throw std::invalid_argument("simulation: unbalance magnitude and phase must be finite");
  }

  const double p0 = options.p0, alpha = options.acceleration;
  const double T = options.Duration(full.pmax);
  const double U = unbalance.magnitude, phi0 = unbalance.phase;
  const double limit = options.current_limit;
  const int mon = options.monitor_output;
  const bool window = options.window_lo < options.window_hi;
  auto speed = [&](double t) { return p0 + alpha * t; };
  auto spin = [&](double t) { return phi0 + p0 * t + 0.5 * alpha * t * t; };

  RunUpResult r;
  r.controller = controller.name;
  r.peak_sensor = Eigen::VectorXd::Zero(ny);

  Eigen::VectorXd z = Eigen::VectorXd::Zero(nz), next(nz);
  if (options.initial_state.size() == n) z.head(n) = options.initial_state;
  if (options.initial_estimate.size() == nr) z.tail(nr) = options.initial_estimate;
  Eigen::VectorXd y(ny), u(nu), g(2), env = Eigen::VectorXd::Zero(ny);

  // Decimated output rows at t_k = k T / (rows − 1).
  const int rows = options.output_samples;
  const double dt_out = T / (rows - 1);
  TimeSeries& ts = r.series;
  ts.t.reserve(rows + 1);
  ts.p.reserve(rows + 1);
  std::vector<Eigen::VectorXd> ys, us, envs;
  ys.reserve(rows + 1);
  us.reserve(rows + 1);
  envs.reserve(rows + 1);
  // The next row index, as a double: it never wraps around, and rows are due within a slack
  // relative to the row spacing (an absolute 1e-12 s made rows of a 1e-47 s run 10^38 apart).
  double next_row = 0.0;
  const double row_slack = 1e-9 * dt_out;

  auto saturate = [&](Eigen::VectorXd* v) {
    bool hit = false;
    if (limit > 0.0) {
      for (int i = 0; i < v->size(); ++i) {
        if (std::abs((*v)(i)) > limit) {
          (*v)(i) = std::copysign(limit, (*v)(i));
          hit = true;
        }
      }
    }
    return hit;
  };
  // Records peaks and (when due) an output row; returns false when the run diverged.
  auto observe = [&](double t, const Eigen::MatrixXd& K, bool force_row) {
    y.noalias() = full.C * z.head(n);
    u.noalias() = K * z.tail(nr);
    saturate(&u);
    const double p = speed(t);
    if (!std::isfinite(z.squaredNorm()) || y.cwiseAbs().maxCoeff() > options.divergence_bound) {
      r.diverged = true;
      r.diverged_time = t;
      r.diverged_speed = p;
      return false;
    }
    for (int i = 0; i < ny; ++i) {
      const double a = std::abs(y(i));
      env(i) = std::max(env(i), a);
      r.peak_sensor(i) = std::max(r.peak_sensor(i), a);
    }
    const double ym = std::abs(y(mon));
    if (ym > r.peak_displacement) {
      r.peak_displacement = ym;
      r.peak_speed = p;
      r.peak_time = t;
    }
    if (window && p >= options.window_lo && p <= options.window_hi &&
        ym > r.window_peak_displacement) {
      r.window_peak_displacement = ym;
      r.window_peak_speed = p;
    }
    const double um = nu > 0 ? u.cwiseAbs().maxCoeff() : 0.0;
    if (um > r.peak_current) {
      r.peak_current = um;
      r.peak_current_speed = p;
    }
    if (force_row || t >= next_row * dt_out - row_slack) {
      ts.t.push_back(t);
      ts.p.push_back(p);
      ys.push_back(y);
      us.push_back(u);
      envs.push_back(env);
      env.setZero();
      next_row = std::max(next_row + 1.0, std::floor((t + row_slack) / dt_out) + 1.0);
    }
    return true;
  };

  // Segments of constant loop matrix: Δt = speed_step / α (the whole run at constant speed).
  const double t_seg = alpha > 0.0 ? options.speed_step / alpha : T;
  const long segments = std::max(1L, static_cast<long>(std::ceil(T / t_seg - 1e-9)));
  double next_progress = 0.0;

  {
    Eigen::MatrixXd K0, L0;
    double pobs = 0.0;
    controller.At(speed(0.0), &K0, &L0, &pobs);
    observe(0.0, K0, true);
  }
  double t = 0.0;
  bool running = !r.diverged;
  for (long s = 0; s < segments && running; ++s) {
    const double ta = s * t_seg;
    const double tb = s + 1 == segments ? T : std::min(T, (s + 1) * t_seg);
    if (!(tb > ta)) break;
    const double p_bar = speed(0.5 * (ta + tb));
    double h_target = options.max_step;
    if (p_bar > 0.0)
      h_target = std::min(h_target, kTwoPi / (options.samples_per_revolution * p_bar));
    const long m = std::max(1L, static_cast<long>(std::ceil((tb - ta) / h_target - 1e-9)));
    const double h = (tb - ta) / m;

    const LoopPieces loop = BuildLoop(full, controller, p_bar);
    const Discretisation closed = Discretise(loop, full.Bd, p_bar, h, false);
    ++r.discretisations;
    Discretisation open;  // computed on the first saturated sub-step of the segment
    bool have_open = false;

    for (long i = 0; i < m; ++i) {
      const double t_start = ta + i * h;
      const double p_mid = speed(t_start + 0.5 * h);
      const double phi = spin(t_start);
      const double c = std::cos(phi), sn = std::sin(phi);
      g(0) = U * (p_mid * p_mid * c + alpha * sn);
      g(1) = -U * (p_mid * p_mid * sn - alpha * c);

      bool saturated = false;
      if (limit > 0.0) {
        u.noalias() = loop.k * z.tail(nr);
        saturated = saturate(&u);
      }
      if (saturated) {
        if (!have_open) {
          open = Discretise(loop, full.Bd, p_bar, h, true);
          have_open = true;
          ++r.discretisations;
        }
        next.noalias() = open.phi * z;
        next.noalias() += open.gamma_u * u;
        next.noalias() += open.gamma_g * g;
        ++r.saturated_steps;
        r.saturated_seconds += h;
        if (r.first_saturation_time < 0.0) r.first_saturation_time = t_start;
      } else {
        next.noalias() = closed.phi * z;
        next.noalias() += closed.gamma_g * g;
      }
      z.swap(next);
      ++r.steps;
      t = i + 1 == m ? tb : ta + (i + 1) * h;
      if (!observe(t, loop.k, s + 1 == segments && i + 1 == m)) {
        running = false;
        break;
      }
      if (options.progress && t >= next_progress * T) {
        options.progress(t / T);
        next_progress = std::floor(100.0 * t / T + 1.0) / 100.0;
      }
    }
  }
  r.final_time = r.diverged ? r.diverged_time : t;

  const int got = static_cast<int>(ts.t.size());
  ts.y.resize(got, ny);
  ts.u.resize(got, nu);
  ts.y_envelope.resize(got, ny);
  for (int k = 0; k < got; ++k) {
    ts.y.row(k) = ys[k].transpose();
    ts.u.row(k) = us[k].transpose();
    ts.y_envelope.row(k) = envs[k].transpose();
  }
  if (options.progress) options.progress(1.0);

  std::ostringstream msg;
  msg.precision(6);
  if (r.diverged) {
    msg << "diverged at t = " << r.diverged_time << " s, p = " << r.diverged_speed << " rad/s";
  } else {
    msg << "completed " << T << " s, p " << p0 << " → " << speed(T) << " rad/s";
  }
  r.message = msg.str();
  r.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return r;
}

}  // namespace gyrosyn::synthesis
