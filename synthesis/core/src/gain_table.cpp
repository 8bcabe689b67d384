#include "gyrosyn/synthesis/gain_table.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/synthesis/lq.h"

namespace gyrosyn::synthesis {
namespace {

[[noreturn]] void Fail(const std::string& source, const std::string& key, const std::string& rule) {
  throw std::invalid_argument(source + ": key '" + key + "': " + rule);
}

std::string Shape(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "×" + std::to_string(m.cols());
}

void CheckShape(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols,
                const std::string& source, const std::string& key) {
  if (m.rows() != rows || m.cols() != cols) {
    Fail(source, key,
         "expected a " + std::to_string(rows) + "×" + std::to_string(cols) + " matrix, got " +
             Shape(m));
  }
  if (!m.allFinite()) Fail(source, key, "must contain only finite numbers");
}

}  // namespace

Eigen::MatrixXd InterpolateLinear(const std::vector<double>& speeds,
                                  const std::vector<Eigen::MatrixXd>& values, double p) {
  assert(!speeds.empty() && speeds.size() == values.size());
  const size_t n = speeds.size();
  if (n == 1 || p <= speeds.front()) return values.front();
  if (p >= speeds.back()) return values.back();
  // First k with speeds[k+1] ≥ p; at p == speeds[k+1] the weight t is exactly 1.
  const size_t k =
      static_cast<size_t>(std::lower_bound(speeds.begin(), speeds.end(), p) - speeds.begin()) - 1;
  const double t = (p - speeds[k]) / (speeds[k + 1] - speeds[k]);
  if (t == 1.0) return values[k + 1];
  return (1.0 - t) * values[k] + t * values[k + 1];
}

Eigen::MatrixXd GainTable::GainAt(double p) const { return InterpolateLinear(speeds, K, p); }
Eigen::MatrixXd GainTable::ObserverGainAt(double p) const {
  return InterpolateLinear(speeds, L, p);
}

void GainTable::Validate(const std::string& source) const {
  const int n = plant.states();
  const int nu = plant.inputs();
  const int ny = plant.outputs();
  if (n <= 0 || nu <= 0 || ny <= 0) Fail(source, "plant", "empty plant");
  CheckShape(plant.A0, n, n, source, "plant.A0");
  CheckShape(plant.A1, n, n, source, "plant.A1");
  CheckShape(plant.B, n, nu, source, "plant.B");
  CheckShape(plant.C, ny, n, source, "plant.C");
  if (plant.Cv.size() != 0) CheckShape(plant.Cv, ny, n, source, "plant.Cv");
  if (!(plant.pmax > 0.0) || !std::isfinite(plant.pmax)) Fail(source, "plant.pmax", "must be > 0");
  if (!(plant.ki > 0.0) || !std::isfinite(plant.ki)) Fail(source, "plant.ki", "must be > 0");
  if (plant.state_scale.size() != 0 && plant.state_scale.size() != n) {
    Fail(source, "plant.state_scale", "expected " + std::to_string(n) + " entries");
  }
  if (speeds.size() < 2) Fail(source, "schedule", "needs at least 2 rows");
  if (K.size() != speeds.size() || L.size() != speeds.size()) {
    Fail(source, "schedule", "K, L and p must have one entry per row");
  }
  for (size_t k = 0; k < speeds.size(); ++k) {
    const std::string row = "schedule[" + std::to_string(k) + "]";
    if (!std::isfinite(speeds[k]) || speeds[k] < 0.0 || speeds[k] > plant.pmax * (1 + 1e-12)) {
      Fail(source, row + ".p", "must lie in [0, pmax]");
    }
    if (k > 0 && !(speeds[k] > speeds[k - 1])) Fail(source, row + ".p", "must be ascending");
    CheckShape(K[k], nu, n, source, row + ".K");
    CheckShape(L[k], n, ny, source, row + ".L");
  }
  if (!std::isfinite(gamma)) Fail(source, "gamma", "must be finite");
  if (lq.K.size() != 0) CheckShape(lq.K, nu, n, source, "lq.K");
  if (lq.L.size() != 0) CheckShape(lq.L, n, ny, source, "lq.L");
  if (solution.X0.size() != 0) {
    CheckShape(solution.X0, n, n, source, "lyapunov_solution.X0");
    CheckShape(solution.XP, n, n, source, "lyapunov_solution.XP");
    CheckShape(solution.Y0, nu, n, source, "lyapunov_solution.Y0");
    CheckShape(solution.YP, nu, n, source, "lyapunov_solution.YP");
    if (solution.Z.rows() != solution.Z.cols() || !solution.Z.allFinite()) {
      Fail(source, "lyapunov_solution.Z",
           "must be a finite square matrix, got " + Shape(solution.Z));
    }
  }
}

bool RefineOutputGrid(int points, GainTable* table, std::string* message) {
  assert(points >= 2);
  const double pmax = table->plant.pmax;
  std::vector<double> speeds;
  std::vector<Eigen::MatrixXd> K, L;
  for (int k = 0; k < points; ++k) {
    const double p = k == points - 1 ? pmax : pmax * k / (points - 1);
    const ObserverDesign obs = DesignObserver(table->plant, table->options.weights, p);
    if (!obs.ok()) {
      if (message) *message = obs.status.message();
      return false;
    }
    speeds.push_back(p);
    K.push_back(table->solution.Gain(p, pmax));
    L.push_back(obs.L);
  }
  table->speeds = std::move(speeds);
  table->K = std::move(K);
  table->L = std::move(L);
  return true;
}

}  // namespace gyrosyn::synthesis
