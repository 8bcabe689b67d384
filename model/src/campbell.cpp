#include "gyrosyn/model/campbell.h"

#include "dense_eigen.h"
#include "gyrosyn/model/modal_analysis.h"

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
  // Positions of the two planes: x = [q_h (N); q_v (N); q̇_h; q̇_v]. For Im λ < 0 the conjugate
  // pair whirls the same way: use the Im λ > 0 orientation.
  const int N = static_cast<int>(eigenvector.size()) / 4;
  const WhirlMeasure orbit =
      eigenvalue.imag() < 0.0
          ? MeasureWhirl(eigenvector.head(N).conjugate(), eigenvector.segment(N, N).conjugate())
          : MeasureWhirl(eigenvector.head(N), eigenvector.segment(N, N));
  mode.whirl_hv = orbit.whirl_hv;
  mode.whirl_node = orbit.node;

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
        ClassifyWhirl(mode.whirl_hv, options.whirl_threshold, options.spin_hv) == Whirl::kForward
            ? WhirlKind::kForward
            : WhirlKind::kBackward;
  }
  return mode;
}

namespace {

// Eigenpairs of A by shift-invert with σ = −1 s⁻¹ (as ModesAtSpeed), so the low modes stay
// accurate to rounding when stiff supports or tiny masses make ‖A‖ huge; the direct solver if
// A − σI is singular. False when the solver fails.
bool ShiftInvertEigen(const Eigen::MatrixXd& A, Eigen::VectorXcd* values,
                      Eigen::MatrixXcd* vectors) {
  return internal::ShiftInvertEigenpairs(A, -1.0, values, vectors) ||
         internal::DenseEigenpairs(A, values, vectors);
}

}  // namespace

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
  const int nx = full.states(), N = nx / 4;
  // The planes decouple when A has no entries between the h states [q_h, q̇_h] and the v states.
  auto PlanesDecouple = [N](const Eigen::MatrixXd& A) {
    for (int rb = 0; rb < 4; ++rb)
      for (int cb = 0; cb < 4; ++cb)
        if (rb % 2 != cb % 2 && A.block(rb * N, cb * N, N, N).cwiseAbs().maxCoeff() != 0.0) {
          return false;
        }
    return true;
  };
  const int count = options.speeds;
  for (int k = 0; k < count; ++k) {
    const double p = count == 1 ? 0.0 : full.pmax * k / (count - 1);
    diagram.speeds.push_back(p);
    std::vector<CampbellMode> modes;
    auto add = [&](const Eigen::MatrixXd& a, const std::vector<int>& states) {
      Eigen::VectorXcd values;
      Eigen::MatrixXcd vectors;
      if (!ShiftInvertEigen(a, &values, &vectors)) return;
      for (int i = 0; i < values.size(); ++i) {
        const std::complex<double> lambda = values[i];
        if (lambda.imag() < 0.0) continue;  // one of each conjugate pair
        if (options.max_frequency > 0.0 && lambda.imag() > options.max_frequency) continue;
        Eigen::VectorXcd x = Eigen::VectorXcd::Zero(nx);
        for (size_t r = 0; r < states.size(); ++r) x[states[r]] = vectors(r, i);
        modes.push_back(ClassifyMode(lambda, x, options));
      }
    };
    const Eigen::MatrixXd A = full.A(p);
    if (PlanesDecouple(A)) {
      // No gyroscopic or cross coupling at this speed: each plane alone, so that the double
      // frequencies of an isotropic rotor give one planar mode per plane.
      for (int plane : {0, 1}) {
        std::vector<int> states;
        for (int block : {plane, plane + 2})
          for (int i = 0; i < N; ++i) states.push_back(block * N + i);
        Eigen::MatrixXd sub(states.size(), states.size());
        for (size_t r = 0; r < states.size(); ++r)
          for (size_t c = 0; c < states.size(); ++c) sub(r, c) = A(states[r], states[c]);
        add(sub, states);
      }
    } else {
      std::vector<int> all(nx);
      for (int i = 0; i < nx; ++i) all[i] = i;
      add(A, all);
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

std::string CampbellGnuplotScript(const std::string& csv_path, double pmax, double max_frequency,
                                  const std::vector<CampbellMarker>& critical,
                                  const std::vector<int>& orders) {
  std::ostringstream gp;
  gp.precision(10);
  gp << "set datafile separator ','\n"
     << "set title 'Campbell diagram (full model)'\n"
     << "set xlabel 'rotor speed p [rad/s]'\n"
     << "set ylabel 'eigenfrequency Im(lambda) [rad/s]'\n"
     << "set grid\nset key left top\n"
     << "set xrange [0:" << pmax << "]\n";
  if (max_frequency > 0.0) gp << "set yrange [0:" << max_frequency << "]\n";
  if (!critical.empty()) {
    gp << "$critical << EOD\n";
    for (const CampbellMarker& c : critical)
      gp << c.speed << "," << c.frequency << "\n";  // CSV separator
    gp << "EOD\n";
  }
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
        "title 'unstable', \\\n";
  std::vector<int> lines = orders;
  if (std::find(lines.begin(), lines.end(), 1) == lines.end()) lines.insert(lines.begin(), 1);
  for (size_t i = 0; i < lines.size(); ++i) {
    const int k = lines[i];
    gp << "     " << (k == 1 ? "x" : std::to_string(k) + "*x") << " with lines dt "
       << (k == 1 ? 2 : 3) << " lc rgb '#27ae60' title '" << k
       << "x (omega = " << (k == 1 ? "" : std::to_string(k)) << "p)'";
    gp << ((i + 1 < lines.size() || !critical.empty()) ? ", \\\n" : "\n");
  }
  if (!critical.empty()) {
    gp << "     $critical using 1:2 with points pt 4 ps 1.6 lw 2 lc rgb '#8e44ad' "
          "title 'critical speeds'\n";
  }
  return gp.str();
}

}  // namespace gyrosyn::model
