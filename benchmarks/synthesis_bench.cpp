// Synthesis benchmark (issue 4): time to solve the gain-scheduled LMIs of
// docs/synthesis.md#the-lmis for the MBC500 stand-in, modal reduction with r = 2…6 modes per plane
// and 11/21/41 grid points (affine XP, physical γ), with the structured fast path ("fast":
// primal-dual NT method on the structured Newton matrix; "fast-barrier": the structured barrier
// method), the generic barrier backends
// ("ipopt", "newton") and the external programs on the same exported SDPA problem ("csdp",
// "sdpa", "dsdp"). Times are solve times only (problem construction excluded; for the external
// programs the wall time of the process, which includes reading the small file). Single
// threaded. With --repeat N every solve runs N times and the shortest wall time is reported.
//
//   synthesis_bench [--orders 2,3,4,5,6] [--grids 11,21,41]
//                   [--solvers fast,fast-barrier,ipopt,newton,csdp,sdpa,dsdp]
//                   [--time-limit 600] [--repeat 1] [--out benchmarks/results/synthesis.md]
//
// Prints a markdown table and writes it (atomically) to --out.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/synthesis/gain_scheduling.h"

#include "bench_util.h"

namespace {

using gyrosyn::solvers::SdpStatus;

using gyrosyn::bench::Split;

struct Run {
  std::string solver, status;
  double gamma = NAN, seconds = NAN;
  int iterations = 0;
};

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Sci(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_NUM_THREADS", "1", 1);
  setenv("OPENBLAS_NUM_THREADS", "1", 1);
  std::vector<std::string> orders = {"2", "3", "4", "5", "6"};
  std::vector<std::string> grids = {"11", "21", "41"};
  std::vector<std::string> solvers = {"fast", "fast-barrier", "ipopt", "newton",
                                      "csdp", "sdpa",         "dsdp"};
  int repeat = 1;
  double time_limit = 600.0;
  std::string out_path = std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/results/synthesis.md";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--orders" && has_value) {
      orders = Split(argv[++i]);
    } else if (arg == "--grids" && has_value) {
      grids = Split(argv[++i]);
    } else if (arg == "--solvers" && has_value) {
      solvers = Split(argv[++i]);
    } else if (arg == "--time-limit" && has_value) {
      time_limit = std::stod(argv[++i]);
    } else if (arg == "--repeat" && has_value) {
      repeat = std::max(1, std::stoi(argv[++i]));
    } else if (arg == "--out" && has_value) {
      out_path = argv[++i];
    } else {
      std::cerr << "usage: synthesis_bench [--orders 2,3,...] [--grids 11,21,41] "
                   "[--solvers fast,fast-barrier,ipopt,...] [--time-limit S] [--repeat N] "
                   "[--out FILE]\n";
      return 2;
    }
  }

  const gyrosyn::model::RotorModel rotor =
      gyrosyn::model::AssembleRotor(gyrosyn::model::DefaultRotorSpec());
  std::ostringstream table;
  table << "# Synthesis benchmark\n\n"
        << "MBC500 stand-in, modal reduction, affine X(θ), physical γ, rate 26.1 rad/s². "
        << "Solve time in seconds (problem construction excluded), single thread; "
        << "`× CSDP` = CSDP time / this solver's time. Command: `synthesis_bench";
  for (int i = 1; i < argc; ++i) table << " " << argv[i];
  table << "`\n\n"
        << gyrosyn::bench::BlasLine() << "\n\n"
        << "| r | n | grid | vars | blocks | solver | status | γ | rel. diff to CSDP | iterations "
           "| seconds | × CSDP |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::cout << table.str() << std::flush;

  std::ostringstream summary;
  summary << "\n## Speed-up of the fast path over CSDP\n\n| r | grid | CSDP s | fast s | × |\n"
          << "|---|---|---|---|---|\n";

  for (const std::string& order : orders) {
    const int r = std::stoi(order);
    const gyrosyn::model::LpvPlant plant =
        gyrosyn::model::ReduceRotor(rotor, gyrosyn::model::ReductionMethod::kModal, r);
    for (const std::string& grid : grids) {
      gyrosyn::synthesis::SynthesisOptions opts;
      opts.grid_points = std::stoi(grid);
      const gyrosyn::synthesis::GainScheduledLmi lmi =
          gyrosyn::synthesis::BuildGainScheduledLmi(plant, opts);
      std::vector<Run> runs;
      for (const std::string& name : solvers) {
        Run run;
        run.solver = name;
        gyrosyn::solvers::SdpOptions sdp_options;
        sdp_options.time_limit = time_limit;
        for (int k = 0; k < repeat; ++k) {
          Run trial;
          trial.solver = name;
          if (name == "fast" || name == "fast-barrier") {
            opts.solver = name;
            const auto result = gyrosyn::synthesis::SynthesiseGainScheduled(plant, opts);
            trial.status = gyrosyn::solvers::ToString(result.solver.status);
            trial.gamma = result.gamma;
            trial.seconds = result.solver.seconds;
            trial.iterations = result.solver.iterations;
          } else {
            const auto solver = gyrosyn::solvers::MakeSdpSolver(name);
            std::string why;
            if (!solver->available(&why)) {
              trial.status = "unavailable";
            } else {
              const auto result = solver->Solve(lmi.sdp, sdp_options);
              trial.status = gyrosyn::solvers::ToString(result.status);
              trial.gamma = result.objective;
              trial.seconds = result.seconds;
              trial.iterations = result.iterations;
            }
          }
          if (k == 0 || trial.seconds < run.seconds) run = trial;
          if (trial.status == "unavailable") break;
        }
        runs.push_back(run);
      }
      const Run* csdp = nullptr;
      const Run* fast = nullptr;
      for (const Run& run : runs) {
        if (run.solver == "csdp" && run.status == "optimal") csdp = &run;
        if (run.solver == "fast" && run.status == "optimal") fast = &run;
      }
      std::ostringstream rows;
      for (const Run& run : runs) {
        const double diff = csdp ? std::abs(run.gamma - csdp->gamma) / std::abs(csdp->gamma) : NAN;
        const double ratio = csdp ? csdp->seconds / run.seconds : NAN;
        rows << "| " << r << " | " << plant.states() << " | " << grid << " | " << lmi.sdp.num_vars()
             << " | " << lmi.sdp.num_blocks() << " | " << run.solver << " | " << run.status << " | "
             << Sci(run.gamma, 10) << " | " << Sci(diff, 2) << " | " << run.iterations << " | "
             << Fixed(run.seconds, 3) << " | " << Fixed(ratio, 1) << " |\n";
      }
      if (csdp && fast) {
        summary << "| " << r << " | " << grid << " | " << Fixed(csdp->seconds, 3) << " | "
                << Fixed(fast->seconds, 3) << " | " << Fixed(csdp->seconds / fast->seconds, 1)
                << " |\n";
      }
      table << rows.str();
      std::cout << rows.str() << std::flush;
    }
  }
  table << summary.str();
  std::cout << summary.str();
  const auto slash = out_path.find_last_of('/');
  if (slash != std::string::npos) gyrosyn::synthesis::EnsureDirectory(out_path.substr(0, slash));
  gyrosyn::synthesis::WriteFileAtomic(out_path, table.str());
  std::cout << "\nwritten to " << out_path << "\n";
  return 0;
}
