// gyrosyn simulate: run-up simulation of the FULL model with the GS and/or conventional LQ
// controller of a gain table, plus the frozen-speed unbalance response (docs/synthesis.md).
//
// Writes (atomically) to --out DIR:
//   runup.csv              t, p, then per controller c ∈ {gs, lq}: c_y_h1… c_y_v…, c_i_h1… c_i_v…
//                          (instantaneous sensor displacements, m, and applied currents, A) and
//                          c_env_y_h1… (max |y| since the previous row, m). Rows after a
//                          controller's divergence are NaN.
//   runup.png              envelope of the left horizontal sensor vs speed (paper Fig. 4/5), with
//                          the frozen-speed amplitude dashed
//   unbalance_response.csv p, per controller: c_y_h1… (amplitudes, m), c_i_h1… (A), c_max_real
//                          (s⁻¹), c_stable (1/0); amplitudes are NaN where the frozen loop is
//                          unstable (no steady state exists)
//   unbalance_response.png amplitude of the left horizontal sensor and peak current vs speed
//   simulation.json        see the "schema" comment at WriteSummary below
// A diverging run is a result (diverged = true), exit 0 unless --require-stable.
// Bad input (unreadable/corrupt gains file, gains for another rotor, --accel ≤ 0, …) → exit 2.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/simulation/run_up.h"
#include "gyrosyn/simulation/unbalance_response.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string Quote(const std::string& path) {  // gnuplot single-quoted string
  std::string out = "'";
  for (char c : path) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Sensor / current labels: y = [y_h1 … y_hns, y_v1 … y_vns], u likewise.
std::vector<std::string> PlaneLabels(const std::string& prefix, int count) {
  std::vector<std::string> out;
  const int per_plane = count / 2;
  for (int i = 0; i < count; ++i) {
    if (count % 2 != 0) {
      out.push_back(prefix + std::to_string(i + 1));
    } else {
      out.push_back(prefix + (i < per_plane ? "h" : "v") +
                    std::to_string(i < per_plane ? i + 1 : i - per_plane + 1));
    }
  }
  return out;
}

// Contiguous stretches of `speeds` (from an ascending grid) as [lo, hi] pairs.
json Ranges(const std::vector<double>& grid, const std::vector<double>& speeds) {
  json out = json::array();
  size_t j = 0;
  for (size_t i = 0; i < grid.size() && j < speeds.size();) {
    if (grid[i] != speeds[j]) {
      ++i;
      continue;
    }
    const double lo = grid[i];
    double hi = lo;
    while (i < grid.size() && j < speeds.size() && grid[i] == speeds[j]) {
      hi = grid[i];
      ++i;
      ++j;
    }
    out.push_back({lo, hi});
  }
  return out;
}

double FirstFlexibleFrequency(const model::RotorModel& rotor) {
  if (rotor.free_free.size() == 0) return 0.0;
  const double wmax = rotor.free_free.maxCoeff();
  for (int i = 0; i < rotor.free_free.size(); ++i) {
    if (rotor.free_free(i) >= 1e-3 * wmax) return rotor.free_free(i);
  }
  return 0.0;
}

class SimulateCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--gains", gains_, "Gain table DIR/gains.json written by `gyrosyn synth`")
        ->required();
    sub.add_option("--rotor", rotor_,
                   "Rotor TOML of the simulated full model (default: the one named in the file)");
    sub.add_option("--controller", controller_, "gs|lq|both")
        ->check(CLI::IsMember({"gs", "lq", "both"}))
        ->capture_default_str();
    accel_opt_ = sub.add_option("--accel", accel_,
                                "Run-up acceleration α, rad/s² (> 0; default: the rotor's, 26.1)");
    sub.add_option("--out", out_, "Output folder")->capture_default_str();
    sub.add_option("--current-limit", current_limit_, "Current limit |i| ≤ I, A (0 = none)")
        ->capture_default_str();
    sub.add_option("--p0", p0_, "Start speed, rad/s")->capture_default_str();
    p1_opt_ = sub.add_option("--p1", p1_, "Final speed, rad/s (default: the rotor's pmax)");
    sub.add_option("--samples", samples_, "Rows of the run-up time series")->capture_default_str();
    sub.add_option("--speed-step", speed_step_, "Speed change per re-discretisation, rad/s")
        ->capture_default_str();
    sub.add_option("--samples-per-rev", samples_per_rev_, "Integrator sub-steps per revolution")
        ->capture_default_str();
    sub.add_option("--response-points", response_points_,
                   "Speeds of the frozen-speed unbalance response")
        ->capture_default_str();
    sub.add_flag("--json", json_, "Print simulation.json to stdout");
    sub.add_flag("--require-stable", require_stable_,
                 "Exit 1 (after writing) when a run diverged or a frozen loop is unstable");
  }

  int Run() override {
    const auto wall_start = std::chrono::steady_clock::now();
    // --- input (std::invalid_argument → exit 2) ---
    const GainTable table = ReadGainTable(gains_);
    const std::string rotor_path = rotor_.empty() ? table.rotor_path : rotor_;
    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(rotor_path);
    const model::RotorModel rotor = model::AssembleRotor(spec);
    const model::LpvPlant full = model::FullModel(rotor);
    const std::string rotor_label = rotor_path.empty() ? spec.source : rotor_path;
    if (table.inputs() != full.inputs() || table.outputs() != full.outputs()) {
      throw std::invalid_argument(
          gains_ + ": gain table does not match rotor " + rotor_label + ": its plant has " +
          std::to_string(table.inputs()) + " current inputs and " +
          std::to_string(table.outputs()) + " sensors, the rotor's full model " +
          std::to_string(full.inputs()) + " and " + std::to_string(full.outputs()) +
          " (rule: gains must be designed for the simulated rotor)");
    }
    if (!table.rotor_name.empty() && table.rotor_name != spec.name) {
      std::cerr << "gyrosyn simulate: warning: gains were designed for rotor '" << table.rotor_name
                << "', simulating rotor '" << spec.name << "'\n";
    }
    if (std::abs(table.plant.ki - full.ki) > 1e-9 * std::max(1.0, full.ki)) {
      std::cerr << "gyrosyn simulate: warning: the gains' plant has ki = " << table.plant.ki
                << " N/A, the rotor " << full.ki << " N/A\n";
    }
    const double accel = accel_opt_->count() ? accel_ : spec.run_up_acceleration;
    if (!(std::isfinite(accel) && accel > 0.0)) {
      throw std::invalid_argument("--accel: run-up acceleration must be > 0 rad/s², got " +
                                  Fmt("%g", accel));
    }
    if (!(std::isfinite(current_limit_) && current_limit_ >= 0.0)) {
      throw std::invalid_argument("--current-limit: must be ≥ 0 A (0 = none), got " +
                                  Fmt("%g", current_limit_));
    }
    const double p1 = p1_opt_->count() ? p1_ : full.pmax;
    if (!(std::isfinite(p0_) && p0_ >= 0.0)) {
      throw std::invalid_argument("--p0: must be ≥ 0 rad/s, got " + Fmt("%g", p0_));
    }
    if (!(std::isfinite(p1) && p1 > p0_)) {
      throw std::invalid_argument("--p1: must be > --p0 = " + Fmt("%g", p0_) + " rad/s, got " +
                                  Fmt("%g", p1));
    }
    // Counts are bounded so that a typo cannot exhaust memory or start hours of work.
    constexpr int kMaxSamples = 10000000, kMaxResponsePoints = 100001, kMaxSamplesPerRev = 100000;
    auto check_count = [](const char* flag, long value, long lo, long hi) {
      if (value < lo || value > hi) {
        throw std::invalid_argument(std::string(flag) + ": must be an integer in [" +
                                    std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                                    std::to_string(value));
      }
    };
    check_count("--samples", samples_, 2, kMaxSamples);
    check_count("--response-points", response_points_, 2, kMaxResponsePoints);
    check_count("--samples-per-rev", samples_per_rev_, 4, kMaxSamplesPerRev);

    RunUpOptions opts;
    opts.p0 = p0_;
    opts.p1 = p1;
    opts.acceleration = accel;
    opts.current_limit = current_limit_;
    opts.output_samples = samples_;
    opts.speed_step = speed_step_;
    opts.samples_per_revolution = samples_per_rev_;
    const double critical = FirstFlexibleFrequency(rotor);
    if (critical > 0.0) {
      opts.window_lo = std::max(p0_, 0.8 * critical);
      opts.window_hi = std::min(p1, 1.2 * critical);
    }
    std::string why;
    if (!opts.IsValid(full.pmax, &why)) throw std::invalid_argument(why);

    std::vector<ObserverController> controllers;
    if (controller_ != "lq") controllers.push_back(GainScheduledController(table));
    if (controller_ != "gs") controllers.push_back(ConventionalController(table));
    for (const auto& c : controllers) c.Validate(full, gains_);
    const Unbalance unbalance = RotorUnbalance(rotor);
    if (unbalance.magnitude == 0.0) {
      std::cerr << "gyrosyn simulate: warning: rotor " << rotor_label
                << " has no unbalance: the response is identically zero\n";
    }

    std::cout << "gyrosyn simulate: rotor " << spec.name << ", gains " << gains_ << " ("
              << table.plant.method << ", " << table.states() << " states), p " << p0_ << " → "
              << p1 << " rad/s at " << accel << " rad/s²"
              << (current_limit_ > 0.0 ? ", current limit " + Fmt("%g", current_limit_) + " A"
                                       : std::string())
              << "\n";

    // --- computation ---
    const bool tty = isatty(STDERR_FILENO) == 1;
    const std::vector<double> grid = UniformSpeeds(p0_, p1, response_points_);
    std::vector<RunUpResult> runs;
    std::vector<UnbalanceResponse> responses;
    for (const auto& c : controllers) {
      RunUpOptions o = opts;
      if (tty) {
        o.progress = [&, name = c.name](double f) {
          const int width = 40, filled = static_cast<int>(f * width + 0.5);
          std::fprintf(stderr, "\r  %-3s [%s%s] %3.0f %%  p = %6.0f rad/s", name.c_str(),
                       std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(),
                       100.0 * f, p0_ + f * (p1 - p0_));
          if (f >= 1.0) std::fprintf(stderr, "\n");
          std::fflush(stderr);
        };
      }
      runs.push_back(SimulateRunUp(full, unbalance, c, o));
      responses.push_back(FrozenUnbalanceResponse(full, unbalance, c, grid));
      const RunUpResult& r = runs.back();
      const UnbalanceResponse& fr = responses.back();
      std::cout << "  " << r.BriefReport() << "\n";
      if (opts.window_lo < opts.window_hi) {
        std::cout << "      near the first critical speed " << Fmt("%.1f", critical) << " rad/s: ";
        if (r.diverged && r.diverged_speed < opts.window_lo) {
          std::cout << "not reached (diverged before)\n";
        } else {
          std::cout << "peak " << Fmt("%.4g", r.window_peak_displacement * 1e6)
                    << " µm at p = " << Fmt("%.1f", r.window_peak_speed) << " rad/s\n";
        }
      }
      std::cout << "      frozen-speed response: ";
      if (fr.unstable_speeds.size() == grid.size()) {
        std::cout << "no steady state; ";
      } else {
        std::cout << "peak " << Fmt("%.4g", fr.peak_displacement * 1e6)
                  << " µm at p = " << Fmt("%.1f", fr.peak_speed) << " rad/s; ";
      }
      std::cout << (fr.all_stable ? "loop stable at every speed"
                                  : "WARNING: frozen loop UNSTABLE at " +
                                        std::to_string(fr.unstable_speeds.size()) + " of " +
                                        std::to_string(grid.size()) + " speeds")
                << "\n";
      if (r.diverged) {
        std::cout << "      WARNING: " << c.name << " run " << r.message << "\n";
      }
    }

    // --- output ---
    EnsureDirectory(out_);
    RemoveStaleTemporaries(out_);
    FileSet set;  // the CSVs, plots and simulation.json appear together or not at all
    namespace fs = std::filesystem;
    const fs::path dir = fs::absolute(out_);
    const std::string runup_csv = (dir / "runup.csv").string();
    const std::string response_csv = (dir / "unbalance_response.csv").string();
    const int ny = full.outputs(), nu = full.inputs();
    const auto ylab = PlaneLabels("y_", ny), ilab = PlaneLabels("i_", nu);
    WriteRunUpCsv(runup_csv, runs, ylab, ilab);
    WriteResponseCsv(response_csv, grid, responses, ylab, ilab);

    std::vector<std::string> plot_warnings;
    // Forward synchronous critical speeds of the rotor in the run-up's range (ω_forward(p) = p,
    // model::ComputeCriticalSpeeds; the uncontrolled rotor), marked on the run-up plot.
    std::vector<double> criticals;
    try {
      model::CriticalSpeedOptions co;
      co.max_speed = p1;
      for (const model::CriticalSpeed& c : model::ComputeCriticalSpeeds(rotor, co)) {
        if (c.speed >= opts.p0 && c.speed <= p1) criticals.push_back(c.speed);
      }
    } catch (const std::exception& e) {
      plot_warnings.push_back(std::string("critical speeds: ") + e.what());
    }
    {
      PlotBatch plots;  // the two gnuplots render side by side (their CSVs are written)
      PlotRunUp((dir / "runup.png").string(), runup_csv, response_csv, runs, criticals, ny, nu,
                &plot_warnings);
      PlotResponse((dir / "unbalance_response.png").string(), response_csv, responses, ny, nu,
                   &plot_warnings);
      for (const auto& [png, error] : plots.Finish()) {
        plot_warnings.push_back(fs::path(png).filename().string() + ": " + error);
      }
    }
    for (const auto& w : plot_warnings) std::cerr << "gyrosyn simulate: warning: " << w << "\n";

    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    json summary = Summary(table, spec, rotor_label, unbalance, opts, critical, grid, runs,
                           responses, wall, plot_warnings);
    summary["critical_speeds"] = criticals;
    WriteJsonAtomic((dir / "simulation.json").string(), summary);
    set.Commit();
    if (json_) std::cout << summary.dump(2) << "\n";
    std::cout << "  wrote " << out_ << "/{runup.csv, runup.png, unbalance_response.csv, "
              << "unbalance_response.png, simulation.json} (" << Fmt("%.2f", wall) << " s)\n";

    if (require_stable_) {
      for (size_t k = 0; k < runs.size(); ++k) {
        if (runs[k].diverged || !responses[k].all_stable) {
          std::cerr << "gyrosyn simulate: failed: " << runs[k].controller
                    << (runs[k].diverged ? " run diverged" : " frozen loop unstable")
                    << " (--require-stable)\n";
          return kExitFailed;
        }
      }
    }
    return kExitOk;
  }

 private:
  static void WriteRunUpCsv(const std::string& path, const std::vector<RunUpResult>& runs,
                            const std::vector<std::string>& ylab,
                            const std::vector<std::string>& ilab) {
    std::vector<std::string> header = {"t", "p"};
    for (const auto& r : runs) {
      for (const auto& l : ylab) header.push_back(r.controller + "_" + l);
      for (const auto& l : ilab) header.push_back(r.controller + "_" + l);
      for (const auto& l : ylab) header.push_back(r.controller + "_env_" + l);
    }
    // Identical options give identical sample grids; the longest run supplies t and p.
    size_t longest = 0;
    for (size_t k = 0; k < runs.size(); ++k) {
      if (runs[k].series.rows() > runs[longest].series.rows()) longest = k;
    }
    const TimeSeries& base = runs[longest].series;
    std::vector<std::vector<double>> rows(base.rows());
    for (int i = 0; i < base.rows(); ++i) {
      auto& row = rows[i];
      row = {base.t[i], base.p[i]};
      for (const auto& r : runs) {
        const TimeSeries& s = r.series;
        const bool have = i < s.rows();
        for (int j = 0; j < s.y.cols(); ++j) row.push_back(have ? s.y(i, j) : kNaN);
        for (int j = 0; j < s.u.cols(); ++j) row.push_back(have ? s.u(i, j) : kNaN);
        for (int j = 0; j < s.y.cols(); ++j) row.push_back(have ? s.y_envelope(i, j) : kNaN);
      }
    }
    WriteCsvAtomic(path, header, rows);
  }

  static void WriteResponseCsv(const std::string& path, const std::vector<double>& grid,
                               const std::vector<UnbalanceResponse>& responses,
                               const std::vector<std::string>& ylab,
                               const std::vector<std::string>& ilab) {
    std::vector<std::string> header = {"p"};
    for (const auto& fr : responses) {
      for (const auto& l : ylab) header.push_back(fr.controller + "_" + l);
      for (const auto& l : ilab) header.push_back(fr.controller + "_" + l);
      header.push_back(fr.controller + "_max_real");
      header.push_back(fr.controller + "_stable");
    }
    std::vector<std::vector<double>> rows(grid.size());
    for (size_t i = 0; i < grid.size(); ++i) {
      rows[i] = {grid[i]};
      for (const auto& fr : responses) {
        const UnbalanceResponsePoint& pt = fr.points[i];
        for (int j = 0; j < pt.y_amplitude.size(); ++j) {
          rows[i].push_back(pt.stable ? pt.y_amplitude(j) : kNaN);
        }
        for (int j = 0; j < pt.u_amplitude.size(); ++j) {
          rows[i].push_back(pt.stable ? pt.u_amplitude(j) : kNaN);
        }
        rows[i].push_back(pt.max_real);
        rows[i].push_back(pt.stable ? 1.0 : 0.0);
      }
    }
    WriteCsvAtomic(path, header, rows);
  }

  static void PlotRunUp(const std::string& png, const std::string& runup_csv,
                        const std::string& response_csv, const std::vector<RunUpResult>& runs,
                        const std::vector<double>& criticals, int ny, int nu,
                        std::vector<std::string>* warnings) {
    std::ostringstream s;
    s << "set datafile separator ','\n"
      << "set title 'Run-up: left horizontal sensor (envelope), frozen-speed amplitude dashed'\n"
      << "set xlabel 'rotor speed p (rad/s)'\nset ylabel '|y_{h1}| (µm)'\n"
      << "set grid\nset key top left\n";
    for (double c : criticals) {  // vertical line from the bottom to the top of the graph
      s << "set arrow from " << Fmt("%.6g", c) << ", graph 0 to " << Fmt("%.6g", c)
        << ", graph 1 nohead dt 3 lc rgb '#555555'\n"
        << "set label 'critical " << Fmt("%.0f", c) << " rad/s' at " << Fmt("%.6g", c)
        << ", graph 0.97 right offset -0.5,0 tc rgb '#555555'\n";
    }
    // A diverged run would flatten the others: the y range then stops at 1.5 × the largest peak
    // of the runs that completed, and the diverged run is labelled where it diverged.
    double completed_peak = 0.0;
    for (const RunUpResult& r : runs) {
      if (!r.diverged) completed_peak = std::max(completed_peak, 1e6 * r.peak_displacement);
    }
    const bool clip =
        completed_peak > 0.0 &&
        std::any_of(runs.begin(), runs.end(), [](const RunUpResult& r) { return r.diverged; });
    if (clip) s << "set yrange [0:" << Fmt("%.6g", 1.5 * completed_peak) << "]\n";
    const char* label_colours[] = {"#1f77b4", "#d62728"};
    for (size_t k = 0; k < runs.size(); ++k) {
      const RunUpResult& r = runs[k];
      const std::string name = r.controller == "gs" ? "GS" : "LQ";
      const std::string colour = label_colours[k % 2];
      if (r.diverged) {
        s << "set label '" << name << " diverged at p = " << Fmt("%.3g", r.diverged_speed)
          << " rad/s' at " << Fmt("%.6g", r.diverged_speed) << ", graph "
          << (k == 0 ? "0.75" : "0.65") << " offset 1,0 tc rgb '" << colour << "'\n";
        continue;
      }
      const double y = 1e6 * r.peak_displacement;
      if (!(y > 0.0) || !std::isfinite(y)) continue;
      s << "set label '" << name << " peak " << Fmt("%.3g", y) << " µm at "
        << Fmt("%.0f", r.peak_speed) << " rad/s' at " << Fmt("%.6g", r.peak_speed) << ", "
        << Fmt("%.6g", y) << " point pt 7 ps 1 lc rgb '" << colour << "' offset 1,"
        << (k == 0 ? "0.8" : "-0.8") << " tc rgb '" << colour << "'\n";
    }
    const int per_run = 2 * ny + nu;
    const int per_resp = ny + nu + 2;
    std::vector<std::string> parts;
    const char* colours[] = {"#1f77b4", "#d62728"};
    for (size_t k = 0; k < runs.size(); ++k) {
      const std::string name = runs[k].controller == "gs" ? "GS" : "LQ";
      const int env_col = 3 + static_cast<int>(k) * per_run + ny + nu;  // c_env_y_h1
      const int resp_col = 2 + static_cast<int>(k) * per_resp;          // c_y_h1
      parts.push_back(Quote(runup_csv) + " skip 1 using 2:($" + std::to_string(env_col) +
                      "*1e6) with lines lw 1.5 lc rgb '" + colours[k % 2] + "' title '" + name +
                      " run-up" + (runs[k].diverged ? " (diverged)" : "") + "'");
      parts.push_back(Quote(response_csv) + " skip 1 using 1:($" + std::to_string(resp_col) +
                      "*1e6) with lines dt 2 lc rgb '" + colours[k % 2] + "' title '" + name +
                      " frozen speed'");
    }
    s << "plot ";
    for (size_t i = 0; i < parts.size(); ++i) s << (i ? ", \\\n     " : "") << parts[i];
    s << "\n";
    std::string error;
    if (!RenderGnuplotPng(png, s.str(), &error)) warnings->push_back("runup.png: " + error);
  }

  static void PlotResponse(const std::string& png, const std::string& response_csv,
                           const std::vector<UnbalanceResponse>& responses, int ny, int nu,
                           std::vector<std::string>* warnings) {
    const int per_resp = ny + nu + 2;
    const char* colours[] = {"#1f77b4", "#d62728"};
    std::ostringstream s;
    s << "set datafile separator ','\nset multiplot layout 2,1\nset grid\nset key top left\n"
      << "set title 'Frozen-speed unbalance response (steady state at s = jp)'\n"
      << "set ylabel '|y_{h1}| (µm)'\nset logscale y\nset format y '%g'\n";
    std::ostringstream disp, cur;
    bool any = false;
    for (size_t k = 0; k < responses.size(); ++k) {
      if (responses[k].unstable_speeds.size() == responses[k].points.size()) continue;
      const bool first = !any;
      any = true;
      const std::string name = responses[k].controller == "gs" ? "GS" : "LQ";
      const int base = 2 + static_cast<int>(k) * per_resp;
      disp << (first ? "" : ", ") << Quote(response_csv) << " skip 1 using 1:($" << base
           << "*1e6) with lines lw 1.5 lc rgb '" << colours[k % 2] << "' title '" << name
           << (responses[k].all_stable ? "" : " (unstable speeds omitted)") << "'";
      // Largest current amplitude over the channels.
      std::string expr = "$" + std::to_string(base + ny);
      for (int j = 1; j < nu; ++j) {
        const std::string c = "$" + std::to_string(base + ny + j);
        expr = "(" + expr + " > " + c + " ? " + expr + " : " + c + ")";
      }
      cur << (first ? "" : ", ") << Quote(response_csv) << " skip 1 using 1:(" << expr
          << ") with lines lw 1.5 lc rgb '" << colours[k % 2] << "' title '" << name << "'";
    }
    if (!any) {  // no steady state anywhere: say so instead of an empty (failing) plot
      const std::string none = "NaN title 'no steady state: frozen loop unstable at every speed'";
      disp.str(none);
      cur.str(none);
      s << "set yrange [0.001:1]\n";
    }
    s << "plot " << disp.str() << "\n"
      << "unset title\nset xlabel 'rotor speed p (rad/s)'\nset ylabel 'max current amplitude (A)'\n"
      << "plot " << cur.str() << "\nunset multiplot\n";
    std::string error;
    if (!RenderGnuplotPng(png, s.str(), &error, 1000, 800)) {
      warnings->push_back("unbalance_response.png: " + error);
    }
  }

  // simulation.json schema:
  //   gains, rotor.{name, path}, unbalance.{magnitude, phase}, p0, p1, acceleration,
  //   current_limit, first_critical_speed, window.{lo, hi}, critical_speeds[] (forward
  //   synchronous critical speeds of the uncontrolled rotor in [p0, p1], rad/s),
  //   controllers.<gs|lq>.{diverged, diverged_time, diverged_speed, message, peak_displacement,
  //     peak_speed, peak_time, window_peak_displacement, window_peak_speed, peak_sensor[],
  //     peak_current, peak_current_speed, saturated, saturated_steps, saturated_seconds,
  //     first_saturation_time, steps, discretisations, wall_seconds,
  //     frozen.{all_stable, unstable_ranges[[lo, hi]], peak_displacement, peak_speed,
  //             peak_current, peak_current_speed, max_real}},
  //   wall_seconds (whole command), plot_warnings[].
  json Summary(const GainTable& table, const model::RotorSpec& spec, const std::string& rotor_label,
               const Unbalance& unbalance, const RunUpOptions& opts, double critical,
               const std::vector<double>& grid, const std::vector<RunUpResult>& runs,
               const std::vector<UnbalanceResponse>& responses, double wall,
               const std::vector<std::string>& plot_warnings) const {
    json j;
    j["gains"] = gains_;
    j["gains_plant"] = {{"method", table.plant.method},
                        {"states", table.states()},
                        {"modes_per_plane", table.plant.modes_per_plane}};
    j["rotor"] = {{"name", spec.name}, {"path", rotor_label}};
    j["unbalance"] = {{"magnitude", unbalance.magnitude}, {"phase", unbalance.phase}};
    j["p0"] = opts.p0;
    j["p1"] = opts.p1;
    j["acceleration"] = opts.acceleration;
    j["current_limit"] = opts.current_limit;
    j["first_critical_speed"] = critical;
    j["window"] = {{"lo", opts.window_lo}, {"hi", opts.window_hi}};
    j["integrator"] = {{"speed_step", opts.speed_step},
                       {"samples_per_revolution", opts.samples_per_revolution},
                       {"max_step", opts.max_step}};
    json cs = json::object();
    for (size_t k = 0; k < runs.size(); ++k) {
      const RunUpResult& r = runs[k];
      const UnbalanceResponse& fr = responses[k];
      double max_real = -std::numeric_limits<double>::infinity();
      for (const auto& pt : fr.points) max_real = std::max(max_real, pt.max_real);
      cs[r.controller] = {
          {"diverged", r.diverged},
          {"diverged_time", r.diverged ? json(r.diverged_time) : json(nullptr)},
          {"diverged_speed", r.diverged ? json(r.diverged_speed) : json(nullptr)},
          {"message", r.message},
          {"peak_displacement", r.peak_displacement},
          {"peak_speed", r.peak_speed},
          {"peak_time", r.peak_time},
          {"window_peak_displacement", r.window_peak_displacement},
          {"window_peak_speed", r.window_peak_speed},
          {"peak_sensor", VectorToJson(r.peak_sensor)},
          {"peak_current", r.peak_current},
          {"peak_current_speed", r.peak_current_speed},
          {"saturated", r.saturated_steps > 0},
          {"saturated_steps", r.saturated_steps},
          {"saturated_seconds", r.saturated_seconds},
          {"first_saturation_time",
           r.first_saturation_time >= 0.0 ? json(r.first_saturation_time) : json(nullptr)},
          {"steps", r.steps},
          {"discretisations", r.discretisations},
          {"wall_seconds", r.wall_seconds},
          {"frozen",
           {{"all_stable", fr.all_stable},
            {"unstable_ranges", Ranges(grid, fr.unstable_speeds)},
            {"peak_displacement", fr.peak_displacement},
            {"peak_speed", fr.peak_speed},
            {"peak_current", fr.peak_current},
            {"peak_current_speed", fr.peak_current_speed},
            {"max_real", max_real}}}};
    }
    j["controllers"] = cs;
    j["wall_seconds"] = wall;
    j["plot_warnings"] = plot_warnings;
    return j;
  }

  std::string gains_, rotor_, controller_ = "both", out_ = ".";
  double accel_ = 26.1, current_limit_ = 0.0, p0_ = 0.0, p1_ = 0.0,
         speed_step_ = RunUpOptions{}.speed_step;
  int samples_ = 4000, samples_per_rev_ = RunUpOptions{}.samples_per_revolution,
      response_points_ = 401;
  bool json_ = false, require_stable_ = false;
  CLI::Option *accel_opt_ = nullptr, *p1_opt_ = nullptr;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("simulate",
                         "Run-up simulation of the full model (GS and LQ) and frozen-speed "
                         "unbalance response",
                         SimulateCommand);

}  // namespace gyrosyn::cli
