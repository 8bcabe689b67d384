// `gyrosyn model [--rotor F] [--json] [--campbell F.csv] [--speeds N] [--at-speed P]…
//                [--modes N] [--mode-shapes F.png] [--critical-orders 1,2]
//                [--critical-speed-map F.png]` (docs/cli.md, docs/rotors.md): assemble the rotor
// (with or without magnetic bearings), print a summary or the JSON contract (free–free modes,
// AMB linearisation, open-loop poles, modes at speed with whirl, critical speeds), optionally
// write the Campbell diagram, the mode shapes and the undamped critical-speed map.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "gyrosyn/formats/model_plots.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/campbell.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"
#include "gyrosyn/sweep/sweep.h"

namespace gyrosyn::cli {
namespace {

// Dense eigenvalues of the 8n-state full model are skipped above this size.
constexpr int kMaxPoleStates = 4000;
// Upper bounds of the counts the command line sets.
constexpr int kMaxSpeeds = 100001;
constexpr int kMaxListedModes = 10000;

// The poles by LAPACK DGEEV with balancing (model::Eigenvalues), as every check computes them:
// unbalanced, the QR algorithm on a fine mesh's full model (entries spanning decades) put the
// top flexible modes in the right half-plane (Re +7300 s⁻¹ at 891 krad/s on a 157-node rotor
// whose true poles there have Re ≈ −2700).
std::vector<std::complex<double>> SortedPoles(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd eig = model::Eigenvalues(A);
  std::vector<std::complex<double>> poles(eig.data(), eig.data() + eig.size());
  std::sort(poles.begin(), poles.end(), [](auto a, auto b) {
    if (a.real() != b.real()) return a.real() > b.real();
    return a.imag() > b.imag();
  });
  return poles;
}

std::string PngPathFor(const std::string& csv) {
  const size_t slash = csv.find_last_of('/');
  const size_t dot = csv.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    return csv.substr(0, dot) + ".png";
  }
  return csv + ".png";
}

std::string Num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

nlohmann::json ModeJson(const model::RotorMode& m) {
  return {{"frequency", m.frequency},
          {"damped_frequency", m.damped_frequency},
          {"damping_ratio", m.damping_ratio},
          {"whirl", model::ToString(m.whirl)},
          {"whirl_hv", m.orbit.whirl_hv},
          {"whirl_node", m.orbit.node + 1},
          {"oscillatory", m.oscillatory},
          {"eigenvalue", {m.eigenvalue.real(), m.eigenvalue.imag()}}};
}

class ModelCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--rotor", rotor_path_,
                   "Rotor TOML file (default: compiled-in MBC500 stand-in)");
    sub.add_flag("--json", json_, "Print the model summary as JSON on stdout");
    sub.add_option(
        "--campbell", campbell_path_,
        "Write the Campbell diagram of the full model to this CSV (and a PNG beside it)");
    sub.add_option("--speeds", speeds_,
                   "Number of speeds in [0, p_max] for --campbell and the critical-speed search")
        ->capture_default_str();
    sub.add_option("--max-frequency", max_frequency_,
                   "Campbell: keep modes up to this frequency, rad/s (0 = all)")
        ->capture_default_str();
    sub.add_option("--at-speed", at_speed_,
                   "Speed (rad/s) at which to list the modes; repeatable (default: 0 and p_max). "
                   "The first one is used for --mode-shapes");
    sub.add_option("--modes", modes_, "Modes listed per speed (lowest |lambda|)")
        ->capture_default_str();
    sub.add_option(
        "--mode-shapes", shapes_path_,
        "Plot the lowest modes' shapes at the first --at-speed to this PNG (CSV beside)");
    sub.add_option("--shape-modes", shape_modes_, "Modes drawn by --mode-shapes")
        ->capture_default_str();
    sub.add_option("--critical-orders", critical_orders_,
                   "Excitation orders k of the critical speeds (omega = k p), e.g. 1,2")
        ->capture_default_str();
    sub.add_option("--critical-speed-map", map_path_,
                   "Plot the undamped critical-speed map (critical speeds vs isotropic support "
                   "stiffness, log-log) to this PNG (CSV beside)");
    sub.add_option("--map-range", map_range_,
                   "Stiffness range of the map KMIN,KMAX in N/m (default: automatic)");
  }

  int Run() override {
    // Counts are bounded so that a typo cannot start hours of work (every speed is a dense or
    // sparse eigenproblem of the full model).
    if (speeds_ < 2 || speeds_ > kMaxSpeeds) {
      Usage("--speeds", "must be an integer in [2, " + std::to_string(kMaxSpeeds) + "], got " +
                            std::to_string(speeds_));
    }
    if (!(max_frequency_ >= 0.0) || !std::isfinite(max_frequency_)) {
      Usage("--max-frequency", "must be a finite number >= 0, got " + Num(max_frequency_));
    }
    if (modes_ < 1 || modes_ > kMaxListedModes) {
      Usage("--modes", "must be an integer in [1, " + std::to_string(kMaxListedModes) + "], got " +
                           std::to_string(modes_));
    }
    if (shape_modes_ < 1 || shape_modes_ > 8) {
      Usage("--shape-modes", "must be an integer in 1..8, got " + std::to_string(shape_modes_));
    }
    const std::vector<int> orders =
        synthesis::ParseIntList(critical_orders_, "command line: --critical-orders");
    for (int k : orders) {
      if (k < 1 || k > 10) {
        Usage("--critical-orders", "orders must be integers in 1..10, got " + std::to_string(k));
      }
    }
    model::CriticalSpeedMapOptions map_options;
    if (!map_range_.empty()) ParseMapRange(&map_options);

    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(rotor_path_);
    for (double p : at_speed_) {
      if (!std::isfinite(p) || p < 0.0) {
        Usage("--at-speed", "must be a finite speed >= 0 rad/s, got " + Num(p));
      }
    }
    std::vector<double> speeds = at_speed_;
    if (speeds.empty()) speeds = {0.0, spec.max_speed};
    const model::RotorModel rotor = model::AssembleRotor(spec);
    const bool small = 8 * rotor.nodes <= kMaxPoleStates;
    if (!small && !campbell_path_.empty()) {
      Usage("--campbell", "the full model has " + std::to_string(8 * rotor.nodes) +
                              " states; Campbell diagrams need at most " +
                              std::to_string(kMaxPoleStates));
    }

    nlohmann::json out;
    out["name"] = spec.name;
    out["source"] = spec.source;
    out["nodes"] = rotor.nodes;
    out["states"] = 8 * rotor.nodes;
    out["mass"] = rotor.total_mass;
    out["free_free"]["horizontal"] = synthesis::VectorToJson(rotor.free_free);
    out["free_free"]["vertical"] = synthesis::VectorToJson(rotor.free_free);
    out["magnetic_bearings"] = rotor.has_magnetic_bearings();
    if (rotor.has_magnetic_bearings()) {
      out["bearings"] = {{"ki", rotor.bearings.ki},
                         {"kx_h", rotor.bearings.kx_h},
                         {"kx_v", rotor.bearings.kx_v},
                         {"steady_current_v", rotor.bearings.steady_current_v},
                         {"bias_current", spec.bias_current},
                         {"elements", spec.bearing_elements}};
    }
    out["sensors"] = spec.sensor_elements.empty() ? spec.bearing_elements : spec.sensor_elements;
    out["disks"] = nlohmann::json::array();
    for (const model::DiskSpec& d : spec.disks) {
      out["disks"].push_back({{"node", d.node},
                              {"mass", d.mass},
                              {"polar_inertia", d.polar_inertia},
                              {"diametral_inertia", d.diametral_inertia}});
    }
    out["supports"] = nlohmann::json::array();
    for (const model::SupportSpec& s : spec.supports) {
      out["supports"].push_back({{"node", s.node},
                                 {"k_h", s.k_h},
                                 {"k_v", s.k_v},
                                 {"c_h", s.c_h},
                                 {"c_v", s.c_v},
                                 {"k_hv", s.k_hv},
                                 {"k_vh", s.k_vh},
                                 {"c_hv", s.c_hv},
                                 {"c_vh", s.c_vh}});
    }
    out["damping"]["modal_ratio"] = spec.modal_damping;
    out["damping"]["damped_modes"] = rotor.damping_coeffs.size();
    out["pmax"] = spec.max_speed;

    out["open_loop_poles"] = nlohmann::json::array();
    std::vector<std::vector<std::complex<double>>> poles;
    if (small) {
      const model::LpvPlant full = model::FullModel(rotor);
      for (double p : {0.0, spec.max_speed}) {
        poles.push_back(SortedPoles(full.A(p)));
        nlohmann::json list = nlohmann::json::array();
        for (auto s : poles.back()) list.push_back({s.real(), s.imag()});
        out["open_loop_poles"].push_back({{"p", p}, {"poles", list}});
      }
    } else {
      out["open_loop_poles_skipped"] = "full model too large for dense eigenvalues";
    }

    // Modes at the requested speeds (whirl by the orbit at the node of largest amplitude).
    model::ModesAtSpeedOptions mode_options;
    mode_options.count = std::max(modes_, shape_modes_);
    std::vector<std::vector<model::RotorMode>> modes_at;
    out["modes_at_speed"] = nlohmann::json::array();
    for (double p : speeds) {
      modes_at.push_back(model::ModesAtSpeed(rotor, p, mode_options));
      nlohmann::json list = nlohmann::json::array();
      for (int i = 0; i < std::min<int>(modes_, modes_at.back().size()); ++i) {
        list.push_back(ModeJson(modes_at.back()[i]));
      }
      out["modes_at_speed"].push_back({{"p", p}, {"modes", list}});
    }

    model::CriticalSpeedOptions critical_options;
    critical_options.orders = orders;
    critical_options.speeds = speeds_;
    const std::vector<model::CriticalSpeed> critical =
        model::ComputeCriticalSpeeds(rotor, critical_options);
    out["critical_speeds"] = nlohmann::json::array();
    for (const model::CriticalSpeed& c : critical) {
      out["critical_speeds"].push_back({{"order", c.order},
                                        {"speed", c.speed},
                                        {"frequency", c.frequency},
                                        {"damping_ratio", c.damping_ratio},
                                        {"whirl", model::ToString(c.whirl)},
                                        {"whirl_hv", c.whirl_hv}});
    }
    out["critical_speed_search"] = {
        {"max_speed", spec.max_speed}, {"orders", orders}, {"speeds", speeds_}};

    // Everything that can refuse the input (the map needs two spring nodes) is computed before
    // the first file is written.
    model::CriticalSpeedMap map;
    if (!map_path_.empty()) map = model::ComputeCriticalSpeedMap(rotor, map_options);
    if (!campbell_path_.empty()) WriteCampbell(rotor, critical, orders, &out);
    if (!shapes_path_.empty()) {
      std::vector<model::RotorMode> shown = modes_at.front();
      if (static_cast<int>(shown.size()) > shape_modes_) shown.resize(shape_modes_);
      WriteModeShapes(rotor, shown, speeds.front(), &out);
    }
    if (!map_path_.empty()) WriteCriticalSpeedMap(rotor, map, map_options.count, &out);

    if (json_) {
      std::cout << out.dump(2) << "\n";
    } else {
      PrintSummary(spec, rotor, poles, speeds, modes_at, critical, out);
    }
    return kExitOk;
  }

 private:
  [[noreturn]] static void Usage(const std::string& flag, const std::string& rule) {
    throw std::invalid_argument("command line: " + flag + ": " + rule);
  }

  void ParseMapRange(model::CriticalSpeedMapOptions* options) const {
    const size_t comma = map_range_.find(',');
    double lo = 0.0, hi = 0.0;
    bool ok = comma != std::string::npos;
    if (ok) {
      try {
        size_t used = 0;
        lo = std::stod(map_range_.substr(0, comma), &used);
        ok = used == comma;
        const std::string rest = map_range_.substr(comma + 1);
        hi = std::stod(rest, &used);
        ok = ok && used == rest.size();
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || !std::isfinite(lo) || !std::isfinite(hi) || lo <= 0.0 || hi <= lo) {
      Usage("--map-range",
            "must be KMIN,KMAX with 0 < KMIN < KMAX (N/m), got '" + map_range_ + "'");
    }
    options->k_min = lo;
    options->k_max = hi;
  }

  void WriteCampbell(const model::RotorModel& rotor,
                     const std::vector<model::CriticalSpeed>& critical,
                     const std::vector<int>& orders, nlohmann::json* out) {
    const model::LpvPlant full = model::FullModel(rotor);
    model::CampbellOptions options;
    options.speeds = speeds_;
    options.max_frequency = max_frequency_;
    const model::CampbellDiagram diagram = model::ComputeCampbell(full, options);
    synthesis::WriteCsvAtomic(campbell_path_, model::CampbellCsvHeader(),
                              model::CampbellCsvRows(diagram));
    (*out)["campbell"]["csv"] = campbell_path_;
    (*out)["campbell"]["speeds"] = speeds_;
    const std::string png = PngPathFor(campbell_path_);
    std::string error;
    double top = max_frequency_;
    if (top <= 0.0) {
      for (const auto& modes : diagram.modes)
        for (const auto& m : modes) top = std::max(top, m.frequency);
      top *= 1.05;
    }
    std::vector<model::CampbellMarker> markers;
    for (const model::CriticalSpeed& c : critical) {
      if (c.frequency <= top) markers.push_back({c.speed, c.frequency, c.order});
    }
    if (synthesis::RenderGnuplotPng(
            png, model::CampbellGnuplotScript(campbell_path_, full.pmax, top, markers, orders),
            &error)) {
      (*out)["campbell"]["png"] = png;
    } else {
      std::cerr << "gyrosyn model: warning: Campbell PNG not written: " << error << "\n";
      (*out)["campbell"]["png"] = nullptr;
    }
  }

  void WriteModeShapes(const model::RotorModel& rotor, const std::vector<model::RotorMode>& modes,
                       double speed, nlohmann::json* out) {
    const std::string csv = synthesis::CsvPathBeside(shapes_path_);
    synthesis::WriteCsvAtomic(csv, synthesis::ModeShapeCsvHeader(static_cast<int>(modes.size())),
                              synthesis::ModeShapeCsvRows(rotor, modes));
    nlohmann::json j = {{"p", speed}, {"csv", csv}, {"modes", nlohmann::json::array()}};
    for (const model::RotorMode& m : modes) j["modes"].push_back(ModeJson(m));
    std::string error;
    if (synthesis::RenderGnuplotPng(
            shapes_path_, synthesis::ModeShapeGnuplotScript(csv, rotor, modes, speed), &error)) {
      j["png"] = shapes_path_;
    } else {
      std::cerr << "gyrosyn model: warning: mode-shape PNG not written: " << error << "\n";
      j["png"] = nullptr;
    }
    (*out)["mode_shapes"] = j;
  }

  void WriteCriticalSpeedMap(const model::RotorModel& rotor, const model::CriticalSpeedMap& map,
                             int count, nlohmann::json* out) {
    const std::string csv = synthesis::CsvPathBeside(map_path_);
    synthesis::WriteCsvAtomic(csv, synthesis::CriticalSpeedMapCsvHeader(count),
                              synthesis::CriticalSpeedMapCsvRows(map, count));
    nlohmann::json j = {{"csv", csv},
                        {"nodes", map.nodes},
                        {"stiffness_range", {map.stiffness.front(), map.stiffness.back()}},
                        {"actual_stiffness", map.actual_stiffness},
                        {"count", count}};
    std::string error;
    if (synthesis::RenderGnuplotPng(
            map_path_,
            synthesis::CriticalSpeedMapGnuplotScript(csv, map, count, rotor.spec.max_speed),
            &error)) {
      j["png"] = map_path_;
    } else {
      std::cerr << "gyrosyn model: warning: critical-speed map PNG not written: " << error << "\n";
      j["png"] = nullptr;
    }
    (*out)["critical_speed_map"] = j;
  }

  void PrintSummary(const model::RotorSpec& spec, const model::RotorModel& rotor,
                    const std::vector<std::vector<std::complex<double>>>& poles,
                    const std::vector<double>& speeds,
                    const std::vector<std::vector<model::RotorMode>>& modes_at,
                    const std::vector<model::CriticalSpeed>& critical,
                    const nlohmann::json& out) const {
    std::ostringstream os;
    os.precision(6);
    os << "rotor '" << spec.name << "' from " << spec.source << "\n"
       << "  nodes " << rotor.nodes << " (" << 8 * rotor.nodes << " full-model states), mass "
       << rotor.total_mass << " kg, p_max " << spec.max_speed << " rad/s\n"
       << "  disks " << spec.disks.size() << ", passive supports " << spec.supports.size()
       << (rotor.supports.cross_coupled ? " (cross coupled)" : "") << "\n";
    if (rotor.has_magnetic_bearings()) {
      os << "  AMB: ki " << rotor.bearings.ki << " N/A, kx_h " << rotor.bearings.kx_h
         << " N/m, kx_v " << rotor.bearings.kx_v << " N/m, steady I_v "
         << rotor.bearings.steady_current_v << " A (bias " << spec.bias_current << " A)\n";
    } else {
      os << "  AMB: none (passive rotor: `reduce` and `synth` need magnetic bearings)\n";
    }
    os << "  free-free frequencies [rad/s]:";
    for (int i = 0; i < std::min<int>(rotor.free_free.size(), 12); ++i)
      os << " " << rotor.free_free[i];
    if (rotor.free_free.size() > 12) os << " …";
    os << "\n  modal damping zeta " << spec.modal_damping << " on " << rotor.damping_coeffs.size()
       << " flexible modes\n";
    const double pole_speeds[] = {0.0, spec.max_speed};
    for (size_t k = 0; k < poles.size(); ++k) {
      os << "  open-loop unstable poles at p = " << pole_speeds[k] << ":";
      int count = 0;
      for (auto s : poles[k]) {
        if (s.real() <= 1e-9 * (1.0 + std::abs(s))) continue;
        ++count;
        os << " " << s.real();
        if (std::abs(s.imag()) > 0.0) os << (s.imag() > 0 ? "+" : "") << s.imag() << "j";
      }
      if (count == 0) os << " none";
      os << "\n";
    }
    for (size_t k = 0; k < speeds.size(); ++k) {
      os << "  modes at p = " << speeds[k] << " rad/s (|lambda| rad/s, zeta, whirl):\n";
      for (int i = 0; i < std::min<int>(modes_, modes_at[k].size()); ++i) {
        const model::RotorMode& m = modes_at[k][i];
        os << "    " << i + 1 << ": " << m.frequency << "  zeta " << m.damping_ratio << "  "
           << (m.oscillatory ? model::ToString(m.whirl) : std::string("real")) << "\n";
      }
    }
    os << "  critical speeds up to p_max [rad/s]:";
    if (critical.empty()) os << " none";
    for (const model::CriticalSpeed& c : critical) {
      os << " " << c.speed << " (" << c.order << "x, " << model::ToString(c.whirl) << ")";
    }
    os << "\n";
    auto files = [&](const char* key, const char* what, const char* file_key) {
      if (!out.contains(key)) return;
      os << "  " << what << ": " << out[key][file_key].get<std::string>();
      if (!out[key]["png"].is_null()) os << " and " << out[key]["png"].get<std::string>();
      os << "\n";
    };
    files("campbell", "Campbell diagram", "csv");
    files("mode_shapes", "mode shapes", "csv");
    files("critical_speed_map", "critical-speed map", "csv");
    std::cout << os.str();
  }

  std::string rotor_path_;
  bool json_ = false;
  std::string campbell_path_;
  int speeds_ = 51;
  double max_frequency_ = 0.0;
  std::vector<double> at_speed_;
  int modes_ = 12;
  std::string shapes_path_;
  int shape_modes_ = 4;
  std::string critical_orders_ = "1";
  std::string map_path_;
  std::string map_range_;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("model",
                         "Assemble and analyse the rotor: summary/JSON, modes at speed, whirl, "
                         "critical speeds, Campbell diagram, mode shapes, critical-speed map",
                         ModelCommand);

}  // namespace gyrosyn::cli
