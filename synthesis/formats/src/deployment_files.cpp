// gains.json members iso14839 / sampled / perturbation, the discrete part of gains.h and
// iso14839.png (see deployment_files.h).
#include "gyrosyn/formats/deployment_files.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/synthesis/deployment.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {
namespace {

using nlohmann::json;

json Finite(double x) { return std::isfinite(x) ? json(x) : json(); }

std::string Fmt(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string CArray(const Eigen::MatrixXd& m) {
  std::ostringstream s;
  s << "{";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s << (i == 0 ? "" : ",\n   ") << "{";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s << (j == 0 ? "" : ", ") << Fmt(m(i, j));
    s << "}";
  }
  return s.str() + "}";
}

std::string CArrayList(const std::vector<Eigen::MatrixXd>& ms) {
  std::string s = "{\n";
  for (size_t k = 0; k < ms.size(); ++k)
    s += "  " + CArray(ms[k]) + (k + 1 < ms.size() ? ",\n" : "\n");
  return s + "}";
}

}  // namespace

json IsoMarginToJson(const IsoMargin& m, int inputs, bool per_speed) {
  json j = {{"checked", m.checked}};
  if (!m.checked) return j;
  j["peak"] = Finite(m.peak);
  j["peak_db"] = Finite(20.0 * std::log10(m.peak));
  j["zone"] = ToString(m.zone);
  j["worst_speed"] = m.worst_speed;
  j["worst_axis"] = AxisName(m.worst_axis, inputs);
  j["worst_axis_index"] = m.worst_axis;
  j["worst_frequency"] = m.worst_frequency;
  if (per_speed) {
    json rows = json::array();
    for (const IsoSpeedMargin& s : m.per_speed) {
      rows.push_back({{"p", s.p},
                      {"peak", Finite(s.peak)},
                      {"axis", AxisName(s.axis, inputs)},
                      {"frequency", s.frequency}});
    }
    j["per_speed"] = rows;
  }
  return j;
}

json SampledCheckToJson(const SampledCheck& c, int inputs) {
  return {{"checked", c.checked},
          {"sample_time", c.sample_time},
          {"stable", c.stable},
          {"max_abs_eig", c.max_abs_eig},
          {"unstable_speeds", c.unstable_speeds},
          {"iso14839", IsoMarginToJson(c.iso, inputs)}};
}

json PerturbationToJson(const PerturbationSummary& b, int inputs) {
  json j = {{"checked", b.checked}};
  if (!b.checked) return j;
  j["ki"] = b.ki;
  j["kx"] = b.kx;
  json corners = json::array();
  for (const PerturbationCorner& c : b.corners) {
    corners.push_back({{"name", c.Name()},
                       {"ki_scale", c.ki_scale},
                       {"kx_scale", c.kx_scale},
                       {"gs",
                        {{"stable", c.gs_stable},
                         {"max_real", c.gs_max_real},
                         {"iso14839", IsoMarginToJson(c.gs_iso, inputs, false)}}},
                       {"lq",
                        {{"stable", c.lq_stable},
                         {"max_real", c.lq_max_real},
                         {"iso14839", IsoMarginToJson(c.lq_iso, inputs, false)}}}});
  }
  j["corners"] = corners;
  j["worst_gs"] = b.corners[b.worst_gs].Name();
  j["worst_lq"] = b.corners[b.worst_lq].Name();
  return j;
}

json MaxSampleTimeToJson(const MaxSampleTime& r, int inputs) {
  return {{"found", r.found},
          {"sample_time", r.sample_time},
          {"failing", r.failing},
          {"max_zone", ToString(r.max_zone)},
          {"evaluations", r.evaluations},
          {"message", r.message},
          {"at_limit", SampledCheckToJson(r.at_limit, inputs)}};
}

void AddDeploymentJson(const GainTable& t, json* gains) {
  const int nu = t.inputs();
  if (t.iso_gs.checked) {
    json iso = IsoMarginToJson(t.iso_gs, nu);
    iso["zone_limits"] = {kIsoZoneLimits[0], kIsoZoneLimits[1], kIsoZoneLimits[2]};
    iso["lq"] = IsoMarginToJson(t.iso_lq, nu);
    (*gains)["iso14839"] = iso;
  }
  if (!t.sampled.empty()) {
    const SampledDesign& s = t.sampled;
    json schedule = json::array();
    for (size_t k = 0; k < s.gs.speeds.size(); ++k) {
      schedule.push_back({{"p", s.gs.speeds[k]},
                          {"Phi", MatrixToJson(s.gs.Phi[k])},
                          {"Gamma", MatrixToJson(s.gs.Gamma[k])},
                          {"Ld", MatrixToJson(s.gs.Ld[k])},
                          {"K", MatrixToJson(s.gs.K[k])}});
    }
    json sampled = {{"sample_time", s.gs.sample_time},
                    {"delay_samples", 1},
                    {"C", MatrixToJson(s.gs.C)},
                    {"schedule", schedule},
                    {"check", SampledCheckToJson(s.gs_check, nu)}};
    if (!s.lq.empty()) {
      sampled["lq"] = {{"p", s.lq.speeds.front()},
                       {"Phi", MatrixToJson(s.lq.Phi.front())},
                       {"Gamma", MatrixToJson(s.lq.Gamma.front())},
                       {"Ld", MatrixToJson(s.lq.Ld.front())},
                       {"K", MatrixToJson(s.lq.K.front())},
                       {"check", SampledCheckToJson(s.lq_check, nu)}};
    }
    (*gains)["sampled"] = sampled;
  }
  if (t.perturbation.checked) (*gains)["perturbation"] = PerturbationToJson(t.perturbation, nu);
  if (t.iso_gs.checked) {
    const VerificationModelReport& vm = t.verification_model;
    json model = {{"kind", vm.reduced ? "modal" : "full"},
                  {"states", vm.states},
                  {"full_states", vm.full_states}};
    if (vm.reduced) {
      model["modes_per_plane"] = vm.modes_per_plane;
      model["gs_max_real_error"] = vm.gs_max_real_error;
      model["lq_max_real_error"] = vm.lq_max_real_error;
      model["gs_peak_error"] = vm.gs_peak_error;
      model["lq_peak_error"] = vm.lq_peak_error;
      model["peak_speeds"] = vm.peak_speeds;
      model["full_poles"] = vm.full_poles;
      model["exact_pole_speeds"] = vm.exact_pole_speeds;
      model["dense_speeds"] = vm.dense_speeds;
    }
    (*gains)["verification_model"] = model;
  }
}

namespace {

// verification_model.{kind, modes_per_plane, states, full_states, full_poles}: the model the
// checks ran on and where check 3 used the full model (the errors are recomputed by verify, not
// read).
void ReadVerificationModel(const json& j, const std::string& source, GainTable* t) {
  if (!j.contains("verification_model")) return;
  const json& vm = j["verification_model"];
  auto integer = [&](const char* key, int low) {
    if (!vm.is_object() || !vm.contains(key) || !vm[key].is_number_integer() ||
        vm[key].get<long long>() < low || vm[key].get<long long>() > 100000000) {
      throw std::invalid_argument(source + ": key 'verification_model." + key +
                                  "': must be an integer ≥ " + std::to_string(low));
    }
    return vm[key].get<int>();
  };
  const std::string kind = vm.is_object() && vm.contains("kind") && vm["kind"].is_string()
                               ? vm["kind"].get<std::string>()
                               : "";
  if (kind != "full" && kind != "modal") {
    throw std::invalid_argument(source +
                                ": key 'verification_model.kind': must be \"full\" or \"modal\"");
  }
  VerificationModelReport& m = t->verification_model;
  m = VerificationModelReport{};
  m.reduced = kind == "modal";
  m.states = integer("states", 1);
  m.full_states = integer("full_states", 1);
  if (m.reduced) m.modes_per_plane = integer("modes_per_plane", 1);
  // Written since check 3 may sample the full model (absent in older files: every speed).
  if (m.reduced && vm.contains("full_poles")) {
    try {
      if (!vm["full_poles"].is_string()) throw std::invalid_argument("not a string");
      m.full_poles = ToString(ParseFullPoles(vm["full_poles"].get<std::string>()));
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument(source +
                                  ": key 'verification_model.full_poles': must be \"grid\" or "
                                  "\"all\"");
    }
  }
}

}  // namespace

void ReadDeploymentJson(const json& j, const std::string& source, GainTable* t) {
  ReadVerificationModel(j, source, t);
  if (!j.contains("sampled")) return;
  const json& s = j["sampled"];
  if (!s.is_object() || !s.contains("sample_time") || !s["sample_time"].is_number()) {
    throw std::invalid_argument(source + ": key 'sampled.sample_time': must be a number");
  }
  const double ts = s["sample_time"].get<double>();
  if (!(ts > 0.0 && ts <= 0.1)) {
    throw std::invalid_argument(
        source + ": key 'sampled.sample_time': must be in (0, 0.1] s, got " + Fmt(ts));
  }
  t->sampled = DiscretiseGainTable(*t, ts);
}

std::string DiscreteControllerCText(const GainTable& t) {
  if (t.sampled.empty()) return "";
  const SampledDesign& s = t.sampled;
  const int npts = static_cast<int>(s.gs.speeds.size());
  std::ostringstream h;
  h << "/* Sampled-data controllers (docs/synthesis.md), sample time GYROSYN_TS, one-sample\n"
       " * computation delay. State = [xh (N); u (NU)]; per sample k, with y_k just read:\n"
       " *   u_out = state.u                      (apply during [t_k, t_k+1))\n"
       " *   xh+   = Phi(p) xh + Gamma(p) u + Ld(p) (y_k - C xh)\n"
       " *   u+    = Kd(p) xh+\n"
       " * Phi, Gamma, Ld, Kd interpolated linearly in p (exact ZOH at the table speeds, clamped\n"
       " * outside). Start from state = 0. */\n"
    << "#define GYROSYN_TS " << Fmt(s.gs.sample_time) << " /* s */\n"
    << "#define GYROSYN_DNPTS " << npts << "\n"
    << "#define GYROSYN_STATE (GYROSYN_N + GYROSYN_NU)\n\n"
    << "static const double gyrosyn_d_speeds[GYROSYN_DNPTS] = {";
  for (int k = 0; k < npts; ++k) h << (k ? ", " : "") << Fmt(s.gs.speeds[k]);
  h << "};\n\n"
    << "static const double gyrosyn_Phi[GYROSYN_DNPTS][GYROSYN_N][GYROSYN_N] = "
    << CArrayList(s.gs.Phi) << ";\n\n"
    << "static const double gyrosyn_Gamma[GYROSYN_DNPTS][GYROSYN_N][GYROSYN_NU] = "
    << CArrayList(s.gs.Gamma) << ";\n\n"
    << "static const double gyrosyn_Ld[GYROSYN_DNPTS][GYROSYN_N][GYROSYN_NY] = "
    << CArrayList(s.gs.Ld) << ";\n\n"
    << "static const double gyrosyn_Kd[GYROSYN_DNPTS][GYROSYN_NU][GYROSYN_N] = "
    << CArrayList(s.gs.K) << ";\n\n";
  const bool lq = !s.lq.empty();
  if (lq) {
    h << "#define GYROSYN_LQ_P " << Fmt(s.lq.speeds.front()) << " /* rad/s */\n"
      << "static const double gyrosyn_lq_Phi[GYROSYN_N][GYROSYN_N] = " << CArray(s.lq.Phi[0])
      << ";\n\n"
      << "static const double gyrosyn_lq_Gamma[GYROSYN_N][GYROSYN_NU] = " << CArray(s.lq.Gamma[0])
      << ";\n\n"
      << "static const double gyrosyn_lq_Ld[GYROSYN_N][GYROSYN_NY] = " << CArray(s.lq.Ld[0])
      << ";\n\n"
      << "static const double gyrosyn_lq_Kd[GYROSYN_NU][GYROSYN_N] = " << CArray(s.lq.K[0])
      << ";\n\n";
  }
  h << R"(/* One sample of the discrete controller with the given matrices. */
static inline void gyrosyn_step_with(double state[GYROSYN_STATE], const double y[GYROSYN_NY],
                                     const double Phi[GYROSYN_N][GYROSYN_N],
                                     const double Gamma[GYROSYN_N][GYROSYN_NU],
                                     const double Ld[GYROSYN_N][GYROSYN_NY],
                                     const double Kd[GYROSYN_NU][GYROSYN_N],
                                     double u[GYROSYN_NU]) {
  double e[GYROSYN_NY], next[GYROSYN_N];
  const double* xh = state;
  const double* uk = state + GYROSYN_N;
  int i, j;
  for (i = 0; i < GYROSYN_NU; ++i) u[i] = uk[i];
  for (i = 0; i < GYROSYN_NY; ++i) {
    e[i] = y[i];
    for (j = 0; j < GYROSYN_N; ++j) e[i] -= gyrosyn_C[i][j] * xh[j];
  }
  for (i = 0; i < GYROSYN_N; ++i) {
    double a = 0.0;
    for (j = 0; j < GYROSYN_N; ++j) a += Phi[i][j] * xh[j];
    for (j = 0; j < GYROSYN_NU; ++j) a += Gamma[i][j] * uk[j];
    for (j = 0; j < GYROSYN_NY; ++j) a += Ld[i][j] * e[j];
    next[i] = a;
  }
  for (i = 0; i < GYROSYN_N; ++i) state[i] = next[i];
  for (i = 0; i < GYROSYN_NU; ++i) {
    double a = 0.0;
    for (j = 0; j < GYROSYN_N; ++j) a += Kd[i][j] * next[j];
    state[GYROSYN_N + i] = a;
  }
}

/* Gain-scheduled controller: one sample at rotor speed p (rad/s). */
static inline void gyrosyn_step(double state[GYROSYN_STATE], const double y[GYROSYN_NY],
                                double p, double u[GYROSYN_NU]) {
  static double Phi[GYROSYN_N][GYROSYN_N], Gamma[GYROSYN_N][GYROSYN_NU];
  static double Ld[GYROSYN_N][GYROSYN_NY], Kd[GYROSYN_NU][GYROSYN_N];
  int k = 0, i, j;
  double t = 0.0;
  if (GYROSYN_DNPTS > 1) {
    if (p <= gyrosyn_d_speeds[0]) {
      t = 0.0;
    } else if (p >= gyrosyn_d_speeds[GYROSYN_DNPTS - 1]) {
      k = GYROSYN_DNPTS - 2;
      t = 1.0;
    } else {
      while (k < GYROSYN_DNPTS - 2 && p >= gyrosyn_d_speeds[k + 1]) ++k;
      t = (p - gyrosyn_d_speeds[k]) / (gyrosyn_d_speeds[k + 1] - gyrosyn_d_speeds[k]);
    }
  }
#define GYROSYN_BLEND(M, a, b) \
  (GYROSYN_DNPTS > 1 ? (1.0 - t) * M[k][a][b] + t * M[k + 1 < GYROSYN_DNPTS ? k + 1 : k][a][b] \
                     : M[0][a][b])
  for (i = 0; i < GYROSYN_N; ++i) {
    for (j = 0; j < GYROSYN_N; ++j) Phi[i][j] = GYROSYN_BLEND(gyrosyn_Phi, i, j);
    for (j = 0; j < GYROSYN_NU; ++j) Gamma[i][j] = GYROSYN_BLEND(gyrosyn_Gamma, i, j);
    for (j = 0; j < GYROSYN_NY; ++j) Ld[i][j] = GYROSYN_BLEND(gyrosyn_Ld, i, j);
  }
  for (i = 0; i < GYROSYN_NU; ++i)
    for (j = 0; j < GYROSYN_N; ++j) Kd[i][j] = GYROSYN_BLEND(gyrosyn_Kd, i, j);
#undef GYROSYN_BLEND
  gyrosyn_step_with(state, y, (const double(*)[GYROSYN_N])Phi,
                    (const double(*)[GYROSYN_NU])Gamma, (const double(*)[GYROSYN_NY])Ld,
                    (const double(*)[GYROSYN_N])Kd, u);
}
)";
  if (lq) {
    h << R"(
/* Conventional LQ controller (LTI, designed at GYROSYN_LQ_P): one sample. */
static inline void gyrosyn_lq_step(double state[GYROSYN_STATE], const double y[GYROSYN_NY],
                                   double u[GYROSYN_NU]) {
  gyrosyn_step_with(state, y, gyrosyn_lq_Phi, gyrosyn_lq_Gamma, gyrosyn_lq_Ld, gyrosyn_lq_Kd, u);
}
)";
  }
  return h.str();
}

bool PlotIsoMargins(const GainTable& t, const model::LpvPlant& full, const std::string& png,
                    std::string* error) {
  if (!t.iso_gs.checked || t.iso_gs.per_speed.empty()) {
    if (error) *error = "no ISO 14839-3 margins to plot";
    return false;
  }
  const int nu = t.inputs();
  std::ostringstream s;
  s.precision(10);
  auto value = [](const IsoMargin& m, size_t k) {
    if (!m.checked || k >= m.per_speed.size() || !std::isfinite(m.per_speed[k].peak)) {
      return std::string("NaN");
    }
    std::ostringstream v;
    v.precision(10);
    v << m.per_speed[k].peak;
    return v.str();
  };
  const bool sampled = !t.sampled.empty() && t.sampled.gs_check.checked;
  s << "$peaks << EOD\n";
  for (size_t k = 0; k < t.iso_gs.per_speed.size(); ++k) {
    s << t.iso_gs.per_speed[k].p << " " << value(t.iso_gs, k) << " " << value(t.iso_lq, k) << " "
      << (sampled ? value(t.sampled.gs_check.iso, k) : std::string("NaN")) << "\n";
  }
  s << "EOD\n";
  // |S| of the worst axis at the GS worst speed, GS and LQ, on a log grid + the peak.
  const double p = t.iso_gs.worst_speed;
  const int axis = t.iso_gs.worst_axis;
  const double w_peak = t.iso_gs.worst_frequency > 0 ? t.iso_gs.worst_frequency : 100.0;
  std::vector<double> omegas;
  const double lo = std::max(1e-1, w_peak * 1e-3), hi = w_peak * 1e3;
  for (int k = 0; k <= 1200; ++k) omegas.push_back(lo * std::pow(hi / lo, k / 1200.0));
  omegas.push_back(w_peak);
  std::sort(omegas.begin(), omegas.end());
  const Eigen::MatrixXd K = t.GainAt(p);
  const SensitivityLoop gs = ObserverSensitivityLoop(
      ObserverClosedLoop(full, p, t.plant, p, K, t.ObserverGainAt(p)), full.B, K);
  const std::vector<double> sg = SensitivityMagnitude(gs, axis, omegas);
  std::vector<double> sl(omegas.size(), std::nan(""));
  if (t.lq.K.size() != 0) {
    const SensitivityLoop lq = ObserverSensitivityLoop(
        ObserverClosedLoop(full, p, t.plant, t.lq.p, t.lq.K, t.lq.L), full.B, t.lq.K);
    sl = SensitivityMagnitude(lq, axis, omegas);
  }
  s << "$freq << EOD\n";
  for (size_t k = 0; k < omegas.size(); ++k) s << omegas[k] << " " << sg[k] << " " << sl[k] << "\n";
  s << "EOD\n"
    << "set multiplot layout 2,1\nset grid\nset key outside right\n"
    << "set title 'ISO 14839-3: peak sensitivity over the AMB axes (zones A < 3 < B < 4 < C < 5 < "
       "D)'\n"
    << "set xlabel 'rotor speed p (rad/s)'\nset ylabel 'max |S|'\nset yrange [0:*]\n"
    << "plot 3 with lines dt 3 lc rgb '#2ca02c' title 'A/B', "
    << "4 with lines dt 3 lc rgb '#ff7f0e' title 'B/C', "
    << "5 with lines dt 3 lc rgb '#d62728' title 'C/D', "
    << "$peaks using 1:2 with lines lw 1.5 lc rgb '#1f77b4' title 'GS', "
    << "$peaks using 1:3 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'LQ'"
    << (sampled ? ", $peaks using 1:4 with lines lw 1.5 lc rgb '#9467bd' title 'GS sampled'" : "")
    << "\n"
    << "set title sprintf('|S| of axis " << AxisName(axis, nu) << " at p = %.1f rad/s (GS worst)', "
    << p << ")\n"
    << "set logscale x\nset xlabel 'frequency ω (rad/s)'\nset ylabel '|S|'\n"
    << "plot 3 with lines dt 3 lc rgb '#2ca02c' title 'A/B', "
    << "4 with lines dt 3 lc rgb '#ff7f0e' title 'B/C', "
    << "5 with lines dt 3 lc rgb '#d62728' title 'C/D', "
    << "$freq using 1:2 with lines lw 1.5 lc rgb '#1f77b4' title 'GS', "
    << "$freq using 1:3 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'LQ'\n"
    << "unset multiplot\n";
  return RenderGnuplotPng(png, s.str(), error, 1000, 750);
}

}  // namespace gyrosyn::synthesis
