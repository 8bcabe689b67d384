// --certify: refine the synthesis grid where the dense LMI check fails
// (docs/synthesis.md#verification).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {
namespace {

// True when p is (numerically) already a synthesis speed.
bool AlreadyInGrid(double p, const std::vector<double>& grid, double pmax) {
  for (double q : grid) {
    if (std::abs(p - q) <= 1e-9 * std::max(1.0, pmax)) return true;
  }
  return false;
}

}  // namespace

CertifiedSynthesis SynthesiseCertified(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                       int max_rounds, const VerificationOptions& vopts,
                                       const LyapunovSolution* warm_start) {
  CertifiedSynthesis out;
  out.options = opts;
  const std::vector<double> dense =
      DenseVerificationSpeeds(plant.pmax, opts.grid_points, vopts.density);
  out.result = SynthesiseGainScheduled(plant, out.options, warm_start);
  while (true) {
    out.total_seconds += out.result.solver.seconds;
    out.total_iterations += out.result.solver.iterations;
    if (!out.result.ok()) {
      std::ostringstream s;
      s << "synthesis failed after " << out.rounds
        << " refinement round(s): " << out.result.status.message();
      out.message = s.str();
      return out;
    }
    out.scan = ScanLmis(plant, out.options, out.result.solution, dense, vopts);
    if (out.scan.cancelled) {
      out.cancelled = true;
      out.message = "cancelled";
      return out;
    }
    if (out.scan.ok()) {
      out.certified = true;
      std::ostringstream s;
      s << "certified on " << dense.size() << " dense speeds after " << out.rounds
        << " refinement round(s)";
      if (!out.added_speeds.empty()) s << " (" << out.added_speeds.size() << " speeds added)";
      out.message = s.str();
      return out;
    }
    std::vector<double> grid = out.result.speeds;
    std::vector<double> added;
    for (double p : out.scan.violation_minima) {
      if (!AlreadyInGrid(p, grid, plant.pmax)) added.push_back(p);
    }
    if (out.rounds >= max_rounds || added.empty()) {
      std::ostringstream s;
      s << "limit reached: LMIs still violated at " << out.scan.violation_speeds.size()
        << " dense speed(s) (min eigenvalue " << out.scan.min_eig << ") after " << out.rounds
        << " refinement round(s)";
      if (added.empty() && out.rounds < max_rounds) s << "; violations sit on grid points";
      out.message = s.str();
      return out;
    }
    for (double p : added) {
      out.options.extra_speeds.push_back(p);
      out.added_speeds.push_back(p);
    }
    std::sort(out.options.extra_speeds.begin(), out.options.extra_speeds.end());
    ++out.rounds;
    const LyapunovSolution warm = out.result.solution;
    out.result = SynthesiseGainScheduled(plant, out.options, &warm);
  }
}

}  // namespace gyrosyn::synthesis
