// `gyrosyn reduce [--rotor F] [--method modal|balanced|coprime] [--modes-per-plane R]
//                 [--bode-speed P] [--compare-conventional] [--out DIR]`
//                 (docs/model.md#plane-reduction, docs/cli.md#exit-codes-and-errors).
//
// Writes DIR/plant.json and DIR/plant.mat (the reduced LPV plant A(p) = A0 + p·A1, B, C, Cv, Bd,
// state_scale, pmax, ki, modes_per_plane; method in the JSON). With --bode-speed P: DIR/bode.csv,
// DIR/bode.png (left horizontal current → left horizontal sensor, 10..1e4 rad/s, full model vs
// the proposed plant vs the conventional fixed-speed balanced truncation of the same order 4r)
// and DIR/reduction.json with each reduced model's band error max|H − H_r| / max|H| over
// 10–2000 rad/s. --compare-conventional also writes DIR/plant_conventional.{json,mat} (at P, or
// at 628 rad/s, the paper's Fig. 3 speed, when --bode-speed is not given) and the Bode files.
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/formats/plant_files.h"
#include "gyrosyn/model/bode.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::cli {
namespace {

constexpr double kDefaultComparisonSpeed = 628.0;  // rad/s, paper Fig. 3

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

nlohmann::json PolesToJson(const Eigen::VectorXcd& poles) {
  nlohmann::json list = nlohmann::json::array();
  for (int i = 0; i < poles.size(); ++i) list.push_back({poles(i).real(), poles(i).imag()});
  return list;
}

nlohmann::json PlantJson(const model::LpvPlant& plant, const std::string& rotor_source) {
  nlohmann::json j = synthesis::PlantToJson(plant);
  j["rotor"] = rotor_source;
  j["open_loop_poles_p0"] = PolesToJson(model::Eigenvalues(plant.A(0.0)));
  return j;
}

// Phase in degrees, continuous along the grid, starting in (−360, 0].
std::vector<double> UnwrappedPhaseDeg(const std::vector<std::complex<double>>& h) {
  std::vector<double> phase(h.size());
  for (size_t k = 0; k < h.size(); ++k) {
    const double a = std::arg(h[k]) * 180.0 / M_PI;
    if (k == 0) {
      phase[k] = a > 0.0 ? a - 360.0 : a;
    } else {
      double step = a - std::remainder(phase[k - 1], 360.0);
      step = std::remainder(step, 360.0);
      phase[k] = phase[k - 1] + step;
    }
  }
  return phase;
}

std::string BodeGnuplotScript(const std::string& csv, const model::BodeComparison& bode) {
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set multiplot layout 2,1 title 'Left horizontal current -> left horizontal sensor, p = "
     << bode.p << " rad/s'\n"
     << "set logscale x\nset grid\nset xrange [" << bode.omega.front() << ":" << bode.omega.back()
     << "]\n"
     << "set ylabel 'gain [dB re 1 m/A]'\nset key bottom left\nunset xlabel\n";
  const char* styles[] = {"lw 2.5 lc rgb 'black'", "lw 1.5 dt 2 lc rgb 'red'",
                          "lw 1.5 dt 4 lc rgb 'blue'", "lw 1.5 dt 3 lc rgb 'dark-green'"};
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) gp << "set ylabel 'phase [deg]'\nset xlabel 'frequency [rad/s]'\nunset key\n";
    gp << "plot ";
    for (size_t k = 0; k < bode.curves.size(); ++k) {
      const int col = 2 + 2 * static_cast<int>(k) + pass;
      const auto& c = bode.curves[k];
      std::ostringstream title;
      title << c.name << " (" << c.states << " states)";
      gp << (k ? ", " : "") << "'" << csv << "' every ::1 using 1:"
         << (pass == 0 ? "(20*log10($" + std::to_string(col) + "))"
                       : "($" + std::to_string(col) + ")")
         << " with lines " << styles[k % 4] << " title '" << title.str() << "'";
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  return gp.str();
}

class ReduceCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--rotor", rotor_path_,
                   "Rotor TOML file (default: compiled-in MBC500 stand-in)");
    sub.add_option("--method", method_, "Plane reduction: modal | balanced | coprime")
        ->capture_default_str();
    sub.add_option("--modes-per-plane", modes_per_plane_,
                   "r: modes (modal) or half the plane order (balanced/coprime), 1..2n")
        ->capture_default_str();
    bode_option_ = sub.add_option(
        "--bode-speed", bode_speed_,
        "Write bode.csv/.png and reduction.json at this speed (rad/s): full vs proposed vs "
        "conventional");
    sub.add_flag("--compare-conventional", compare_conventional_,
                 "Also write the conventional fixed-speed reduction (order 4r) as "
                 "plant_conventional.{json,mat}, at --bode-speed or 628 rad/s");
    sub.add_option("--out", out_dir_, "Output directory")->capture_default_str();
  }

  int Run() override {
    const model::ReductionMethod method = ParseMethod();
    const bool bode = bode_option_->count() > 0;
    if (bode && (!std::isfinite(bode_speed_) || bode_speed_ < 0.0)) {
      throw std::invalid_argument("--bode-speed " + std::to_string(bode_speed_) +
                                  ": must be a finite speed >= 0 rad/s");
    }
    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(rotor_path_);
    const model::RotorModel rotor = model::AssembleRotor(spec);
    const int dofs = rotor.dofs_per_plane;
    if (modes_per_plane_ < 1 || modes_per_plane_ > dofs) {
      throw std::invalid_argument("--modes-per-plane " + std::to_string(modes_per_plane_) +
                                  ": must be in 1.." + std::to_string(dofs) + " (2n for " +
                                  spec.source + ", n = " + std::to_string(rotor.nodes) + " nodes)");
    }

    const auto t0 = std::chrono::steady_clock::now();
    const model::LpvPlant plant = model::ReduceRotor(rotor, method, modes_per_plane_);
    const double reduce_seconds = SecondsSince(t0);

    // Compute everything before writing anything: a failed run leaves no fresh-looking files.
    const double p_compare = bode ? bode_speed_ : kDefaultComparisonSpeed;
    const bool compare = bode || compare_conventional_;
    model::LpvPlant conventional;
    model::BodeComparison comparison;
    double conventional_seconds = 0.0;
    if (compare) {
      const auto t1 = std::chrono::steady_clock::now();
      conventional = model::ReduceConventional(rotor, p_compare, plant.states());
      conventional_seconds = SecondsSince(t1);
      comparison = model::CompareBode(model::FullModel(rotor), {plant, conventional}, p_compare);
    }

    synthesis::EnsureDirectory(out_dir_);
    synthesis::RemoveStaleTemporaries(out_dir_);
    synthesis::FileSet set;  // the plant files (and the comparison) together or not at all
    const std::string plant_json = JoinPath(out_dir_, "plant.json");
    const std::string plant_mat = JoinPath(out_dir_, "plant.mat");
    synthesis::WriteJsonAtomic(plant_json, PlantJson(plant, spec.source));
    synthesis::WriteMatFile(plant_mat, synthesis::PlantMatVariables(plant));

    std::ostringstream os;
    os.precision(6);
    os << "reduced '" << spec.name << "' (" << 8 * rotor.nodes << " states) with " << plant.method
       << ", r = " << modes_per_plane_ << " -> " << plant.states() << " states in "
       << reduce_seconds << " s\n";
    os << "  open-loop unstable poles at p = 0:";
    const Eigen::VectorXcd poles = model::Eigenvalues(plant.A(0.0));
    for (int i = 0; i < poles.size() && poles(i).real() > 0.0; ++i) os << " " << poles(i).real();
    os << "\n  wrote " << plant_json << ", " << plant_mat << "\n";

    if (compare_conventional_) {
      const std::string cj = JoinPath(out_dir_, "plant_conventional.json");
      const std::string cm = JoinPath(out_dir_, "plant_conventional.mat");
      nlohmann::json j = PlantJson(conventional, spec.source);
      j["speed"] = p_compare;
      synthesis::WriteJsonAtomic(cj, j);
      synthesis::WriteMatFile(cm, synthesis::PlantMatVariables(conventional));
      os << "  wrote " << cj << ", " << cm << " (conventional at p = " << p_compare << " rad/s)\n";
    }
    if (compare) WriteBode(comparison, plant, reduce_seconds, conventional_seconds, &os);
    set.Commit();
    std::cout << os.str();
    return kExitOk;
  }

 private:
  model::ReductionMethod ParseMethod() const {
    try {
      return model::ParseReductionMethod(method_);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--method: ") + e.what());
    }
  }

  void WriteBode(const model::BodeComparison& bode, const model::LpvPlant& plant,
                 double reduce_seconds, double conventional_seconds, std::ostringstream* os) const {
    const std::string csv = JoinPath(out_dir_, "bode.csv");
    const std::string png = JoinPath(out_dir_, "bode.png");
    const std::string summary = JoinPath(out_dir_, "reduction.json");
    std::vector<std::string> header = {"omega_rad_s"};
    for (const auto& c : bode.curves) {
      header.push_back(c.name + "_gain_m_per_A");
      header.push_back(c.name + "_phase_deg");
    }
    std::vector<std::vector<double>> rows(bode.omega.size());
    for (size_t k = 0; k < bode.omega.size(); ++k) rows[k].push_back(bode.omega[k]);
    for (const auto& c : bode.curves) {
      const std::vector<double> phase = UnwrappedPhaseDeg(c.response);
      for (size_t k = 0; k < bode.omega.size(); ++k) {
        rows[k].push_back(std::abs(c.response[k]));
        rows[k].push_back(phase[k]);
      }
    }
    synthesis::WriteCsvAtomic(csv, header, rows);

    const model::BodeOptions defaults;
    nlohmann::json j;
    j["method"] = plant.method;
    j["modes_per_plane"] = plant.modes_per_plane;
    j["states"] = plant.states();
    j["bode_speed"] = bode.p;
    j["channel"] = "left horizontal current u[0] -> left horizontal sensor y[0]";
    j["band_rad_s"] = {defaults.band_min, defaults.band_max};
    j["band_error_definition"] = "max |H - H_r| / max |H| over the band";
    j["band_error"] = nlohmann::json::object();
    for (size_t k = 1; k < bode.curves.size(); ++k)
      j["band_error"][bode.curves[k].name] = bode.curves[k].band_error;
    j["reduced_states"] = nlohmann::json::object();
    for (const auto& c : bode.curves) j["reduced_states"][c.name] = c.states;
    j["seconds"] = {{"reduce", reduce_seconds}, {"conventional", conventional_seconds}};
    j["bode_csv"] = csv;

    std::string error;
    const bool plotted = synthesis::RenderGnuplotPng(png, BodeGnuplotScript(csv, bode), &error);
    j["bode_png"] = plotted ? nlohmann::json(png) : nlohmann::json(nullptr);
    synthesis::WriteJsonAtomic(summary, j);

    *os << "  Bode at p = " << bode.p << " rad/s, band error max|H - H_r| / max|H| over "
        << defaults.band_min << "-" << defaults.band_max << " rad/s:\n";
    for (size_t k = 1; k < bode.curves.size(); ++k) {
      *os << "    " << bode.curves[k].name << " (" << bode.curves[k].states
          << " states): " << bode.curves[k].band_error << "\n";
    }
    *os << "  wrote " << csv << ", " << summary;
    if (plotted) *os << ", " << png;
    *os << "\n";
    if (!plotted) std::cerr << "gyrosyn reduce: warning: Bode PNG not written: " << error << "\n";
  }

  std::string rotor_path_;
  std::string method_ = "modal";
  int modes_per_plane_ = 3;
  double bode_speed_ = 0.0;
  CLI::Option* bode_option_ = nullptr;
  bool compare_conventional_ = false;
  std::string out_dir_ = ".";
};

}  // namespace

GYROSYN_REGISTER_COMMAND("reduce",
                         "Reduce the rotor to an LPV plant (modal | balanced | coprime), Bode "
                         "comparison with the conventional fixed-speed reduction",
                         ReduceCommand);

}  // namespace gyrosyn::cli
