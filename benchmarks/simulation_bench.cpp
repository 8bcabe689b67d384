// Wall time of the default run-up simulation (docs/synthesis.md#verification: p 0 → 1571 rad/s
// at 26.1 rad/s², ≈ 60 s of rotor time, full model, unbalance of docs/model.md#shipped-rotors) for
// the GS and the conventional LQ controller, and of the frozen-speed unbalance response on 401
// speeds.
//
//   simulation_bench [DIR/gains.json] [--repeat N] [--out FILE.md]
//
// Without a gains file the table is built from frozen-speed LQ designs (lq.h) on the modal
// reduced plant (r = 3) at 21 speeds — the same size as a default `gyrosyn synth` table, so the
// timing is representative. Prints a table and writes it (default
// benchmarks/results/simulation.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/simulation/run_up.h"
#include "gyrosyn/simulation/unbalance_response.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/lq.h"

using namespace gyrosyn;
using namespace gyrosyn::synthesis;

namespace {

GainTable LqTable(const model::LpvPlant& plant, int points) {
  GainTable t;
  t.plant = plant;
  const Weights w;
  for (int k = 0; k < points; ++k) {
    const double p = plant.pmax * k / (points - 1);
    const LqrDesign lqr = DesignLqr(plant, w, p);
    const ObserverDesign obs = DesignObserver(plant, w, p);
    if (!lqr.ok() || !obs.ok()) {
      std::cerr << "LQ design failed: " << lqr.status.message() << obs.status.message() << "\n";
      std::exit(1);
    }
    t.speeds.push_back(p);
    t.K.push_back(lqr.K);
    t.L.push_back(obs.L);
  }
  const ConventionalLq lq = DesignConventionalLq(plant, w);
  if (!lq.ok()) {
    std::cerr << lq.status.message() << "\n";
    std::exit(1);
  }
  t.lq.p = lq.p;
  t.lq.K = lq.K;
  t.lq.L = lq.L;
  return t;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string Fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::string gains, out = std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/results/simulation.md";
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else {
      gains = a;
    }
  }

  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  const model::LpvPlant full = model::FullModel(rotor);
  GainTable table;
  std::string table_label;
  if (gains.empty()) {
    table = LqTable(model::ReduceRotor(rotor, model::ReductionMethod::kModal, 3), 21);
    table_label = "frozen-speed LQ designs, modal r = 3, 21 speeds (no LMI synthesis)";
  } else {
    table = ReadGainTable(gains);
    table_label = gains + " (" + table.plant.method + ", " + std::to_string(table.states()) +
                  " states, " + std::to_string(table.speeds.size()) + " speeds)";
  }
  const Unbalance unbalance = RotorUnbalance(rotor);
  const RunUpOptions options;  // defaults: 0 → pmax at 26.1 rad/s²

  struct Row {
    std::string name;
    std::vector<double> seconds;
    RunUpResult last;
    double response_seconds = 0.0;
  };
  std::vector<Row> rows;
  for (const ObserverController& c :
       {GainScheduledController(table), ConventionalController(table)}) {
    Row row;
    row.name = c.name;
    for (int k = 0; k < repeat; ++k) {
      row.last = SimulateRunUp(full, unbalance, c, options);
      row.seconds.push_back(row.last.wall_seconds);
    }
    const auto t0 = std::chrono::steady_clock::now();
    FrozenUnbalanceResponse(full, unbalance, c, UniformSpeeds(0.0, full.pmax, 401));
    row.response_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rows.push_back(std::move(row));
  }

  std::ostringstream md;
  md << "# Run-up simulation benchmark\n\n"
     << "`simulation_bench" << (gains.empty() ? "" : " " + gains)
     << "` — default run-up of docs/synthesis.md#verification "
     << "(p 0 → " << full.pmax << " rad/s at " << options.acceleration << " rad/s², "
     << Fmt("%.1f", options.Duration(full.pmax)) << " s of rotor time) on the full "
     << "model (" << full.states() << " states), unbalance U = " << unbalance.magnitude
     << " kg·m; integrator: exact exponential, Δp = " << options.speed_step << " rad/s per "
     << "re-discretisation, " << options.samples_per_revolution << " sub-steps per revolution.\n\n"
     << "Gain table: " << table_label << ". Runs per controller: " << repeat
     << "; hardware threads: " << std::thread::hardware_concurrency() << ".\n\n"
     << "| controller | run-up wall s (median) | min | sub-steps | exponentials | peak |y_h1| µm "
        "| at p rad/s | peak current A | diverged | frozen response, 401 speeds, s |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    md << "| " << r.name << " | " << Fmt("%.3f", Median(r.seconds)) << " | "
       << Fmt("%.3f", *std::min_element(r.seconds.begin(), r.seconds.end())) << " | "
       << r.last.steps << " | " << r.last.discretisations << " | "
       << Fmt("%.4g", r.last.peak_displacement * 1e6) << " | " << Fmt("%.1f", r.last.peak_speed)
       << " | " << Fmt("%.4g", r.last.peak_current) << " | " << (r.last.diverged ? "yes" : "no")
       << " | " << Fmt("%.3f", r.response_seconds) << " |\n";
  }
  std::cout << md.str();
  try {
    WriteFileAtomic(out, md.str());
    std::cout << "\nwrote " << out << "\n";
  } catch (const std::exception& e) {
    std::cerr << "could not write " << out << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
