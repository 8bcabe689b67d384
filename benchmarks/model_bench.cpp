// Rotor-model benchmark (issue 13): wall time of the rotordynamic analysis.
//
//  1. Scale: a uniform Timoshenko shaft of N elements (2 m, Ø 0.1 m; N divisible by 20) with 8
//     disks and 3 passive
//     supports (damped, one cross coupled), no AMBs: assemble (M, K, Jp, supports, the 24 lowest
//     free–free modes for the modal damping) and compute the lowest 24 modes of the full
//     gyroscopic model at p = 0 and at p_max (sparse shift-invert Arnoldi above 100 nodes).
//     Target: N = 2000 in ≤ 2 s (assemble + lowest 24 modes).
//  2. The shipped industrial-style rotor (model/rotors/amb_compressor.toml): assemble, modes at
//     p_max, critical speeds (41-speed grid), Campbell diagram (51 speeds), plane reductions.
//
//   model_bench [--elements 240,500,1000,2000] [--repeat 3] [--out benchmarks/results/model.md]
//
// Prints a markdown table and writes it (atomically) to --out. Single-threaded BLAS expected
// (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/campbell.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"

namespace {

using namespace gyrosyn::model;

std::vector<int> ParseInts(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(std::stoi(item));
  }
  return out;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

double CpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * t.tv_sec + 1e-6 * t.tv_nsec;
}

// Median wall time (ms) of `repeat` runs of f; the median process CPU time in *cpu_ms (on a
// shared machine the CPU time is the figure that does not depend on the other load).
double MedianMs(int repeat, const std::function<void()>& f, double* cpu_ms = nullptr) {
  std::vector<double> t, c;
  for (int k = 0; k < repeat; ++k) {
    const double c0 = CpuMs();
    const auto begin = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin)
                    .count());
    c.push_back(CpuMs() - c0);
  }
  std::sort(t.begin(), t.end());
  std::sort(c.begin(), c.end());
  if (cpu_ms) *cpu_ms = c[c.size() / 2];
  return t[t.size() / 2];
}

RotorSpec ScaleRotor(int elements) {
  RotorSpec spec;
  spec.source = "scale-" + std::to_string(elements);
  spec.name = spec.source;
  spec.youngs_modulus = 2.1e11;
  spec.shear_modulus = 8.1e10;
  spec.density = 7800.0;
  spec.shaft_segments.push_back({2.0, 0.1, elements, "timoshenko"});
  const int n = elements + 1;
  // Disks at x/L = 0.1 … 0.9 except 0.5, supports at 0.05 and 0.95, a seal at 0.5: the same rotor
  // for every N divisible by 20.
  for (int k = 1; k <= 9; ++k) {
    if (k != 5)
      spec.disks.push_back(DiskFromGeometry(1 + (n - 1) * k / 10, 0.04, 0.1, 0.4, 7800.0));
  }
  SupportSpec s;
  s.k_h = 5e7, s.k_v = 4e7, s.c_h = 2e3, s.c_v = 2e3;
  s.node = 1 + (n - 1) / 20;
  spec.supports.push_back(s);
  s.node = 1 + (n - 1) * 19 / 20;
  spec.supports.push_back(s);
  s.node = 1 + (n - 1) / 2;  // a seal at mid-span, cross coupled
  s.k_h = s.k_v = 1e6, s.c_h = s.c_v = 100.0, s.k_hv = -3e5, s.k_vh = 3e5;
  spec.supports.push_back(s);
  spec.modal_damping = 0.002;
  spec.max_speed = 1000.0;
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{240, 500, 1000, 2000};
  int repeat = 3;
  std::string out = std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/results/model.md";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << a << ": missing value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--elements") {
      sizes = ParseInts(next());
    } else if (a == "--repeat") {
      repeat = std::max(1, std::stoi(next()));
    } else if (a == "--out") {
      out = next();
    } else {
      std::cerr << "usage: model_bench [--elements 240,500,1000,2000] [--repeat 3] [--out F.md]\n";
      return 2;
    }
  }

  std::string load = "unknown";
  {
    std::ifstream in("/proc/loadavg");
    std::getline(in, load);
  }
  std::ostringstream md;
  md << "# Rotor-model benchmark\n\n"
     << "Command: `OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 build/benchmarks/model_bench` "
     << "(median of " << repeat << " runs, ms; load average at start: " << load << ").\n\n"
     << "## Scale: N Timoshenko elements, 8 disks, 3 passive supports (one cross coupled)\n\n"
     << "Assemble = FE matrices + the 24 lowest free–free modes (modal damping). Modes = the "
     << "lowest 24 modes (by |λ|) of the full gyroscopic model (8(N+1) states) at p = 0 and at "
     << "p_max = 1000 rad/s: sparse LU of K + σ(C + pG) + σ²M and shift-invert Arnoldi above 100 "
     << "nodes. Target: N = 2000 assembled with its lowest 24 modes in ≤ 2 s.\n\n"
     << "Wall times; the last but one column also gives the process CPU time (the machine may be "
     << "shared).\n\n"
     << "| elements | states | assemble | modes p = 0 | modes p = p_max | assemble + modes "
     << "(wall / CPU) | lowest / 24th |λ| at p_max [rad/s] |\n"
     << "|---|---|---|---|---|---|---|\n";
  std::cout << md.str() << std::flush;
  for (int elements : sizes) {
    const RotorSpec spec = ScaleRotor(elements);
    RotorModel rotor;
    double c_asm = 0.0, c1 = 0.0;
    const double t_asm = MedianMs(
        repeat, [&] { rotor = AssembleRotor(spec); }, &c_asm);
    ModesAtSpeedOptions options;
    options.count = 24;
    options.shapes = false;
    std::vector<RotorMode> modes;
    const double t0 = MedianMs(repeat, [&] { modes = ModesAtSpeed(rotor, 0.0, options); });
    const double t1 = MedianMs(
        repeat, [&] { modes = ModesAtSpeed(rotor, spec.max_speed, options); }, &c1);
    std::ostringstream row;
    row << "| " << elements << " | " << 8 * rotor.nodes << " | " << Fixed(t_asm, 0) << " | "
        << Fixed(t0, 0) << " | " << Fixed(t1, 0) << " | " << Fixed(t_asm + t1, 0) << " / "
        << Fixed(c_asm + c1, 0) << " | " << Fixed(modes.front().frequency, 2) << " / "
        << Fixed(modes.back().frequency, 1) << " |\n";
    std::cout << row.str() << std::flush;
    md << row.str();
  }

  // The shipped industrial-style rotor.
  const std::string path = std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml";
  const RotorSpec spec = LoadRotorSpec(path);
  RotorModel rotor;
  std::ostringstream part;
  part << "\n## model/rotors/amb_compressor.toml (40 nodes, 320 states)\n\n"
       << "| step | ms | result |\n|---|---|---|\n";
  const double t_asm = MedianMs(repeat, [&] { rotor = AssembleRotor(spec); });
  part << "| assemble | " << Fixed(t_asm, 1) << " | mass " << Fixed(rotor.total_mass, 2)
       << " kg, first flexible free-free " << Fixed(rotor.free_free[2], 0) << " rad/s |\n";
  std::vector<RotorMode> modes;
  const double t_modes =
      MedianMs(repeat, [&] { modes = ModesAtSpeed(rotor, spec.max_speed, ModesAtSpeedOptions{}); });
  part << "| 12 modes at p_max | " << Fixed(t_modes, 1) << " | lowest oscillatory ";
  for (const RotorMode& m : modes) {
    if (m.oscillatory) {
      part << Fixed(m.frequency, 0) << " rad/s " << ToString(m.whirl);
      break;
    }
  }
  part << " |\n";
  std::vector<CriticalSpeed> critical;
  const double t_crit = MedianMs(repeat, [&] { critical = ComputeCriticalSpeeds(rotor); });
  part << "| critical speeds (41 speeds, 1x) | " << Fixed(t_crit, 0) << " |";
  for (const CriticalSpeed& c : critical)
    part << " " << Fixed(c.speed, 0) << " (" << ToString(c.whirl) << ")";
  if (critical.empty()) part << " none below p_max";
  part << " |\n";
  CampbellDiagram diagram;
  const LpvPlant full = FullModel(rotor);
  const double t_campbell = MedianMs(repeat, [&] { diagram = ComputeCampbell(full); });
  part << "| Campbell diagram (51 speeds) | " << Fixed(t_campbell, 0) << " | |\n";
  for (auto method : {ReductionMethod::kModal, ReductionMethod::kBalanced}) {
    LpvPlant plant;
    const double t = MedianMs(repeat, [&] { plant = ReduceRotor(rotor, method, 4); });
    part << "| reduce " << ToString(method) << " r = 4 | " << Fixed(t, 1) << " | " << plant.states()
         << " states |\n";
  }
  std::cout << part.str() << std::flush;
  md << part.str();
  gyrosyn::synthesis::WriteFileAtomic(out, md.str());
  std::cerr << "written to " << out << "\n";
  return 0;
}
