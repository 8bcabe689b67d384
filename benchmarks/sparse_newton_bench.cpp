// Sparse vs dense Newton benchmark (not a test): the `newton` backend with its Newton systems
// solved by dense Cholesky and by CHOLMOD on generated block-sparse SDPs (chains of 4×4 LMIs
// over 3-variable nodes, optionally with an "arrow" variable in every block, plus small
// diagonal blocks of bounds; tests/solvers/sparse_problems.h), with CSDP for reference.
//
//   OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 build/benchmarks/sparse_newton_bench
//       [--nodes 100,333,1000,3333] [--arrow] [--dense-max M] [--csdp-max M]
//       [--out benchmarks/results/sparse_newton.md]
//
// Every solve runs in a forked child process, so `peak MB` is the child's own peak resident
// set size (getrusage RUSAGE_CHILDREN, including CSDP's process), not the benchmark's. Dense
// and CSDP rows are skipped above --dense-max / --csdp-max variables (default 3000: the dense
// path needs m² doubles and minutes there). `seconds` is the solve's wall time.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "../tests/solvers/sparse_problems.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/solver_registry.h"

namespace {

using gyrosyn::solvers::SdpOptions;
using gyrosyn::solvers::SdpProblem;
using gyrosyn::solvers::SdpResult;

struct Row {
  bool ok = false;
  char status[32] = {};
  double objective = NAN;
  int iterations = 0;
  double seconds = NAN;
  double peak_mb = NAN;
  char path[160] = {};
};

// Solves in a child process; the result comes back through a pipe.
Row SolveInChild(const SdpProblem& problem, const std::string& solver,
                 const std::string& linear_solver) {
  int fd[2];
  Row row;
  if (pipe(fd) != 0) return row;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    SdpOptions options;
    if (!linear_solver.empty()) options.backend_options["linear_solver"] = linear_solver;
    const SdpResult r = gyrosyn::solvers::MakeSdpSolver(solver)->Solve(problem, options);
    Row out;
    out.ok = true;
    std::snprintf(out.status, sizeof out.status, "%s", ToString(r.status).c_str());
    out.objective = r.objective;
    out.iterations = r.iterations;
    out.seconds = r.seconds;
    std::snprintf(out.path, sizeof out.path, "%s", r.backend_status.c_str());
    const ssize_t written = write(fd[1], &out, sizeof out);
    _exit(written == static_cast<ssize_t>(sizeof out) ? 0 : 1);
  }
  close(fd[1]);
  const ssize_t got = read(fd[0], &row, sizeof row);
  close(fd[0]);
  int status = 0;
  struct rusage usage;
  std::memset(&usage, 0, sizeof usage);
  wait4(pid, &status, 0, &usage);
  if (got != static_cast<ssize_t>(sizeof row)) row = Row{};
  row.peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB → MiB
  return row;
}

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> nodes = {100, 333, 1000, 3333};
  bool arrow = false;
  int dense_max = 3000, csdp_max = 3000;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--nodes" && i + 1 < argc) {
      nodes = ParseList(argv[++i]);
    } else if (arg == "--arrow") {
      arrow = true;
    } else if (arg == "--dense-max" && i + 1 < argc) {
      dense_max = std::atoi(argv[++i]);
    } else if (arg == "--csdp-max" && i + 1 < argc) {
      csdp_max = std::atoi(argv[++i]);
    } else if (arg == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else {
      std::cerr << "usage: sparse_newton_bench [--nodes N,...] [--arrow] [--dense-max M] "
                   "[--csdp-max M] [--out FILE]\n";
      return 2;
    }
  }
  const bool csdp = gyrosyn::solvers::MakeSdpSolver("csdp")->available();
  std::ostringstream doc;
  doc << "# Sparse (CHOLMOD) vs dense Newton systems in the `newton` backend\n\n"
      << "Generated block-sparse SDPs (" << (arrow ? "arrow" : "chain")
      << "): 4×4 LMIs coupling neighbouring 3-variable nodes"
      << (arrow ? " and one hub variable" : "")
      << ", small diagonal bound blocks. Each solve in its own process; peak = its maximum "
         "resident set size.\n\n"
      << "| problem | m | solver | linear solver | status | objective | iterations | seconds "
         "| peak MB |\n|---|---:|---|---|---|---:|---:|---:|---:|\n";
  std::cout << doc.str() << std::flush;
  for (const int n : nodes) {
    const SdpProblem problem = gyrosyn::solvers::testing::BlockSparseProblem(n, 3, 4, arrow, 2026);
    const int m = problem.num_vars();
    struct Config {
      std::string solver, linear;
    };
    std::vector<Config> configs = {{"newton", "sparse"}};
    if (m <= dense_max) configs.push_back({"newton", "dense"});
    if (csdp && m <= csdp_max) configs.push_back({"csdp", ""});
    for (const Config& config : configs) {
      const Row r = SolveInChild(problem, config.solver, config.linear);
      std::ostringstream line;
      line.precision(10);
      line << "| " << problem.name << " | " << m << " | " << config.solver << " | "
           << (config.linear.empty() ? "-" : r.path) << " | " << (r.ok ? r.status : "crashed")
           << " | " << r.objective << " | " << r.iterations << " | ";
      line.precision(3);
      line << std::fixed << r.seconds << " | " << std::setprecision(1) << r.peak_mb << " |\n";
      std::cout << line.str() << std::flush;
      doc << line.str();
    }
  }
  if (!out_path.empty()) gyrosyn::synthesis::WriteFileAtomic(out_path, doc.str());
  return 0;
}
