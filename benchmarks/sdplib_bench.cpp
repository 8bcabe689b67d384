// SDPLIB benchmark (not a test): time, iterations and relative error of every SDP backend.
//
//   OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 build/benchmarks/sdplib_bench [problem ...]
//       [--solvers fast,ipopt,newton,csdp,sdpa,dsdp] [--out benchmarks/results/sdplib.md]
//       [--repeat N] [--ipopt-option NAME=VALUE ...] [--verbose]
//
// --ipopt-option passes an Ipopt option to the ipopt backend (SdpOptions::backend_options, e.g.
// --ipopt-option print_level=5); --verbose prints the backends' logs to stderr.
//
// rel.err = |cᵀx − opt| / |opt| against SDPLIB's published optimum (for hinf, which SDPLIB gives
// to 3–6 digits only, also against CSDP's value from tests/data/sdplib/README.md). `seconds`
// is the backend's solve time (wall time of the external program's run for csdp/sdpa/dsdp);
// `cpu` is the CPU time (user + system) of the solve, in this process for ipopt/newton and of
// the child process for csdp/sdpa/dsdp, the figure to compare on a shared machine. With
// --repeat N every solve runs N times and the minimum of each is reported.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"

#include "bench_util.h"

namespace {

using gyrosyn::solvers::SdpResult;

// SDPLIB 1.2 optimal values (README_SDPLIB.md).
const std::map<std::string, double> kKnownOptimum = {
    {"control1", 17.78463}, {"control2", 8.3},     {"control3", 13.63327}, {"control4", 19.79423},
    {"control5", 16.8836},  {"control6", 37.3044}, {"control7", 20.6251},  {"truss1", -8.999996},
    {"truss2", -123.3804},  {"truss3", -9.109996}, {"truss4", -9.009996},  {"theta1", 23.0},
    {"mcp100", 226.1574},   {"hinf1", 2.0326},     {"hinf2", 10.967},      {"hinf3", 56.9},
    {"hinf4", 274.764},     {"hinf5", 363.0},      {"hinf6", 449.0},
};

using gyrosyn::bench::Split;

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// CPU seconds (user + system) used so far by this process and its waited-for children.
double CpuSeconds() {
  double total = 0.0;
  for (const int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    getrusage(who, &u);
    total += u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec +
             1e-6 * u.ru_stime.tv_usec;
  }
  return total;
}

std::string MachineLine() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model;
  int cpus = 0;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      ++cpus;
      if (model.empty()) model = line.substr(line.find(':') + 2);
    }
  }
  std::ifstream loadavg("/proc/loadavg");
  std::string load;
  std::getline(loadavg, load);
  return "Machine: " + std::to_string(cpus) + " × " + model + "; load average at start: " + load;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_NUM_THREADS", "1", 1);
  setenv("OPENBLAS_NUM_THREADS", "1", 1);
  std::vector<std::string> problems;
  std::vector<std::string> solvers = {"fast", "ipopt", "newton", "csdp", "sdpa", "dsdp"};
  std::string out_path = std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/results/sdplib.md";
  int repeat = 1;
  bool verbose = false;
  std::map<std::string, std::string> backend_options;  // ipopt only
  const std::string machine = MachineLine();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--solvers" && i + 1 < argc) {
      solvers = Split(argv[++i]);
    } else if (arg == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (arg == "--ipopt-option" && i + 1 < argc) {
      const std::string option = argv[++i];
      const size_t eq = option.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::cerr << "--ipopt-option expects NAME=VALUE, got '" << option << "'\n";
        return 2;
      }
      backend_options[option.substr(0, eq)] = option.substr(eq + 1);
    } else if (arg == "--verbose") {
      verbose = true;
    } else if (arg == "--help" || arg == "-h" || (!arg.empty() && arg[0] == '-')) {
      std::ostream& out = arg == "--help" || arg == "-h" ? std::cout : std::cerr;
      out << "usage: sdplib_bench [problem ...] [--solvers fast,ipopt,newton,csdp,sdpa,dsdp] "
             "[--out FILE] [--repeat N] [--ipopt-option NAME=VALUE ...] [--verbose]\n"
             "Problems are SDPLIB names in "
          << GYROSYN_SDPLIB_DIR << " (default: control1-7, truss1-4, theta1, mcp100, hinf1-6).\n";
      return &out == &std::cout ? 0 : 2;
    } else {
      problems.push_back(arg);
    }
  }
  if (problems.empty()) {
    problems = {"control1", "control2", "control3", "control4", "control5", "control6", "control7",
                "truss1",   "truss2",   "truss3",   "truss4",   "theta1",   "mcp100",   "hinf1",
                "hinf2",    "hinf3",    "hinf4",    "hinf5",    "hinf6"};
  }
  std::ostringstream table;
  table << "| problem | m | known opt |";
  for (const std::string& s : solvers) {
    table << " " << s << " cpu[s] | wall[s] | it | c'x | rel.err | st |";
  }
  table << "\n|---|---|---|";
  for (size_t k = 0; k < solvers.size(); ++k) table << "---|---|---|---|---|---|";
  table << "\n";
  std::cout << table.str() << std::flush;
  std::string body;
  for (const std::string& name : problems) {
    const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s";
    gyrosyn::solvers::SdpProblem problem;
    try {
      problem = gyrosyn::solvers::ReadSdpaFile(path);
    } catch (const std::exception& e) {
      // A missing or malformed problem is an error: no partial table is written.
      std::cerr << e.what() << "\n";
      return 1;
    }
    const auto known = kKnownOptimum.find(name);
    const double opt = known == kKnownOptimum.end() ? std::nan("") : known->second;
    std::ostringstream row;
    row << "| " << name << " | " << problem.num_vars() << " | " << opt << " |";
    for (const std::string& s : solvers) {
      auto solver = gyrosyn::solvers::MakeSdpSolver(s);
      std::string why;
      if (!solver->available(&why)) {
        row << " n/a | | | | | |";
        continue;
      }
      gyrosyn::solvers::SdpOptions options;
      options.verbose = verbose;
      if (s == "ipopt") options.backend_options = backend_options;
      SdpResult r;
      double cpu = std::numeric_limits<double>::infinity();
      double wall = std::numeric_limits<double>::infinity();
      for (int k = 0; k < repeat; ++k) {
        const double cpu0 = CpuSeconds();
        r = solver->Solve(problem, options);
        cpu = std::min(cpu, CpuSeconds() - cpu0);
        wall = std::min(wall, r.seconds);
      }
      const double rel = std::abs(r.objective - opt) / std::abs(opt);
      row << " " << Format("%.3f", cpu) << " | " << Format("%.3f", wall) << " | " << r.iterations
          << " | " << Format("%.9g", r.objective) << " | " << Format("%.1e", rel) << " | "
          << gyrosyn::solvers::ToString(r.status) << " |";
      if (r.status != gyrosyn::solvers::SdpStatus::kOptimal && !r.message.empty()) {
        std::cerr << name << "/" << s << ": " << r.message << "\n";
      }
    }
    row << "\n";
    std::cout << row.str() << std::flush;
    body += row.str();
  }
  std::ostringstream doc;
  doc << "# SDPLIB benchmark\n\nSingle thread (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1), "
         "default SdpOptions (tolerance 1e-8). Command: `benchmarks/run_sdplib.sh`.\n"
      << machine << "; minimum over " << repeat
      << " run(s) per solve. cpu = CPU time of the solve (this process for ipopt/newton, the "
         "child process for csdp/sdpa/dsdp, which includes reading the file); compare cpu, "
         "not wall, when the machine is shared.\n"
         "rel.err = |c'x - opt| / |opt| against SDPLIB's published optimum (hinf values there "
         "have 3-6 digits only).\n"
      << gyrosyn::bench::BlasLine() << "\n\n"
      << table.str() << body;
  try {
    gyrosyn::synthesis::WriteFileAtomic(out_path, doc.str());
    std::cerr << "wrote " << out_path << "\n";
  } catch (const std::exception& e) {
    std::cerr << "could not write " << out_path << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
