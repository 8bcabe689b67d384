// Frequency responses of LPV plants frozen at one speed, and the band error used to compare
// reduced models with the full one (the paper's Fig. 3: left horizontal current → left horizontal
// sensor). Pointwise relative errors blow up at antiresonances; the band error
//   max_ω |H(jω) − H_r(jω)| / max_ω |H(jω)|,  ω ∈ [band_min, band_max]
// does not.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "gyrosyn/model/lpv_plant.h"

namespace gyrosyn::model {

/// `points` ≥ 2 frequencies logarithmically spaced in [lo, hi] rad/s, both ends included.
std::vector<double> LogFrequencyGrid(double lo, double hi, int points);

/// H(jω) = C (jωI − A(p))⁻¹ B of the plant frozen at speed p (rad/s), one output/input pair.
std::vector<std::complex<double>> PlantFrequencyResponse(const LpvPlant& plant, double p,
                                                         int output, int input,
                                                         const std::vector<double>& omega);

/// max |full − reduced| / max |full| over the common grid (same length required).
double BandError(const std::vector<std::complex<double>>& full,
                 const std::vector<std::complex<double>>& reduced);

struct BodeOptions {
  double omega_min = 10.0;   ///< rad/s, plotted grid
  double omega_max = 1e4;    ///< rad/s
  int points = 500;          ///< plotted grid size
  double band_min = 10.0;    ///< rad/s, band of the error measure
  double band_max = 2000.0;  ///< rad/s
  int band_points = 6000;    ///< dense log grid: resolves peaks of ζ = 0.005 modes (< 0.1 %)
  int input = 0;             ///< left horizontal current
  int output = 0;            ///< left horizontal sensor
};

struct BodeCurve {
  std::string name;  ///< plant.method ("full", "modal", ...)
  int states = 0;
  std::vector<std::complex<double>> response;  ///< on BodeComparison::omega
  double band_error = 0.0;                     ///< 0 for the full model itself
};

struct BodeComparison {
  double p = 0.0;                 ///< rad/s
  std::vector<double> omega;      ///< rad/s, the plotted grid
  std::vector<BodeCurve> curves;  ///< full model first, then the reduced plants in order
};

/// Frequency responses of `full` and each of `reduced` at speed p, with band errors computed on a
/// dense grid of the band. Throws std::invalid_argument for inconsistent options or plants.
BodeComparison CompareBode(const LpvPlant& full, const std::vector<LpvPlant>& reduced, double p,
                           const BodeOptions& options = {});

}  // namespace gyrosyn::model
