#include "gyrosyn/model/campbell.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gyrosyn::model {

std::string ToString(WhirlKind kind) {
  switch (kind) {
    case WhirlKind::kForward:
      return "forward";
    case WhirlKind::kBackward:
      return "backward";
    case WhirlKind::kPlanar:
      return "planar";
    case WhirlKind::kRigid:
      return "rigid";
    case WhirlKind::kUnstable:
      return "unstable";
  }
  return "unknown";
}

bool CampbellOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (speeds < 1) return fail("speeds must be >= 1");
  if (!(whirl_threshold >= 0.0 && whirl_threshold < 1.0)) {
    return fail("whirl_threshold must be in [0, 1)");
  }
  if (!(max_frequency >= 0.0) || !std::isfinite(max_frequency)) {
    return fail("max_frequency must be finite and >= 0");
  }
  if (spin_hv != 1 && spin_hv != -1) return fail("spin_hv must be +1 or -1");
  return true;
}

CampbellMode ClassifyMode(std::complex<double> eigenvalue, const Eigen::VectorXcd& eigenvector,
                          const CampbellOptions& options) {
  CampbellMode mode;
  mode.eigenvalue = eigenvalue;
  mode.frequency = std::abs(eigenvalue.imag());
  const double magnitude = std::abs(eigenvalue);
  mode.damping_ratio = magnitude > 0.0 ? -eigenvalue.real() / magnitude : 0.0;
  // Positions of the two planes: x = [q_h (N); q_v (N); q̇_h; q̇_v].
  const int N = static_cast<int>(eigenvector.size()) / 4;
  std::complex<double> cross = 0.0;
  double norm = 0.0;
  for (int i = 0; i < N; ++i) {
    const std::complex<double> h = eigenvector[i], v = eigenvector[N + i];
    cross += std::conj(h) * v;
    norm += std::norm(h) + std::norm(v);
  }
  // For Im λ < 0 the conjugate pair whirls the same way: use the Im λ > 0 orientation.
  const double orientation = eigenvalue.imag() < 0.0 ? -1.0 : 1.0;
  mode.whirl_hv = norm > 0.0 ? -2.0 * orientation * cross.imag() / norm : 0.0;

  const double tol = 1e-8 * (1.0 + magnitude);
  if (eigenvalue.real() > tol) {
    mode.kind = WhirlKind::kUnstable;
  } else if (mode.frequency <= tol) {
    mode.kind = WhirlKind::kRigid;
    mode.whirl_hv = 0.0;
  } else if (std::abs(mode.whirl_hv) < options.whirl_threshold) {
    mode.kind = WhirlKind::kPlanar;
  } else {
    mode.kind =
        (mode.whirl_hv > 0.0) == (options.spin_hv > 0) ? WhirlKind::kForward : WhirlKind::kBackward;
  }
  return mode;
}

CampbellDiagram ComputeCampbell(const LpvPlant& full, const CampbellOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("Campbell diagram: " + error);
  if (full.states() % 8 != 0 || (full.method != "full" && !full.method.empty())) {
    throw std::invalid_argument(
        "Campbell diagram: needs the full model (8n states, method "
        "\"full\"), got method \"" +
        full.method + "\" with " + std::to_string(full.states()) + " states");
  }
  CampbellDiagram diagram;
  const int count = options.speeds;
  for (int k = 0; k < count; ++k) {
    const double p = count == 1 ? 0.0 : full.pmax * k / (count - 1);
    diagram.speeds.push_back(p);
    Eigen::EigenSolver<Eigen::MatrixXd> eig(full.A(p), true);
    std::vector<CampbellMode> modes;
    if (eig.info() == Eigen::Success) {
      for (int i = 0; i < eig.eigenvalues().size(); ++i) {
        const std::complex<double> lambda = eig.eigenvalues()[i];
        if (lambda.imag() < 0.0) continue;  // one of each conjugate pair
        if (options.max_frequency > 0.0 && lambda.imag() > options.max_frequency) continue;
        modes.push_back(ClassifyMode(lambda, eig.eigenvectors().col(i), options));
      }
    }
    std::sort(modes.begin(), modes.end(), [](const CampbellMode& a, const CampbellMode& b) {
      if (a.frequency != b.frequency) return a.frequency < b.frequency;
      return a.eigenvalue.real() < b.eigenvalue.real();
    });
    diagram.modes.push_back(std::move(modes));
  }
  return diagram;
}

CampbellDiagram ComputeCampbell(const RotorModel& rotor, const CampbellOptions& options) {
  return ComputeCampbell(FullModel(rotor), options);
}

std::vector<std::string> CampbellCsvHeader() {
  return {"p",        "mode",      "re",      "im", "frequency", "damping_ratio",
          "whirl_hv", "direction", "unstable"};
}

std::vector<std::vector<double>> CampbellCsvRows(const CampbellDiagram& diagram) {
  std::vector<std::vector<double>> rows;
  for (size_t k = 0; k < diagram.speeds.size(); ++k) {
    int index = 0;
    for (const CampbellMode& m : diagram.modes[k]) {
      double direction = 0.0;
      if (m.kind == WhirlKind::kForward) direction = 1.0;
      if (m.kind == WhirlKind::kBackward) direction = -1.0;
      if (m.kind == WhirlKind::kUnstable && m.frequency > 0.0) {
        direction = 0.0;  // unstable modes are flagged separately
      }
      rows.push_back({diagram.speeds[k], static_cast<double>(index++), m.eigenvalue.real(),
                      m.eigenvalue.imag(), m.frequency, m.damping_ratio, m.whirl_hv, direction,
                      m.kind == WhirlKind::kUnstable ? 1.0 : 0.0});
    }
  }
  return rows;
}

std::string CampbellGnuplotScript(const std::string& csv_path, double pmax, double max_frequency) {
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set title 'Campbell diagram (full model)'\n"
     << "set xlabel 'rotor speed p [rad/s]'\n"
     << "set ylabel 'eigenfrequency Im(lambda) [rad/s]'\n"
     << "set grid\nset key left top\n"
     << "set xrange [0:" << pmax << "]\n";
  if (max_frequency > 0.0) gp << "set yrange [0:" << max_frequency << "]\n";
  const std::string file = "'" + csv_path + "' skip 1";
  gp << "plot " << file
     << " using 1:(($8 > 0 && $9 == 0) ? $5 : 1/0) with points pt 7 ps 0.6 lc rgb '#c0392b' "
        "title 'forward', \\\n"
     << "     " << file
     << " using 1:(($8 < 0 && $9 == 0) ? $5 : 1/0) with points pt 7 ps 0.6 lc rgb '#2e86c1' "
        "title 'backward', \\\n"
     << "     " << file
     << " using 1:(($8 == 0 && $9 == 0 && $5 > 0) ? $5 : 1/0) with points pt 6 ps 0.6 "
        "lc rgb '#7f8c8d' title 'planar', \\\n"
     << "     " << file
     << " using 1:($9 > 0 ? $5 : 1/0) with points pt 2 ps 0.8 lc rgb '#000000' "
        "title 'unstable', \\\n"
     << "     x with lines dt 2 lc rgb '#27ae60' title '1x (omega = p)'\n";
  return gp.str();
}

}  // namespace gyrosyn::model
