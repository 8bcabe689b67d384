// Reduction benchmark (issue 2, the paper's Fig. 3 claim): the proposed speed-independent plane
// reductions (modal, balanced, coprime; r modes per plane → 4r states) against the conventional
// reduction of the full gyroscopic model frozen at one speed (ReduceConventional at p = 628 rad/s,
// same state count), on the MBC500 stand-in. Band error = max_ω |H − H_r| / max_ω |H| over 10–2000
// rad/s of the left horizontal current → left horizontal sensor response, at p = 0, 628 and 1571
// rad/s.
//
//   reduction_bench [--orders 2,3,4,5,6] [--repeat 5] [--out benchmarks/results/reduction.md]
//
// Prints a markdown table and writes it (atomically) to --out.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/model/bode.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"

namespace {

using gyrosyn::model::LpvPlant;

std::vector<int> ParseInts(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(std::stoi(item));
  }
  return out;
}

std::string Sci(double v) {
  std::ostringstream s;
  s << std::setprecision(2) << std::scientific << v;
  return s.str();
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// Median wall time in milliseconds of `repeat` calls of f (which returns the plant).
template <typename F>
double MedianMs(int repeat, F&& f, LpvPlant* plant) {
  std::vector<double> t;
  for (int k = 0; k < repeat; ++k) {
    const auto begin = std::chrono::steady_clock::now();
    *plant = f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin)
                    .count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> orders = {2, 3, 4, 5, 6};
  int repeat = 5;
  std::string out = std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/results/reduction.md";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "reduction_bench: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--orders") {
      orders = ParseInts(next());
    } else if (a == "--repeat") {
      repeat = std::max(1, std::stoi(next()));
    } else if (a == "--out") {
      out = next();
    } else {
      std::cerr << "usage: reduction_bench [--orders 2,3,4,5,6] [--repeat 5] [--out F.md]\n";
      return a == "--help" ? 0 : 2;
    }
  }

  const gyrosyn::model::RotorSpec spec = gyrosyn::model::DefaultRotorSpec();
  const gyrosyn::model::RotorModel rotor = gyrosyn::model::AssembleRotor(spec);
  const LpvPlant full = gyrosyn::model::FullModel(rotor);
  const std::vector<double> speeds = {0.0, 628.0, 1571.0};
  const int max_r = rotor.dofs_per_plane;

  std::ostringstream table;
  table << "| r | states | reduction | ms (median of " << repeat
        << ") | band error p = 0 | p = 628 | p = 1571 |\n"
        << "|---|---|---|---|---|---|---|\n";
  for (int r : orders) {
    if (r < 1 || r > max_r) {
      std::cerr << "reduction_bench: skipping r = " << r << " (rotor has " << max_r
                << " modes per plane)\n";
      continue;
    }
    struct Case {
      std::string name;
      std::function<LpvPlant()> reduce;
    };
    const std::vector<Case> cases = {
        {"modal", [&] { return ReduceRotor(rotor, gyrosyn::model::ReductionMethod::kModal, r); }},
        {"balanced",
         [&] { return ReduceRotor(rotor, gyrosyn::model::ReductionMethod::kBalanced, r); }},
        {"coprime",
         [&] { return ReduceRotor(rotor, gyrosyn::model::ReductionMethod::kCoprime, r); }},
        {"conventional (p = 628)",
         [&] { return gyrosyn::model::ReduceConventional(rotor, 628.0, 4 * r); }},
    };
    for (const Case& c : cases) {
      LpvPlant plant;
      double ms = 0.0;
      try {
        ms = MedianMs(repeat, c.reduce, &plant);
      } catch (const std::exception& e) {
        table << "| " << r << " | " << 4 * r << " | " << c.name << " | – | failed: " << e.what()
              << " | | |\n";
        continue;
      }
      table << "| " << r << " | " << plant.states() << " | " << c.name << " | " << Fixed(ms, 2);
      for (double p : speeds) {
        const gyrosyn::model::BodeComparison cmp = gyrosyn::model::CompareBode(full, {plant}, p);
        table << " | " << Sci(cmp.curves.at(1).band_error);
      }
      table << " |\n";
    }
  }

  std::ostringstream doc;
  doc << "# Reduction benchmark\n\n"
      << "MBC500 stand-in (compiled-in rotor, full model " << full.states()
      << " states). Band error = max_ω |H − H_r| / max_ω |H| over 10–2000 rad/s, left horizontal "
         "current → left horizontal sensor (the paper's Fig. 3 channel). The proposed reductions "
         "are speed independent (one model for every p); the conventional one reduces the full "
         "gyroscopic model frozen at p = 628 rad/s to the same number of states and is used at "
         "every p.\n\n"
      << "Command: `build/benchmarks/reduction_bench` (part of `benchmarks/run_all.sh`). The "
         "ms column is the wall time of one reduction.\n\n"
      << table.str();
  std::cout << doc.str();
  gyrosyn::synthesis::WriteFileAtomic(out, doc.str());
  std::cerr << "wrote " << out << "\n";
  return 0;
}
