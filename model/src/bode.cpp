#include "gyrosyn/model/bode.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gyrosyn::model {

std::vector<double> LogFrequencyGrid(double lo, double hi, int points) {
  if (!(lo > 0.0) || !(hi > lo) || !std::isfinite(hi) || points < 2) {
    throw std::invalid_argument("frequency grid [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "] with " + std::to_string(points) +
                                " points: need 0 < lo < hi and points >= 2");
  }
  std::vector<double> omega(points);
  const double a = std::log10(lo), b = std::log10(hi);
  for (int k = 0; k < points; ++k) omega[k] = std::pow(10.0, a + (b - a) * k / (points - 1));
  omega.front() = lo;
  omega.back() = hi;
  return omega;
}

std::vector<std::complex<double>> PlantFrequencyResponse(const LpvPlant& plant, double p,
                                                         int output, int input,
                                                         const std::vector<double>& omega) {
  if (input < 0 || input >= plant.inputs() || output < 0 || output >= plant.outputs()) {
    throw std::invalid_argument("frequency response of the " + plant.method + " plant: input " +
                                std::to_string(input) + " / output " + std::to_string(output) +
                                " out of range (" + std::to_string(plant.inputs()) + " inputs, " +
                                std::to_string(plant.outputs()) + " outputs)");
  }
  const int n = plant.states();
  const Eigen::MatrixXcd A = plant.A(p).cast<std::complex<double>>();
  const Eigen::VectorXcd b = plant.B.col(input).cast<std::complex<double>>();
  const Eigen::RowVectorXcd c = plant.C.row(output).cast<std::complex<double>>();
  std::vector<std::complex<double>> h(omega.size());
  Eigen::MatrixXcd m(n, n);
  for (std::size_t k = 0; k < omega.size(); ++k) {
    m = -A;
    m.diagonal().array() += std::complex<double>(0.0, omega[k]);
    h[k] = (c * m.partialPivLu().solve(b))(0);
  }
  return h;
}

double BandError(const std::vector<std::complex<double>>& full,
                 const std::vector<std::complex<double>>& reduced) {
  if (full.size() != reduced.size() || full.empty()) {
    throw std::invalid_argument("BandError: responses of different or zero length");
  }
  double err = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < full.size(); ++k) {
    err = std::max(err, std::abs(full[k] - reduced[k]));
    peak = std::max(peak, std::abs(full[k]));
  }
  return peak > 0.0 ? err / peak : err;
}

BodeComparison CompareBode(const LpvPlant& full, const std::vector<LpvPlant>& reduced, double p,
                           const BodeOptions& options) {
  if (!std::isfinite(p) || p < 0.0) {
    throw std::invalid_argument("Bode speed " + std::to_string(p) +
                                " rad/s: must be finite and >= 0");
  }
  BodeComparison out;
  out.p = p;
  out.omega = LogFrequencyGrid(options.omega_min, options.omega_max, options.points);
  const std::vector<double> band =
      LogFrequencyGrid(options.band_min, options.band_max, options.band_points);
  const auto full_band = PlantFrequencyResponse(full, p, options.output, options.input, band);

  BodeCurve fc;
  fc.name = full.method;
  fc.states = full.states();
  fc.response = PlantFrequencyResponse(full, p, options.output, options.input, out.omega);
  out.curves.push_back(std::move(fc));
  for (const LpvPlant& plant : reduced) {
    BodeCurve c;
    c.name = plant.method;
    c.states = plant.states();
    c.response = PlantFrequencyResponse(plant, p, options.output, options.input, out.omega);
    c.band_error =
        BandError(full_band, PlantFrequencyResponse(plant, p, options.output, options.input, band));
    out.curves.push_back(std::move(c));
  }
  return out;
}

}  // namespace gyrosyn::model
