#include "gyrosyn/synthesis/iso14839.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace gyrosyn::synthesis {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;
/// Below this reciprocal condition number of the eigenvector matrix the modal form is not
/// trusted and every frequency is evaluated by a direct solve.
constexpr double kModalRcond = 1e-9;

/// λ(ω): jω, or e^{jωTs} for a sampled loop.
Complex LambdaOf(double sample_time, double omega) {
  if (sample_time > 0.0) return std::polar(1.0, omega * sample_time);
  return {0.0, omega};
}

/// S(λ) = I + C (λI − A)⁻¹ B by the Hessenberg method (Laub 1981, as SLICOT TB05AD): A = Q H Qᵀ
/// once, then each frequency solves (λI − H) X = QᵀB by Gaussian elimination with partial
/// pivoting between adjacent rows, O(m² nu) instead of a complex LU's O(m³).
class DirectSensitivity {
 public:
  explicit DirectSensitivity(const SensitivityLoop& loop) : sample_time_(loop.sample_time) {
    const Eigen::Index m = loop.A.rows();
    if (m == 0) {
      qtb_ = loop.B;
      cq_ = loop.C;
      h_.resize(0, 0);
      return;
    }
    Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(loop.A);
    h_ = hd.matrixH();
    const Eigen::MatrixXd q = hd.matrixQ();
    qtb_ = q.transpose() * loop.B;
    cq_ = loop.C * q;
  }

  Eigen::MatrixXcd At(double omega) const {
    const Complex lambda = LambdaOf(sample_time_, omega);
    const Eigen::Index m = h_.rows(), nu = qtb_.cols();
    // Row-major so that the row operations of the elimination run along contiguous memory.
    Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(m, m + nu);
    M.leftCols(m) = -h_.cast<Complex>();
    M.leftCols(m).diagonal().array() += lambda;
    M.rightCols(nu) = qtb_.cast<Complex>();
    for (Eigen::Index k = 0; k + 1 < m; ++k) {
      if (std::norm(M(k + 1, k)) > std::norm(M(k, k))) M.row(k).swap(M.row(k + 1));
      if (M(k + 1, k) == 0.0) continue;
      const Complex l = M(k + 1, k) / M(k, k);
      M.row(k + 1).tail(m + nu - k - 1) -= l * M.row(k).tail(m + nu - k - 1);
      M(k + 1, k) = 0.0;
    }
    Eigen::MatrixXcd X = M.rightCols(nu);
    for (Eigen::Index k = m - 1; k >= 0; --k) {
      for (Eigen::Index j = k + 1; j < m; ++j) X.row(k) -= M(k, j) * X.row(j);
      X.row(k) /= M(k, k);
    }
    Eigen::MatrixXcd S = cq_.cast<Complex>() * X;
    S.diagonal().array() += 1.0;
    return S;
  }

 private:
  double sample_time_;
  Eigen::MatrixXd h_, qtb_, cq_;
};

/// Evaluates |S_jj| at λ(ω), modal when the eigenvectors are well conditioned.
class SensitivityEvaluator {
 public:
  explicit SensitivityEvaluator(const SensitivityLoop& loop) : loop_(loop), exact_(loop) {
    const int m = static_cast<int>(loop.A.rows());
    const int nu = loop.inputs();
    Eigen::EigenSolver<Eigen::MatrixXd> es(loop.A, true);
    if (es.info() != Eigen::Success) {
      direct_ = true;
      eig_ok_ = false;
      return;
    }
    // Real arithmetic throughout: A P = P D with D block diagonal (a 2×2 block [[u, v], [−v, u]]
    // for the pair u ± iv, whose eigenvectors are P_j ± i P_{j+1}); then the rows of V⁻¹ for
    // the pair are ½(q_j ∓ i q_{j+1}), q the rows of P⁻¹, and one real LU replaces a complex one.
    // The columns are scaled to unit eigenvectors (as eigenvectors() does; the residues do not
    // depend on it, the condition estimate below does).
    Eigen::MatrixXd P = es.pseudoEigenvectors();
    const Eigen::MatrixXd D = es.pseudoEigenvalueMatrix();
    poles_.resize(m);
    for (int i = 0; i < m; ++i) {
      if (i + 1 < m && D(i + 1, i) != 0.0) {
        poles_(i) = Complex(D(i, i), D(i, i + 1));
        poles_(i + 1) = std::conj(poles_(i));
        const double norm = P.middleCols(i, 2).norm();
        if (norm > 0.0) P.middleCols(i, 2) /= norm;
        ++i;
      } else {
        poles_(i) = D(i, i);
        const double norm = P.col(i).norm();
        if (norm > 0.0) P.col(i) /= norm;
      }
    }
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(P);
    const double rcond = lu.rcond();
    if (!(rcond > kModalRcond)) {
      direct_ = true;
      return;
    }
    const Eigen::MatrixXd W = lu.solve(loop.B);  // P⁻¹ B (m×nu)
    const Eigen::MatrixXd CP = loop.C * P;       // (nu×m)
    residues_.resize(m, nu);
    for (int i = 0; i < m; ++i) {
      if (poles_(i).imag() != 0.0 && i + 1 < m) {
        for (int j = 0; j < nu; ++j) {
          const Complex r = 0.5 * Complex(CP(j, i), CP(j, i + 1)) * Complex(W(i, j), -W(i + 1, j));
          residues_(i, j) = r;
          residues_(i + 1, j) = std::conj(r);
        }
        ++i;
      } else {
        for (int j = 0; j < nu; ++j) residues_(i, j) = CP(j, i) * W(i, j);
      }
    }
  }

  bool eig_ok() const { return eig_ok_; }
  bool direct() const { return direct_; }
  const Eigen::VectorXcd& poles() const { return poles_; }

  double Axis(int j, double omega) {
    ++evaluations_;
    if (direct_) return std::abs(exact_.At(omega)(j, j));
    Reciprocals(omega);
    const Complex s = 1.0 + (residues_.col(j).array() * recip_.array()).sum();
    return std::sqrt(std::norm(s));
  }
  Eigen::VectorXd All(double omega) {
    const int nu = loop_.inputs();
    Eigen::VectorXd v(nu);
    ++evaluations_;
    if (direct_) {
      const Eigen::MatrixXcd S = exact_.At(omega);
      for (int j = 0; j < nu; ++j) v(j) = std::abs(S(j, j));
      return v;
    }
    // One reciprocal per pole serves every axis: S_jj = 1 + Σ_i r_ij / (λ − λ_i).
    Reciprocals(omega);
    s_.noalias() = residues_.transpose() * recip_;
    for (int j = 0; j < nu; ++j) v(j) = std::sqrt(std::norm(1.0 + s_(j)));
    return v;
  }
  int evaluations() const { return evaluations_; }
  /// S by the Hessenberg solve (the reported peak values; the modal form only locates them).
  const DirectSensitivity& exact() const { return exact_; }

 private:
  const SensitivityLoop& loop_;
  DirectSensitivity exact_;
  bool direct_ = false;
  bool eig_ok_ = true;
  /// recip_(i) = 1 / (λ(ω) − λ_i), by conj(d)/|d|² (d ≠ 0: the loop is stable, so no pole
  /// lies on the imaginary axis or the unit circle where λ(ω) runs; std::complex division
  /// would call the overflow-guarded __divdc3, the bulk of the check's time).
  void Reciprocals(double omega) {
    const Complex lambda = LambdaOf(loop_.sample_time, omega);
    recip_.resize(poles_.size());
    for (Eigen::Index i = 0; i < poles_.size(); ++i) {
      const double re = lambda.real() - poles_(i).real();
      const double im = lambda.imag() - poles_(i).imag();
      const double inv = 1.0 / (re * re + im * im);
      recip_(i) = Complex(re * inv, -im * inv);
    }
  }

  Eigen::VectorXcd poles_;
  Eigen::MatrixXcd residues_;
  Eigen::VectorXcd recip_;
  Eigen::VectorXcd s_;
  int evaluations_ = 0;
};

std::vector<double> FrequencyGrid(const SensitivityLoop& loop, const Eigen::VectorXcd& poles,
                                  int points_per_decade) {
  const bool sampled = loop.sample_time > 0.0;
  std::vector<double> freq, damp;
  double smallest = std::numeric_limits<double>::infinity(), largest = 0.0;
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    Complex s = poles(i);
    if (sampled) {
      if (std::abs(s) == 0.0) continue;
      s = std::log(s) / loop.sample_time;
    }
    const double mag = std::abs(s);
    if (mag > 0.0) {
      smallest = std::min(smallest, mag);
      largest = std::max(largest, mag);
    }
    if (std::abs(s.imag()) > 0.0) {
      freq.push_back(std::abs(s.imag()));
      damp.push_back(std::abs(s.real()));
    }
  }
  if (!std::isfinite(smallest)) smallest = largest = 1.0;
  double hi = sampled ? kPi / loop.sample_time : 10.0 * largest;
  double lo = std::max(1e-2 * smallest, 1e-9 * hi);
  if (!(lo < hi)) lo = 1e-4 * hi;
  std::vector<double> grid;
  const double decades = std::log10(hi / lo);
  const int n = std::max(2, static_cast<int>(std::ceil(decades * points_per_decade)) + 1);
  for (int k = 0; k < n; ++k) grid.push_back(lo * std::pow(10.0, decades * k / (n - 1)));
  grid.back() = hi;
  static const double offsets[] = {0.0, 0.25, -0.25, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 3.0, -3.0};
  for (size_t i = 0; i < freq.size(); ++i) {
    const double beta = std::max(damp[i], 1e-12 * freq[i]);
    for (double o : offsets) {
      const double w = freq[i] + o * beta;
      if (w > lo && w < hi) grid.push_back(w);
    }
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  return grid;
}

}  // namespace

std::string ToString(IsoZone zone) {
  switch (zone) {
    case IsoZone::kA:
      return "A";
    case IsoZone::kB:
      return "B";
    case IsoZone::kC:
      return "C";
    case IsoZone::kD:
      break;
  }
  return "D";
}

IsoZone ParseIsoZone(const std::string& name) {
  for (IsoZone z : {IsoZone::kA, IsoZone::kB, IsoZone::kC, IsoZone::kD}) {
    if (ToString(z) == name) return z;
  }
  throw std::invalid_argument("must be one of 'A', 'B', 'C' or 'D', got '" + name + "'");
}

IsoZone IsoZoneOf(double peak) {
  if (!(peak < kIsoZoneLimits[2])) return IsoZone::kD;
  if (peak < kIsoZoneLimits[0]) return IsoZone::kA;
  if (peak < kIsoZoneLimits[1]) return IsoZone::kB;
  return IsoZone::kC;
}

std::string AxisName(int axis, int inputs) {
  const int nb = std::max(1, inputs / 2);
  return (axis < nb ? "h" : "v") + std::to_string(axis % nb + 1);
}

SensitivityLoop ObserverSensitivityLoop(const Eigen::MatrixXd& closed_loop,
                                        const Eigen::MatrixXd& truth_B, const Eigen::MatrixXd& K) {
  const Eigen::Index nt = truth_B.rows();
  const Eigen::Index nr = K.cols();
  const Eigen::Index nu = truth_B.cols();
  assert(closed_loop.rows() == nt + nr && K.rows() == nu);
  SensitivityLoop loop;
  loop.A = closed_loop;
  loop.B = Eigen::MatrixXd::Zero(nt + nr, nu);
  loop.B.topRows(nt) = truth_B;
  loop.C = Eigen::MatrixXd::Zero(nu, nt + nr);
  loop.C.rightCols(nr) = K;
  return loop;
}

Eigen::MatrixXcd SensitivityAt(const SensitivityLoop& loop, double omega) {
  return DirectSensitivity(loop).At(omega);
}

std::vector<double> SensitivityMagnitude(const SensitivityLoop& loop, int axis,
                                         const std::vector<double>& omegas) {
  const DirectSensitivity direct(loop);
  std::vector<double> out;
  out.reserve(omegas.size());
  for (double w : omegas) out.push_back(std::abs(direct.At(w)(axis, axis)));
  return out;
}

SensitivityPeaks SensitivityPeak(const SensitivityLoop& loop,
                                 const SensitivityPeakOptions& options) {
  const int nu = loop.inputs();
  SensitivityPeaks out;
  out.axes.assign(nu, AxisPeak{});
  SensitivityEvaluator eval(loop);
  out.direct = eval.direct();
  if (!eval.eig_ok()) {
    out.stable = false;
    out.peak = std::numeric_limits<double>::infinity();
    return out;
  }
  const Eigen::VectorXcd& poles = eval.poles();
  out.pole_bound = loop.sample_time > 0.0 ? poles.cwiseAbs().maxCoeff() : poles.real().maxCoeff();
  out.stable = loop.sample_time > 0.0 ? out.pole_bound < 1.0 : out.pole_bound < 0.0;
  if (!out.stable) {
    // ISO 14839-3 judges stable loops; an unstable one is beyond zone D.
    out.peak = std::numeric_limits<double>::infinity();
    for (auto& a : out.axes) a.peak = out.peak;
    return out;
  }
  const std::vector<double> grid = FrequencyGrid(loop, poles, options.points_per_decade);
  const size_t n = grid.size();
  Eigen::MatrixXd values(n, nu);
  for (size_t k = 0; k < n; ++k) values.row(k) = eval.All(grid[k]).transpose();

  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int j = 0; j < nu; ++j) {
    const double axis_max = values.col(j).maxCoeff();
    std::vector<std::pair<double, size_t>> maxima;
    for (size_t k = 0; k < n; ++k) {
      const double v = values(k, j);
      const bool left = k == 0 || v >= values(k - 1, j);
      const bool right = k + 1 == n || v >= values(k + 1, j);
      if (left && right && v >= 0.5 * axis_max) maxima.push_back({v, k});
    }
    std::sort(maxima.begin(), maxima.end(), [](auto& a, auto& b) { return a.first > b.first; });
    if (maxima.size() > size_t(options.refined_maxima)) maxima.resize(options.refined_maxima);
    double best = values(0, j), best_w = grid[0];
    for (size_t k = 0; k < n; ++k) {
      if (values(k, j) > best) {
        best = values(k, j);
        best_w = grid[k];
      }
    }
    for (const auto& [v, k] : maxima) {
      double a = grid[k == 0 ? 0 : k - 1], b = grid[k + 1 == n ? n - 1 : k + 1];
      double x1 = b - golden * (b - a), x2 = a + golden * (b - a);
      double f1 = eval.Axis(j, x1), f2 = eval.Axis(j, x2);
      for (int it = 0; it < options.refine_iterations && b - a > 1e-13 * b; ++it) {
        if (f1 > f2) {
          b = x2;
          x2 = x1;
          f2 = f1;
          x1 = b - golden * (b - a);
          f1 = eval.Axis(j, x1);
        } else {
          a = x1;
          x1 = x2;
          f1 = f2;
          x2 = a + golden * (b - a);
          f2 = eval.Axis(j, x2);
        }
      }
      const double w = f1 > f2 ? x1 : x2;
      const double f = std::max(f1, f2);
      if (f > best) {
        best = f;
        best_w = w;
      }
    }
    // The reported value by a direct solve (the modal form only located it).
    const double direct = std::abs(eval.exact().At(best_w)(j, j));
    ++out.evaluations;
    out.axes[j] = {direct, best_w};
    if (j == 0 || direct > out.peak) {
      out.peak = direct;
      out.worst_axis = j;
      out.frequency = best_w;
    }
  }
  out.evaluations += eval.evaluations();
  return out;
}

void IsoMargin::Add(double p, const SensitivityPeaks& peaks) {
  IsoSpeedMargin m;
  m.p = p;
  m.peak = peaks.peak;
  m.axis = peaks.worst_axis;
  m.frequency = peaks.frequency;
  if (!checked || !(m.peak <= peak)) {
    peak = m.peak;
    worst_speed = p;
    worst_axis = m.axis;
    worst_frequency = m.frequency;
  }
  checked = true;
  zone = IsoZoneOf(peak);
  per_speed.push_back(m);
}

}  // namespace gyrosyn::synthesis
