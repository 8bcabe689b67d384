// Structured-solve benchmark: the gain-scheduled LMIs of the synthesis (MBC500 stand-in, modal
// reduction, affine X(θ), physical γ) solved through the solver registry on the structured
// problem, as `gyrosyn synth` does, with 1…N threads for the Newton/Schur matrix assembly, next
// to CSDP on the same problem's SDPA form. Times are the solve only (problem construction
// excluded), best of --repeat runs; cpu is this process's CPU time of the solve (all threads).
//
//   structured_solve_bench [--modes-per-plane 3] [--grid 21] [--solvers fast,ipopt]
//                          [--threads 1,2] [--repeat 3] [--csdp]
//
// Prints a markdown table (not written to a file: the synthesis tables are produced by
// synthesis_bench).
#include <sys/resource.h>
#include <sys/time.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "../synthesis/core/src/lmi_structure.h"  // the structured LMIs (internal to synthesis)
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/solvers/structured_lmi.h"

#include "bench_util.h"

namespace {

using gyrosyn::bench::Split;

double CpuSeconds() {
  struct rusage usage;
  ::getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_NUM_THREADS", "1", 1);
  setenv("OPENBLAS_NUM_THREADS", "1", 1);
  int r = 3, grid = 21, repeat = 3;
  bool csdp = false;
  bool evaluations = false;  // time one barrier evaluation of each kind instead
  std::string ipopt_phase1;  // backend option phase1 of ipopt (empty: its default)
  std::vector<std::string> solvers = {"fast", "ipopt"};
  std::vector<std::string> threads = {"1", "2"};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--modes-per-plane" && has_value) {
      r = std::stoi(argv[++i]);
    } else if (arg == "--grid" && has_value) {
      grid = std::stoi(argv[++i]);
    } else if (arg == "--solvers" && has_value) {
      solvers = Split(argv[++i]);
    } else if (arg == "--threads" && has_value) {
      threads = Split(argv[++i]);
    } else if (arg == "--repeat" && has_value) {
      repeat = std::max(1, std::stoi(argv[++i]));
    } else if (arg == "--csdp") {
      csdp = true;
    } else if (arg == "--evaluations") {
      evaluations = true;
    } else if (arg == "--ipopt-phase1" && i + 1 < argc) {
      ipopt_phase1 = argv[++i];
    } else {
      std::cerr << "usage: structured_solve_bench [--modes-per-plane R] [--grid N] "
                   "[--solvers a,b] [--threads 1,2] [--repeat N] [--csdp] [--evaluations] "
                   "[--ipopt-phase1 primal-dual|barrier]\n";
      return 2;
    }
  }
  const gyrosyn::model::RotorModel rotor =
      gyrosyn::model::AssembleRotor(gyrosyn::model::DefaultRotorSpec());
  const gyrosyn::model::LpvPlant plant =
      gyrosyn::model::ReduceRotor(rotor, gyrosyn::model::ReductionMethod::kModal, r);
  gyrosyn::synthesis::SynthesisOptions opts;
  opts.grid_points = grid;
  const auto structure = gyrosyn::synthesis::internal::BuildStructure(
      plant, opts, gyrosyn::synthesis::internal::SynthesisSpeeds(plant, opts));
  const gyrosyn::solvers::StructuredLmiProblem& problem = structure.problem;
  std::cout << "r = " << r << " (" << plant.states() << " states), grid " << grid << ": "
            << problem.num_vars() << " unknowns, " << problem.blocks().size() << " blocks\n\n"
            << "| solver | threads | status | objective | iterations | of them phase I | wall s | "
               "cpu s |\n"
            << "|---|---|---|---|---|---|---|---|\n";
  if (evaluations) {
    // Cost of one barrier evaluation (value; + gradient; + Hessian) and of one primal-dual Newton
    // matrix at an interior point (the fast solution), per thread count.
    const auto solved = gyrosyn::solvers::MakeSdpSolver("fast")->Solve(problem);
    const Eigen::VectorXd x = solved.x;
    for (const std::string& t : threads) {
      gyrosyn::solvers::StructuredLmiBarrier barrier(problem);
      barrier.set_threads(std::stoi(t));
      double value = 0.0;
      Eigen::VectorXd g;
      Eigen::MatrixXd h;
      auto time = [&](const std::function<void()>& f) {
        const int n = 50;
        const auto start = std::chrono::steady_clock::now();
        for (int k = 0; k < n; ++k) f();
        return 1e3 *
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / n;
      };
      const double tv = time([&] { barrier.Evaluate(x, 0.0, &value, nullptr, nullptr); });
      const double tg = time([&] { barrier.Evaluate(x, 0.0, &value, &g, nullptr); });
      const double th = time([&] { barrier.Evaluate(x, 0.0, &value, &g, &h); });
      std::vector<Eigen::MatrixXd> G;
      for (int j = 0; j < barrier.num_blocks(); ++j) G.push_back(barrier.inverse(j));
      const double tm = time([&] { barrier.ScaledHessian(G, &h); });
      Eigen::LLT<Eigen::MatrixXd> llt;
      const double tc = time([&] { llt.compute(h); });
      std::cout << "threads " << t << ": value " << tv << " ms, +gradient " << tg
                << " ms, +Hessian " << th << " ms, Newton matrix " << tm << " ms, Cholesky " << tc
                << " ms\n";
    }
    return 0;
  }
  if (csdp) solvers.push_back("csdp");
  for (const std::string& name : solvers) {
    const auto solver = gyrosyn::solvers::MakeSdpSolver(name);
    for (const std::string& t : threads) {
      if (name == "csdp" && t != threads.front()) continue;
      gyrosyn::solvers::SdpOptions options;
      options.threads = std::stoi(t);
      if (name == "ipopt" && !ipopt_phase1.empty())
        options.backend_options["phase1"] = ipopt_phase1;
      double best_wall = INFINITY, best_cpu = INFINITY;
      gyrosyn::solvers::SdpResult result;
      for (int k = 0; k < repeat; ++k) {
        const double cpu0 = CpuSeconds();
        const auto start = std::chrono::steady_clock::now();
        result = solver->Solve(problem, options);
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double cpu = CpuSeconds() - cpu0;
        best_wall = std::min(best_wall, name == "csdp" ? result.seconds : wall);
        best_cpu = std::min(best_cpu, cpu);
      }
      std::cout << "| " << name << " | " << (name == "csdp" ? "1 (program)" : t) << " | "
                << gyrosyn::solvers::ToString(result.status) << " | " << std::setprecision(12)
                << result.objective << " | " << result.iterations << " | "
                << (result.details.count("phase1_iterations")
                        ? result.details.at("phase1_iterations")
                        : std::string("—"))
                << " | " << std::fixed << std::setprecision(3) << best_wall << " | "
                << (name == "csdp" ? std::string("(child)") : std::to_string(best_cpu)) << " |\n"
                << std::defaultfloat << std::flush;
    }
  }
  return 0;
}
