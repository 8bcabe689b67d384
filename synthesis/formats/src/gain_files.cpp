// gains.{json,mat,csv,h}: the file forms of a GainTable (see gain_files.h).
#include "gyrosyn/formats/gain_files.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "gyrosyn/formats/deployment_files.h"
#include "gyrosyn/formats/json_input.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/formats/plant_files.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/synthesis/lq.h"
#include "json_fields.h"

namespace gyrosyn::synthesis {
namespace {

using nlohmann::json;

using namespace internal;

json Numbers(const std::vector<double>& v) { return json(v); }

std::string Fmt(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// C initialiser for a matrix: {{a, b}, {c, d}}.
std::string CMatrix(const Eigen::MatrixXd& m, const std::string& indent) {
  std::ostringstream s;
  s << "{";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s << (i == 0 ? "" : ",\n" + indent + " ") << "{";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s << (j == 0 ? "" : ", ") << Fmt(m(i, j));
    s << "}";
  }
  s << "}";
  return s.str();
}

std::string CMatrixList(const std::vector<Eigen::MatrixXd>& ms) {
  std::ostringstream s;
  s << "{\n";
  for (size_t k = 0; k < ms.size(); ++k) {
    s << "    " << CMatrix(ms[k], "    ") << (k + 1 < ms.size() ? ",\n" : "\n");
  }
  s << "}";
  return s.str();
}

Eigen::MatrixXd RowMajorRow(const Eigen::MatrixXd& m) {
  Eigen::MatrixXd row(1, m.size());
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) row(0, i * m.cols() + j) = m(i, j);
  }
  return row;
}

}  // namespace

nlohmann::json StageSecondsToJson(const StageSeconds& st) {
  return {{"reduction", st.reduction},
          {"solve", st.solve},
          {"lower_bound", st.lower_bound},
          {"observers", st.observers},
          {"lq", st.lq},
          {"nominal_loops", st.nominal_loops},
          {"verification", st.verification},
          {"deployment", st.deployment},
          {"total", st.total()}};
}

nlohmann::json GainTableToJson(const GainTable& t) {
  json j;
  j["gamma"] = t.gamma;
  j["gamma_lower_bound"] = t.gamma_lower_bound;
  j["gap"] = t.gamma_lower_bound > 0.0 ? RelativeGap(t.gamma, t.gamma_lower_bound) : 0.0;
  j["lyapunov"] = ToString(t.options.lyapunov);
  j["gamma_mode"] = ToString(t.options.gamma_mode);
  j["modes_per_plane"] = t.plant.modes_per_plane;
  j["states"] = t.plant.states();
  j["grid"] = Numbers(t.grid);
  j["rate"] = t.options.rate;
  j["solver"] = {{"name", t.solver.name},
                 {"status", t.solver.status},
                 {"seconds", t.solver.seconds},
                 {"iterations", t.solver.iterations},
                 {"duality_gap", t.solver.duality_gap},
                 {"solves", t.solver.solves},
                 {"total_seconds", t.solver.total_seconds},
                 {"total_iterations", t.solver.total_iterations}};
  j["stage_seconds"] = StageSecondsToJson(t.stage_seconds);
  json schedule = json::array();
  for (size_t k = 0; k < t.speeds.size(); ++k) {
    schedule.push_back(
        {{"p", t.speeds[k]}, {"K", MatrixToJson(t.K[k])}, {"L", MatrixToJson(t.L[k])}});
  }
  j["schedule"] = schedule;
  const VerificationSummary& v = t.verification;
  j["verification"] = {{"lmi_min_eig", v.lmi_min_eig},
                       {"reduced_max_real", v.reduced_max_real},
                       {"full_max_real", v.full_max_real},
                       {"full_stable", v.full_stable},
                       {"lmi_ok", v.lmi_ok},
                       {"reduced_stable", v.reduced_stable},
                       {"full_checked", v.full_checked},
                       {"dense_points", v.dense_points},
                       {"lmi_violation_speeds", Numbers(v.lmi_violation_speeds)},
                       {"full_unstable_speeds", Numbers(v.full_unstable_speeds)},
                       {"certify", v.certify},
                       {"verdict", v.verdict}};
  j["lq"] = {{"p", t.lq.p},
             {"K", MatrixToJson(t.lq.K)},
             {"L", MatrixToJson(t.lq.L)},
             {"full_max_real", t.lq.full_max_real},
             {"full_stable", t.lq.full_stable}};
  // Everything `gyrosyn verify` needs to re-run the checks from this file alone.
  j["plant"] = PlantToJson(t.plant);
  j["weights"] = {{"displacement_ref", t.options.weights.displacement_ref},
                  {"velocity_ref", t.options.weights.velocity_ref},
                  {"current_ref", t.options.weights.current_ref},
                  {"sensor_noise", t.options.weights.sensor_noise}};
  j["synthesis"] = {{"grid_points", t.options.grid_points},
                    {"extra_speeds", Numbers(t.options.extra_speeds)},
                    {"solver", t.options.solver}};
  j["rotor"] = {{"path", t.rotor_path}, {"name", t.rotor_name}};
  j["lyapunov_solution"] = {{"X0", MatrixToJson(t.solution.X0)},
                            {"XP", MatrixToJson(t.solution.XP)},
                            {"Y0", MatrixToJson(t.solution.Y0)},
                            {"YP", MatrixToJson(t.solution.YP)},
                            {"Z", MatrixToJson(t.solution.Z)}};
  if (!t.order_selection.empty()) {
    // A failed design's γ and max Re λ are NaN: written as null.
    auto finite = [](double x) { return std::isfinite(x) ? json(x) : json(); };
    json trials = json::array();
    for (const OrderTrial& o : t.order_selection) {
      trials.push_back({{"modes_per_plane", o.modes_per_plane},
                        {"gamma", finite(o.gamma)},
                        {"full_max_real", finite(o.full_max_real)},
                        {"full_stable", o.full_stable},
                        {"seconds", o.seconds},
                        {"warm_started", o.warm_started},
                        {"note", o.note}});
    }
    j["order_selection"] = std::move(trials);
  }
  AddDeploymentJson(t, &j);
  return j;
}

GainTable GainTableFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw std::invalid_argument(source + ": a gain table must be a JSON object");
  GainTable t;
  t.gamma = Number(j, "gamma", source);
  t.gamma_lower_bound = Number(j, "gamma_lower_bound", source);
  try {
    t.options.lyapunov = ParseLyapunovStructure(String(j, "lyapunov", source));
    t.options.gamma_mode = ParseGammaMode(String(j, "gamma_mode", source));
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind(source, 0) == 0) throw;
    throw std::invalid_argument(source + ": " + what);
  }
  t.options.rate = Number(j, "rate", source);
  t.grid = Numbers(j, "grid", source);

  const json& solver = Member(j, "solver", source);
  t.solver.name = String(solver, "name", source, "solver");
  t.solver.status = String(solver, "status", source, "solver");
  t.solver.seconds = Number(solver, "seconds", source, "solver");
  t.solver.iterations = Integer(solver, "iterations", source, "solver");
  t.solver.duality_gap = Number(solver, "duality_gap", source, "solver");
  // Optional (absent in tables written before they existed): default to the last solve.
  t.solver.solves = solver.contains("solves") ? Integer(solver, "solves", source, "solver") : 1;
  t.solver.total_seconds = solver.contains("total_seconds")
                               ? Number(solver, "total_seconds", source, "solver")
                               : t.solver.seconds;
  t.solver.total_iterations = solver.contains("total_iterations")
                                  ? Integer(solver, "total_iterations", source, "solver")
                                  : t.solver.iterations;

  t.plant = PlantFromJson(Member(j, "plant", source), source, "plant");
  if (Integer(j, "states", source) != t.plant.states()) {
    Fail(source, "states", "does not match plant.A0 (" + Shape(t.plant.A0) + ")");
  }
  if (Integer(j, "modes_per_plane", source) != t.plant.modes_per_plane) {
    Fail(source, "modes_per_plane", "does not match plant.modes_per_plane");
  }

  const json& schedule = Member(j, "schedule", source);
  if (!schedule.is_array()) Fail(source, "schedule", "must be a list of {p, K, L}");
  for (size_t k = 0; k < schedule.size(); ++k) {
    const std::string row = "schedule[" + std::to_string(k) + "]";
    t.speeds.push_back(Number(schedule[k], "p", source, row));
    t.K.push_back(Matrix(schedule[k], "K", source, row));
    t.L.push_back(Matrix(schedule[k], "L", source, row));
  }

  const json& v = Member(j, "verification", source);
  t.verification.lmi_min_eig = Number(v, "lmi_min_eig", source, "verification");
  t.verification.reduced_max_real = Number(v, "reduced_max_real", source, "verification");
  t.verification.full_max_real = Number(v, "full_max_real", source, "verification");
  t.verification.full_stable = Boolean(v, "full_stable", source, "verification");

  const json& lq = Member(j, "lq", source);
  t.lq.p = Number(lq, "p", source, "lq");
  t.lq.K = Matrix(lq, "K", source, "lq");
  t.lq.L = Matrix(lq, "L", source, "lq");
  t.lq.full_max_real = Number(lq, "full_max_real", source, "lq");
  t.lq.full_stable = Boolean(lq, "full_stable", source, "lq");

  const json& w = Member(j, "weights", source);
  t.options.weights.displacement_ref = Number(w, "displacement_ref", source, "weights");
  t.options.weights.velocity_ref = Number(w, "velocity_ref", source, "weights");
  t.options.weights.current_ref = Number(w, "current_ref", source, "weights");
  t.options.weights.sensor_noise = Number(w, "sensor_noise", source, "weights");
  for (double x : {t.options.weights.displacement_ref, t.options.weights.velocity_ref,
                   t.options.weights.current_ref, t.options.weights.sensor_noise}) {
    if (!(x > 0.0)) Fail(source, "weights", "every reference value must be > 0");
  }

  const json& s = Member(j, "synthesis", source);
  t.options.grid_points = Integer(s, "grid_points", source, "synthesis");
  if (t.options.grid_points < 2 || t.options.grid_points > kMaxGridPoints) {
    Fail(source, "synthesis.grid_points",
         "must be in [2, " + std::to_string(kMaxGridPoints) + "], got " +
             std::to_string(t.options.grid_points));
  }
  t.options.extra_speeds = Numbers(s, "extra_speeds", source, "synthesis");
  t.options.solver = String(s, "solver", source, "synthesis");

  const json& rotor = Member(j, "rotor", source);
  t.rotor_path = String(rotor, "path", source, "rotor");
  t.rotor_name = String(rotor, "name", source, "rotor");

  const json& sol = Member(j, "lyapunov_solution", source);
  t.solution.X0 = Matrix(sol, "X0", source, "lyapunov_solution");
  t.solution.XP = Matrix(sol, "XP", source, "lyapunov_solution");
  t.solution.Y0 = Matrix(sol, "Y0", source, "lyapunov_solution");
  t.solution.YP = Matrix(sol, "YP", source, "lyapunov_solution");
  t.solution.Z = Matrix(sol, "Z", source, "lyapunov_solution");
  if (t.solution.X0.size() == 0) Fail(source, "lyapunov_solution.X0", "missing or empty");

  // Optional: present when the order was chosen by the search (modes_per_plane = "auto").
  if (j.contains("order_selection")) {
    const json& trials = j["order_selection"];
    if (!trials.is_array()) Fail(source, "order_selection", "must be an array");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (size_t i = 0; i < trials.size(); ++i) {
      const std::string prefix = "order_selection[" + std::to_string(i) + "]";
      const json& o = trials[i];
      OrderTrial trial;
      trial.modes_per_plane = Integer(o, "modes_per_plane", source, prefix);
      trial.gamma =
          o.contains("gamma") && o["gamma"].is_null() ? nan : Number(o, "gamma", source, prefix);
      trial.full_max_real = o.contains("full_max_real") && o["full_max_real"].is_null()
                                ? nan
                                : Number(o, "full_max_real", source, prefix);
      trial.full_stable = Boolean(o, "full_stable", source, prefix);
      trial.seconds = Number(o, "seconds", source, prefix);
      if (o.contains("warm_started")) {
        trial.warm_started = Boolean(o, "warm_started", source, prefix);
      }
      if (o.contains("note")) trial.note = String(o, "note", source, prefix);
      t.order_selection.push_back(trial);
    }
  }

  t.Validate(source);
  ReadDeploymentJson(j, source, &t);
  return t;
}

GainTable ReadGainTable(const std::string& path) {
  GainTable t = GainTableFromJson(ReadJsonInputFile(path, "gain table"), path);
  // A relative rotor path names a file next to gains.json (as the job service writes it).
  namespace fs = std::filesystem;
  if (!t.rotor_path.empty() && fs::path(t.rotor_path).is_relative()) {
    t.rotor_path = (fs::path(path).parent_path() / t.rotor_path).lexically_normal().string();
  }
  return t;
}

std::string GainTableCHeader(const GainTable& t) {
  const int n = t.states(), nu = t.inputs(), ny = t.outputs();
  const int npts = static_cast<int>(t.speeds.size());
  assert(npts >= 2);
  std::ostringstream h;
  h << "/* gains.h — generated by `gyrosyn synth`. Self-contained C99; no dependencies.\n"
       " *\n"
       " * Gain-scheduled observer-based controller (docs/synthesis.md#verification), plant "
       "coordinates:\n"
       " *   u   = K(p) xh\n"
       " *   xh' = (A0 + p A1) xh + B u + L(p) (y - C xh)\n"
       " * p = rotor speed (rad/s); K, L interpolated linearly in p between table rows and\n"
       " * clamped outside [speeds[0], speeds[NPTS-1]].\n"
       " * gamma = "
    << Fmt(t.gamma) << ", lower bound " << Fmt(t.gamma_lower_bound) << ", lyapunov "
    << ToString(t.options.lyapunov) << ", " << t.plant.method << " r = " << t.plant.modes_per_plane
    << ".\n */\n"
    << "#ifndef GYROSYN_GAINS_H_\n#define GYROSYN_GAINS_H_\n\n"
    << "#define GYROSYN_N " << n << "    /* controller states */\n"
    << "#define GYROSYN_NU " << nu << "   /* inputs (coil currents, A) */\n"
    << "#define GYROSYN_NY " << ny << "   /* sensor outputs (m) */\n"
    << "#define GYROSYN_NPTS " << npts << " /* table rows */\n"
    << "#define GYROSYN_PMAX " << Fmt(t.plant.pmax) << " /* rad/s */\n"
    << "#define GYROSYN_GAMMA " << Fmt(t.gamma) << "\n\n";
  h << "static const double gyrosyn_speeds[GYROSYN_NPTS] = {";
  for (int k = 0; k < npts; ++k) h << (k == 0 ? "" : ", ") << Fmt(t.speeds[k]);
  h << "};\n\n";
  h << "static const double gyrosyn_K[GYROSYN_NPTS][GYROSYN_NU][GYROSYN_N] = " << CMatrixList(t.K)
    << ";\n\n";
  h << "static const double gyrosyn_L[GYROSYN_NPTS][GYROSYN_N][GYROSYN_NY] = " << CMatrixList(t.L)
    << ";\n\n";
  h << "static const double gyrosyn_A0[GYROSYN_N][GYROSYN_N] = " << CMatrix(t.plant.A0, "")
    << ";\n\n";
  h << "static const double gyrosyn_A1[GYROSYN_N][GYROSYN_N] = " << CMatrix(t.plant.A1, "")
    << ";\n\n";
  h << "static const double gyrosyn_B[GYROSYN_N][GYROSYN_NU] = " << CMatrix(t.plant.B, "")
    << ";\n\n";
  h << "static const double gyrosyn_C[GYROSYN_NY][GYROSYN_N] = " << CMatrix(t.plant.C, "")
    << ";\n\n";
  h << R"(/* K(p) and L(p) by linear interpolation; exact at the table speeds. */
static inline void gyrosyn_gain_at(double p, double K[GYROSYN_NU][GYROSYN_N],
                                   double L[GYROSYN_N][GYROSYN_NY]) {
  int k = 0, i, j;
  double t;
  if (p <= gyrosyn_speeds[0]) {
    t = 0.0;
  } else if (p >= gyrosyn_speeds[GYROSYN_NPTS - 1]) {
    k = GYROSYN_NPTS - 2;
    t = 1.0;
  } else {
    while (k < GYROSYN_NPTS - 2 && p > gyrosyn_speeds[k + 1]) ++k;
    t = (p - gyrosyn_speeds[k]) / (gyrosyn_speeds[k + 1] - gyrosyn_speeds[k]);
  }
  for (i = 0; i < GYROSYN_NU; ++i)
    for (j = 0; j < GYROSYN_N; ++j)
      K[i][j] = (1.0 - t) * gyrosyn_K[k][i][j] + t * gyrosyn_K[k + 1][i][j];
  for (i = 0; i < GYROSYN_N; ++i)
    for (j = 0; j < GYROSYN_NY; ++j)
      L[i][j] = (1.0 - t) * gyrosyn_L[k][i][j] + t * gyrosyn_L[k + 1][i][j];
}

/* One controller evaluation at speed p: u = K(p) xh and dxh = xh'. */
static inline void gyrosyn_controller(double p, const double xh[GYROSYN_N],
                                      const double y[GYROSYN_NY], double u[GYROSYN_NU],
                                      double dxh[GYROSYN_N]) {
  double K[GYROSYN_NU][GYROSYN_N], L[GYROSYN_N][GYROSYN_NY], e[GYROSYN_NY];
  int i, j;
  gyrosyn_gain_at(p, K, L);
  for (i = 0; i < GYROSYN_NU; ++i) {
    u[i] = 0.0;
    for (j = 0; j < GYROSYN_N; ++j) u[i] += K[i][j] * xh[j];
  }
  for (i = 0; i < GYROSYN_NY; ++i) {
    e[i] = y[i];
    for (j = 0; j < GYROSYN_N; ++j) e[i] -= gyrosyn_C[i][j] * xh[j];
  }
  for (i = 0; i < GYROSYN_N; ++i) {
    dxh[i] = 0.0;
    for (j = 0; j < GYROSYN_N; ++j) dxh[i] += (gyrosyn_A0[i][j] + p * gyrosyn_A1[i][j]) * xh[j];
    for (j = 0; j < GYROSYN_NU; ++j) dxh[i] += gyrosyn_B[i][j] * u[j];
    for (j = 0; j < GYROSYN_NY; ++j) dxh[i] += L[i][j] * e[j];
  }
}

)";
  h << DiscreteControllerCText(t);
  h << "\n#endif /* GYROSYN_GAINS_H_ */\n";
  return h.str();
}

void WriteGainFiles(const GainTable& t, const std::string& dir) {
  namespace fs = std::filesystem;
  EnsureDirectory(dir);
  const int n = t.states(), nu = t.inputs(), ny = t.outputs();
  const int npts = static_cast<int>(t.speeds.size());

  // Everything is rendered before the first file is written.
  const json j = GainTableToJson(t);
  const std::string header = GainTableCHeader(t);
  std::vector<std::string> csv_header = {"p"};
  for (int r = 0; r < nu; ++r) {
    for (int c = 0; c < n; ++c)
      csv_header.push_back("K_" + std::to_string(r) + "_" + std::to_string(c));
  }
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < ny; ++c)
      csv_header.push_back("L_" + std::to_string(r) + "_" + std::to_string(c));
  }
  std::vector<std::vector<double>> rows;
  std::map<std::string, Eigen::MatrixXd> sampled_mat;
  Eigen::MatrixXd k_all(npts, nu * n), l_all(npts, n * ny), speeds(npts, 1);
  for (int k = 0; k < npts; ++k) {
    k_all.row(k) = RowMajorRow(t.K[k]);
    l_all.row(k) = RowMajorRow(t.L[k]);
    speeds(k, 0) = t.speeds[k];
    std::vector<double> row = {t.speeds[k]};
    for (Eigen::Index c = 0; c < k_all.cols(); ++c) row.push_back(k_all(k, c));
    for (Eigen::Index c = 0; c < l_all.cols(); ++c) row.push_back(l_all(k, c));
    rows.push_back(std::move(row));
  }
  // The discrete tables (synth --sample-time) as further columns / variables.
  const DiscreteController& d = t.sampled.gs;
  if (!t.sampled.empty()) {
    const std::pair<const char*, const std::vector<Eigen::MatrixXd>*> parts[] = {
        {"Phi", &d.Phi}, {"Gamma", &d.Gamma}, {"Ld", &d.Ld}};
    for (const auto& [name, list] : parts) {
      const Eigen::MatrixXd& m0 = list->front();
      for (int r = 0; r < m0.rows(); ++r) {
        for (int c = 0; c < m0.cols(); ++c)
          csv_header.push_back(std::string(name) + "_" + std::to_string(r) + "_" +
                               std::to_string(c));
      }
      Eigen::MatrixXd all(npts, m0.size());
      for (int k = 0; k < npts; ++k) {
        all.row(k) = RowMajorRow((*list)[k]);
        for (Eigen::Index c = 0; c < all.cols(); ++c) rows[k].push_back(all(k, c));
      }
      sampled_mat[std::string("d_") + name] = all;
    }
  }
  std::map<std::string, Eigen::MatrixXd> mat = {
      {"speeds", speeds},
      {"K", k_all},
      {"L", l_all},
      {"A0", t.plant.A0},
      {"A1", t.plant.A1},
      {"B", t.plant.B},
      {"C", t.plant.C},
      {"gamma", Eigen::MatrixXd::Constant(1, 1, t.gamma)},
      {"gamma_lower_bound", Eigen::MatrixXd::Constant(1, 1, t.gamma_lower_bound)},
      {"lq_p", Eigen::MatrixXd::Constant(1, 1, t.lq.p)},
  };
  if (t.plant.Cv.size() != 0) mat["Cv"] = t.plant.Cv;
  if (t.lq.K.size() != 0) mat["lq_K"] = t.lq.K;
  if (t.lq.L.size() != 0) mat["lq_L"] = t.lq.L;
  if (!t.sampled.empty()) {
    for (auto& [name, m] : sampled_mat) mat[name] = m;
    mat["sample_time"] = Eigen::MatrixXd::Constant(1, 1, d.sample_time);
    if (!t.sampled.lq.empty()) {
      mat["lq_d_Phi"] = t.sampled.lq.Phi.front();
      mat["lq_d_Gamma"] = t.sampled.lq.Gamma.front();
      mat["lq_d_Ld"] = t.sampled.lq.Ld.front();
    }
  }

  const fs::path base(dir);
  WriteMatFile((base / "gains.mat").string(), mat);
  WriteCsvAtomic((base / "gains.csv").string(), csv_header, rows);
  WriteFileAtomic((base / "gains.h").string(), header);
  // gains.json last: its presence marks a complete set.
  WriteJsonAtomic((base / "gains.json").string(), j);
}

}  // namespace gyrosyn::synthesis
