#include "gyrosyn/synthesis/iso14839.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "gyrosyn/model/state_space.h"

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

/// The loop in balanced coordinates (D⁻¹ A D, D⁻¹ B, C D; LAPACK DGEBAL's scaling): the same S,
/// with eigenvectors and Hessenberg solves far better conditioned on FE models whose states span
/// decades.
struct BalancedLoop {
  Eigen::MatrixXd A, B, C;
  double sample_time = 0.0;
};
BalancedLoop Balance(const SensitivityLoop& loop) {
  const Eigen::VectorXd d = model::BalancingScale(loop.A);
  const Eigen::VectorXd d_inv = d.cwiseInverse();
  return {d_inv.asDiagonal() * loop.A * d.asDiagonal(), d_inv.asDiagonal() * loop.B,
          loop.C * d.asDiagonal(), loop.sample_time};
}

/// S(λ) = I + C (λI − A)⁻¹ B by the Hessenberg method (Laub 1981, as SLICOT TB05AD): A = Q H Qᵀ
/// once, then each frequency solves (λI − H) X = QᵀB by Gaussian elimination with partial
/// pivoting between adjacent rows, O(m² nu) instead of a complex LU's O(m³).
class DirectSensitivity {
 public:
  /// From the Hessenberg form A = Q H Qᵀ of the loop's (B, C).
  DirectSensitivity(const model::HessenbergEigen& hess, const BalancedLoop& loop)
      : sample_time_(loop.sample_time),
        h_(hess.H),
        qtb_(hess.Q.transpose() * loop.B),
        cq_(loop.C * hess.Q) {}
  explicit DirectSensitivity(const SensitivityLoop& loop) : DirectSensitivity(Balance(loop)) {}
  explicit DirectSensitivity(const BalancedLoop& loop)
      : DirectSensitivity(model::HessenbergAndEigen(loop.A, /*eigen=*/false), loop) {}

  /// S(λ(ω)), every entry.
  Eigen::MatrixXcd At(double omega) const {
    const Eigen::Index m = h_.rows(), nu = qtb_.cols();
    Solve(LambdaOf(sample_time_, omega), 0, nu);
    Eigen::MatrixXcd S = Eigen::MatrixXcd::Identity(nu, nu);
    for (Eigen::Index i = 0; i < nu; ++i) {
      for (Eigen::Index j = 0; j < nu; ++j) {
        Complex sum = 0.0;
        for (Eigen::Index k = 0; k < m; ++k) sum += cq_(i, k) * x_[k * nu + j];
        S(i, j) += sum;
      }
    }
    return S;
  }

  /// S_jj(λ(ω)) alone: one right-hand side, O(m²).
  Complex Diagonal(int j, double omega) const {
    const Eigen::Index m = h_.rows();
    Solve(LambdaOf(sample_time_, omega), j, 1);
    Complex sum = 1.0;
    for (Eigen::Index k = 0; k < m; ++k) sum += cq_(j, k) * x_[k];
    return sum;
  }

 private:
  /// x_ (m × cols, row-major) = (λI − H)⁻¹ QᵀB(:, first … first+cols−1): Gaussian elimination
  /// with partial pivoting between adjacent rows on a row-major copy of the Hessenberg matrix
  /// (entries below the subdiagonal are never touched), then back substitution. Plain real
  /// arithmetic on (re, im) pairs: no std::complex NaN-recovery calls in the inner loops, and the
  /// work buffers are kept between calls.
  void Solve(Complex lambda, Eigen::Index first, Eigen::Index cols) const {
    const Eigen::Index m = h_.rows(), w = m + cols;
    wr_.resize(static_cast<size_t>(m * w));
    wi_.resize(static_cast<size_t>(m * w));
    double* re = wr_.data();
    double* im = wi_.data();
    const double lr = lambda.real(), li = lambda.imag();
    for (Eigen::Index i = 0; i < m; ++i) {
      double* rr = re + i * w;
      double* ri = im + i * w;
      for (Eigen::Index j = std::max<Eigen::Index>(0, i - 1); j < m; ++j) {
        rr[j] = -h_(i, j);
        ri[j] = 0.0;
      }
      rr[i] += lr;
      ri[i] += li;
      for (Eigen::Index c = 0; c < cols; ++c) {
        rr[m + c] = qtb_(i, first + c);
        ri[m + c] = 0.0;
      }
    }
    for (Eigen::Index k = 0; k + 1 < m; ++k) {
      double* ar = re + k * w;
      double* ai = im + k * w;
      double* br = re + (k + 1) * w;
      double* bi = im + (k + 1) * w;
      if (br[k] * br[k] + bi[k] * bi[k] > ar[k] * ar[k] + ai[k] * ai[k]) {
        for (Eigen::Index j = k; j < w; ++j) {
          std::swap(ar[j], br[j]);
          std::swap(ai[j], bi[j]);
        }
      }
      if (br[k] == 0.0 && bi[k] == 0.0) continue;
      // l = b_k / a_k
      const double den = 1.0 / (ar[k] * ar[k] + ai[k] * ai[k]);
      const double l_r = (br[k] * ar[k] + bi[k] * ai[k]) * den;
      const double l_i = (bi[k] * ar[k] - br[k] * ai[k]) * den;
      for (Eigen::Index j = k + 1; j < w; ++j) {
        br[j] -= l_r * ar[j] - l_i * ai[j];
        bi[j] -= l_r * ai[j] + l_i * ar[j];
      }
      br[k] = bi[k] = 0.0;
    }
    x_.assign(static_cast<size_t>(m * cols), Complex(0.0, 0.0));
    for (Eigen::Index k = m - 1; k >= 0; --k) {
      const double* ur = re + k * w;
      const double* ui = im + k * w;
      const double den = 1.0 / (ur[k] * ur[k] + ui[k] * ui[k]);
      for (Eigen::Index c = 0; c < cols; ++c) {
        double sr = ur[m + c], si = ui[m + c];
        for (Eigen::Index j = k + 1; j < m; ++j) {
          const Complex xj = x_[static_cast<size_t>(j * cols + c)];
          sr -= ur[j] * xj.real() - ui[j] * xj.imag();
          si -= ur[j] * xj.imag() + ui[j] * xj.real();
        }
        // x_k = s / u_kk
        x_[static_cast<size_t>(k * cols + c)] =
            Complex((sr * ur[k] + si * ui[k]) * den, (si * ur[k] - sr * ui[k]) * den);
      }
    }
  }

 private:
  double sample_time_;
  Eigen::MatrixXd h_, qtb_, cq_;
  mutable std::vector<double> wr_, wi_;
  mutable std::vector<Complex> x_;
};

/// Evaluates |S_jj| at λ(ω), modal when the eigenvectors are well conditioned. One Hessenberg
/// reduction of the balanced loop serves both: the eigen-decomposition (LAPACK DHSEQR + DTREVC3)
/// and the direct solves.
class SensitivityEvaluator {
 public:
  explicit SensitivityEvaluator(const SensitivityLoop& loop)
      : SensitivityEvaluator(Balance(loop), loop.inputs()) {}

 private:
  SensitivityEvaluator(const BalancedLoop& loop, int nu)
      : SensitivityEvaluator(loop, model::HessenbergAndEigen(loop.A), nu) {}
  SensitivityEvaluator(const BalancedLoop& loop, const model::HessenbergEigen& hess, int nu)
      : sample_time_(loop.sample_time), nu_(nu), exact_(hess, loop) {
    const int m = static_cast<int>(loop.A.rows());
    if (!hess.ok) {
      direct_ = true;
      eig_ok_ = false;
      return;
    }
    // Real arithmetic throughout: A P = P D with D block diagonal (a 2×2 block [[u, v], [−v, u]]
    // for the pair u ± iv, whose eigenvectors are P_j ± i P_{j+1}); then the rows of V⁻¹ for
    // the pair are ½(q_j ∓ i q_{j+1}), q the rows of P⁻¹, and one real LU replaces a complex one.
    // The columns are scaled to unit eigenvectors (the residues do not depend on it, the
    // condition estimate below does).
    Eigen::MatrixXd P = hess.V;
    poles_.resize(m);
    for (int i = 0; i < m; ++i) {
      if (i + 1 < m && hess.wi(i) > 0.0) {
        poles_(i) = Complex(hess.wr(i), hess.wi(i));
        poles_(i + 1) = std::conj(poles_(i));
        const double norm = P.middleCols(i, 2).norm();
        if (norm > 0.0) P.middleCols(i, 2) /= norm;
        ++i;
      } else {
        poles_(i) = hess.wr(i);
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

 public:
  bool eig_ok() const { return eig_ok_; }
  bool direct() const { return direct_; }
  const Eigen::VectorXcd& poles() const { return poles_; }

  double Axis(int j, double omega) {
    ++evaluations_;
    if (direct_) return std::abs(exact_.Diagonal(j, omega));
    Reciprocals(omega);
    const Complex s = 1.0 + (residues_.col(j).array() * recip_.array()).sum();
    return std::sqrt(std::norm(s));
  }
  Eigen::VectorXd All(double omega) {
    const int nu = nu_;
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
  double sample_time_;
  int nu_;
  DirectSensitivity exact_;
  bool direct_ = false;
  bool eig_ok_ = true;
  /// recip_(i) = 1 / (λ(ω) − λ_i), by conj(d)/|d|² (d ≠ 0: the loop is stable, so no pole
  /// lies on the imaginary axis or the unit circle where λ(ω) runs; std::complex division
  /// would call the overflow-guarded __divdc3, the bulk of the check's time).
  void Reciprocals(double omega) {
    const Complex lambda = LambdaOf(sample_time_, omega);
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

/// Brent's (1973) `fmin` for the maximum of f on [a, b]: parabolic steps safeguarded by golden
/// section, stopping when the bracket is within rel_tol·|x|. Returns (x, f(x)).
template <class F>
std::pair<double, double> BrentMax(F&& f, double a, double b, double rel_tol, int max_evaluations) {
  const double c = 0.5 * (3.0 - std::sqrt(5.0));
  double x = a + c * (b - a), w = x, v = x;
  double fx = -f(x), fw = fx, fv = fx;
  double d = 0.0, e = 0.0;
  for (int it = 1; it < max_evaluations; ++it) {
    const double xm = 0.5 * (a + b);
    const double tol1 = rel_tol * std::abs(x) + 1e-300, tol2 = 2.0 * tol1;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    double p = 0.0, q = 0.0, r = 0.0;
    if (std::abs(e) > tol1) {
      r = (x - w) * (fx - fv);
      q = (x - v) * (fx - fw);
      p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      r = e;
      e = d;
    }
    if (std::abs(p) < std::abs(0.5 * q * r) && p > q * (a - x) && p < q * (b - x)) {
      d = p / q;
      const double u = x + d;
      if (u - a < tol2 || b - u < tol2) d = xm > x ? tol1 : -tol1;
    } else {
      e = (x >= xm ? a : b) - x;
      d = c * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + (d > 0.0 ? tol1 : -tol1);
    const double fu = -f(u);
    if (fu <= fx) {
      if (u >= x) {
        a = x;
      } else {
        b = x;
      }
      v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
    } else {
      if (u < x) {
        a = u;
      } else {
        b = u;
      }
      if (fu <= fw || w == x) {
        v = w, fv = fw, w = u, fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u, fv = fu;
      }
    }
  }
  return {x, -fx};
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
  for (double w : omegas) out.push_back(std::abs(direct.Diagonal(axis, w)));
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
    out.eigenvalues_ok = false;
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

  // Golden section for the maximum of f on [a, b]: the better end point and its value.
  auto golden_max = [](auto&& f, double a, double b, int iterations) {
    const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = b - golden * (b - a), x2 = a + golden * (b - a);
    double f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < iterations && b - a > 1e-13 * b; ++it) {
      if (f1 > f2) {
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - golden * (b - a);
        f1 = f(x1);
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + golden * (b - a);
        f2 = f(x2);
      }
    }
    return f1 > f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
  };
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
    auto axis = [&](double w) { return eval.Axis(j, w); };
    auto bracket = [&](size_t k) {
      return std::make_pair(grid[k == 0 ? 0 : k - 1], grid[k + 1 == n ? n - 1 : k + 1]);
    };
    std::vector<double> candidate_max(maxima.size());
    for (size_t c = 0; c < maxima.size(); ++c) {
      const auto [a, b] = bracket(maxima[c].second);
      const auto [w, f] = golden_max(axis, a, b, options.refine_iterations);
      candidate_max[c] = f;
      if (f > best) {
        best = f;
        best_w = w;
      }
    }
    auto exact = [&](double w) {
      ++out.evaluations;
      return std::abs(eval.exact().Diagonal(j, w));
    };
    double direct = exact(best_w);
    if (!eval.direct()) {
      // The modal values carry an error e (about ε·cond(V) times the cancellation among the
      // residues' terms): the peak they locate is within 2e of the true one, but on a flat top
      // its place can be far off. Where e, measured at the peak, is below 1e-9 a parabola through
      // ω(1 ± 10⁻⁴) and ω polishes the place; otherwise every candidate that could hold the peak
      // (its modal maximum within 4e of the best) is searched again by direct solves (Brent).
      const double e = std::abs(best - direct);
      if (e <= 1e-9 * direct) {
        const double h = 1e-4 * best_w;
        const double fl = exact(best_w - h), fr = exact(best_w + h);
        const double curvature = fl - 2.0 * direct + fr;
        double w = best_w, f = direct;
        if (fl > f) w = best_w - h, f = fl;
        if (fr > f) w = best_w + h, f = fr;
        if (curvature < 0.0) {
          const double vertex = best_w + 0.5 * h * (fl - fr) / curvature;
          if (std::abs(vertex - best_w) <= 2.0 * h) {
            const double fv = exact(vertex);
            if (fv > f) w = vertex, f = fv;
          }
        }
        if (f > direct) {
          direct = f;
          best_w = w;
        }
      } else {
        for (size_t c = 0; c < maxima.size(); ++c) {
          if (candidate_max[c] < best - 4.0 * e) continue;
          const auto [a, b] = bracket(maxima[c].second);
          const auto [w, f] = BrentMax(exact, a, b, 1e-10, 60);
          if (f > direct) {
            direct = f;
            best_w = w;
          }
        }
      }
    }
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
