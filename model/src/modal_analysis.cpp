// Modes at speed, whirl, mode shapes, critical speeds and the critical-speed map of the
// uncontrolled full model (see gyrosyn/model/modal_analysis.h for the definitions).
#include "gyrosyn/model/modal_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <Spectra/GenEigsSolver.h>
#include <Eigen/SparseLU>

#include "dense_eigen.h"

namespace gyrosyn::model {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;
using cd = std::complex<double>;

// Relative size below which a mode's displacements count as absent (slopes judged instead).
constexpr double kNoDisplacement = 1e-12;
// Shift of the shift-invert eigensolvers (1/s), below every physical rotor mode, and the smallest
// rigid-body threshold (1/s, see RigidBodyThreshold).
constexpr double kShift = -1.0;
constexpr double kRigidBody = 1e-5;

// |λ| (1/s) below which an eigenvalue is a rigid-body zero of a free rotor, 0 when the rotor
// cannot have any: supports or AMBs on two or more nodes restrain both rigid-body motions of each
// plane. Otherwise the stiffness matrix, assembled from element matrices with entries ~EI/L³,
// has its rigid-body null space only to rounding, and the "zeros" come out at ~√(eps ‖K‖/m): the
// two lowest free–free modes of (K0, M) (the rigid translation and tilt) show that noise level;
// 100 times it, or kRigidBody, whichever is larger.
double RigidBodyThreshold(const RotorModel& rotor) {
  std::vector<int> restrained = rotor.spec.bearing_elements;
  for (const SupportSpec& s : rotor.spec.supports) restrained.push_back(s.node);
  std::sort(restrained.begin(), restrained.end());
  restrained.erase(std::unique(restrained.begin(), restrained.end()), restrained.end());
  if (restrained.size() >= 2) return 0.0;
  const Eigen::VectorXd& f = rotor.free_free;
  double noise = 0.0;
  for (int i = 0; i < std::min<int>(2, f.size()); ++i) noise = std::max(noise, f[i]);
  return std::max(kRigidBody, 100.0 * noise);
}

// First flexible free–free frequency (rad/s), the scale of the critical-speed map's default range.
double ReferenceFrequency(const RotorModel& rotor) {
  const Eigen::VectorXd& f = rotor.free_free;
  const double top = f.size() ? f.maxCoeff() : 0.0;
  for (int i = 0; i < f.size(); ++i)
    if (f[i] >= 1e-3 * top && f[i] > 0.0) return f[i];
  return 1.0;
}

void AppendBlock(Triplets& t, const SpMat& m, int row0, int col0, double scale) {
  for (int k = 0; k < m.outerSize(); ++k)
    for (SpMat::InnerIterator it(m, k); it; ++it)
      t.emplace_back(row0 + it.row(), col0 + it.col(), scale * it.value());
}

// Second-order matrices of both planes (4n DOFs, `planes` = kBoth) or of one plane alone (2n DOFs,
// no gyroscopic or cross coupling: valid when the planes decouple): M2, K2, the sparse support
// damping C2s, the gyroscopic G (per rad/s) and the modal damping factor C_m = U diag(d) Uᵀ.
enum class Planes { kBoth, kHorizontal, kVertical };

struct SecondOrder {
  int dofs = 0;  // 4n (both planes) or 2n
  Planes planes = Planes::kBoth;
  SpMat M2, K2, C2s, G;
  Eigen::MatrixXd U;  // (dofs × k·planes) M Φd per plane
  Eigen::VectorXd d;
};

SecondOrder BuildSecondOrder(const RotorModel& rotor, Planes planes) {
  const int N = rotor.dofs_per_plane;
  SecondOrder so;
  so.planes = planes;
  so.dofs = planes == Planes::kBoth ? 2 * N : N;
  Triplets tm, tk, tc, tg;
  if (planes == Planes::kBoth) {
    AppendBlock(tm, rotor.M, 0, 0, 1.0);
    AppendBlock(tm, rotor.M, N, N, 1.0);
    AppendBlock(tk, rotor.Kh, 0, 0, 1.0);
    AppendBlock(tk, rotor.Kv, N, N, 1.0);
    AppendBlock(tk, rotor.supports.Khv, 0, N, 1.0);
    AppendBlock(tk, rotor.supports.Kvh, N, 0, 1.0);
    AppendBlock(tc, rotor.supports.Ch, 0, 0, 1.0);
    AppendBlock(tc, rotor.supports.Cv, N, N, 1.0);
    AppendBlock(tc, rotor.supports.Chv, 0, N, 1.0);
    AppendBlock(tc, rotor.supports.Cvh, N, 0, 1.0);
    AppendBlock(tg, rotor.Jp, 0, N, -1.0);
    AppendBlock(tg, rotor.Jp, N, 0, 1.0);
  } else {
    const bool h = planes == Planes::kHorizontal;
    AppendBlock(tm, rotor.M, 0, 0, 1.0);
    AppendBlock(tk, h ? rotor.Kh : rotor.Kv, 0, 0, 1.0);
    AppendBlock(tc, h ? rotor.supports.Ch : rotor.supports.Cv, 0, 0, 1.0);
  }
  auto make = [&](const Triplets& t) {
    SpMat m(so.dofs, so.dofs);
    m.setFromTriplets(t.begin(), t.end());
    m.makeCompressed();
    return m;
  };
  so.M2 = make(tm);
  so.K2 = make(tk);
  so.C2s = make(tc);
  so.G = make(tg);
  const int k = static_cast<int>(rotor.damping_modes.cols());
  const int copies = planes == Planes::kBoth ? 2 : 1;
  so.U = Eigen::MatrixXd::Zero(so.dofs, copies * k);
  so.d.resize(copies * k);
  if (k > 0) {
    const Eigen::MatrixXd MPhi = rotor.M * rotor.damping_modes;
    so.U.topLeftCorner(N, k) = MPhi;
    so.d.head(k) = rotor.damping_coeffs;
    if (copies == 2) {
      so.U.bottomRightCorner(N, k) = MPhi;
      so.d.tail(k) = rotor.damping_coeffs;
    }
  }
  return so;
}

// True when the two planes do not interact at speed p: no gyroscopic term (p = 0 or Jp = 0) and
// no cross-coupled support. Modes are then computed plane by plane, so that a double frequency
// of an isotropic rotor gives one planar mode per plane, not an arbitrary mixture.
bool PlanesDecouple(const RotorModel& rotor, double p) {
  return (p == 0.0 || rotor.Jp.nonZeros() == 0) && !rotor.supports.cross_coupled;
}

// y = (A(p) − σI)⁻¹ x for x = [x1; x2] (positions, velocities):
//   y1 = −S⁻¹ (M2 x2 + (C2 + pG + σM2) x1),  y2 = x1 + σ y1,  S = K2 + σ(C2 + pG) + σ²M2,
// S = S0 + σ U diag(d) Uᵀ with S0 sparse (sparse LU) and the modal damping by Woodbury.
// Implements Spectra's matrix-operation concept.
class ShiftInvertOperator {
 public:
  using Scalar = double;
  ShiftInvertOperator(const SecondOrder& so, double p, double sigma)
      : so_(so), p_(p), sigma_(sigma) {
    const SpMat S0 = so.K2 + sigma * (so.C2s + p * so.G) + (sigma * sigma) * so.M2;
    lu_.analyzePattern(S0);
    lu_.factorize(S0);
    ok_ = lu_.info() == Eigen::Success;
    if (!ok_ || so.U.cols() == 0) return;
    Z_ = lu_.solve(so.U);  // S0⁻¹ U
    const Eigen::MatrixXd small = Eigen::MatrixXd::Identity(so.U.cols(), so.U.cols()) +
                                  sigma * so.d.asDiagonal() * (so.U.transpose() * Z_);
    small_.compute(small);
  }
  bool ok() const { return ok_; }
  Eigen::Index rows() const { return 2 * so_.dofs; }
  Eigen::Index cols() const { return 2 * so_.dofs; }

  void perform_op(const double* x_in, double* y_out) const {
    const int n = so_.dofs;
    Eigen::Map<const Eigen::VectorXd> x1(x_in, n), x2(x_in + n, n);
    Eigen::Map<Eigen::VectorXd> y1(y_out, n), y2(y_out + n, n);
    Eigen::VectorXd b = so_.M2 * x2 + so_.C2s * x1 + p_ * (so_.G * x1) + sigma_ * (so_.M2 * x1);
    if (so_.U.cols() > 0) b += so_.U * (so_.d.asDiagonal() * (so_.U.transpose() * x1));
    y1 = -Solve(b);
    y2 = x1 + sigma_ * y1;
  }

 private:
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const {
    Eigen::VectorXd t = lu_.solve(b);
    if (so_.U.cols() > 0) {
      const Eigen::VectorXd r = sigma_ * (so_.d.asDiagonal() * (so_.U.transpose() * t));
      t -= Z_ * small_.solve(r);
    }
    return t;
  }

  const SecondOrder& so_;
  double p_, sigma_;
  Eigen::SparseLU<SpMat, Eigen::COLAMDOrdering<int>> lu_;
  Eigen::MatrixXd Z_;
  Eigen::PartialPivLU<Eigen::MatrixXd> small_;
  bool ok_ = false;
};

struct Eigenpairs {
  Eigen::VectorXcd values;   // λ
  Eigen::MatrixXcd vectors;  // positions only (4n × count)
};

Eigenpairs DenseEigenpairs(const RotorModel& rotor, const SecondOrder& so, double p, double sigma) {
  const int n = so.dofs, nx = 2 * n;
  const Eigen::MatrixXd M = Eigen::MatrixXd(so.M2);
  Eigen::MatrixXd C = Eigen::MatrixXd(so.C2s) + p * Eigen::MatrixXd(so.G);
  if (so.U.cols() > 0) C += so.U * so.d.asDiagonal() * so.U.transpose();
  const Eigen::LLT<Eigen::MatrixXd> mass(M);
  if (mass.info() != Eigen::Success) {
    throw std::runtime_error(rotor.spec.source + ": mass matrix is not positive definite");
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nx, nx);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -mass.solve(Eigen::MatrixXd(so.K2));
  A.bottomRightCorner(n, n) = -mass.solve(C);
  Eigenpairs out;
  Eigen::MatrixXcd vectors;
  if (!internal::ShiftInvertEigenpairs(A, sigma, &out.values, &vectors)) {
    throw std::runtime_error(rotor.spec.source + ": dense eigensolver failed at p = " +
                             std::to_string(p) + " rad/s (A(p) - sigma I singular?)");
  }
  out.vectors = vectors.topRows(n);
  return out;
}

// Arnoldi on the shift-inverted operator. Sets *converged (false: the eigenpairs are not
// returned; the caller may fall back to the dense solve).
Eigenpairs SparseEigenpairs(const RotorModel& rotor, const SecondOrder& so, double p, double sigma,
                            int nev, bool* converged) {
  ShiftInvertOperator op(so, p, sigma);
  if (!op.ok()) {
    throw std::runtime_error(rotor.spec.source + ": modes at p = " + std::to_string(p) +
                             " rad/s: sparse LU of K + sigma (C + pG) + sigma^2 M failed");
  }
  const int n = static_cast<int>(op.rows());
  nev = std::min(nev, n - 3);
  const int ncv = std::min(n, std::max(2 * nev + 1, nev + 30));
  Spectra::GenEigsSolver<ShiftInvertOperator> solver(op, nev, ncv);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 2000, 1e-12, Spectra::SortRule::LargestMagn);
  *converged = solver.info() == Spectra::CompInfo::Successful;
  if (!*converged) return {};
  const Eigen::VectorXcd mu = solver.eigenvalues();
  const Eigen::MatrixXcd vec = solver.eigenvectors();
  Eigenpairs out;
  out.values.resize(mu.size());
  out.vectors.resize(so.dofs, mu.size());
  for (int j = 0; j < mu.size(); ++j) {
    out.values[j] = sigma + 1.0 / mu[j];
    out.vectors.col(j) = vec.col(j).head(so.dofs);
  }
  return out;
}

// Scales a mode shape (see RotorMode::shape_h) and measures its whirl.
void FinishMode(RotorMode* mode, const Eigen::VectorXcd& q, double threshold) {
  const int N = static_cast<int>(q.size()) / 2;
  Eigen::VectorXcd h = q.head(N), v = q.tail(N);
  mode->orbit = MeasureWhirl(h, v);
  mode->whirl = mode->oscillatory ? ClassifyWhirl(mode->orbit.whirl_hv, threshold) : Whirl::kPlanar;
  if (!mode->oscillatory) mode->orbit.whirl_hv = 0.0;
  const int i = mode->orbit.node, off = mode->orbit.from_slopes ? 1 : 0;
  if (i >= 0) {
    const cd a = h[2 * i + off], b = v[2 * i + off];
    const cd ref = std::abs(a) >= std::abs(b) ? a : b;
    if (std::abs(ref) > 0.0) {
      const cd phase = std::conj(ref) / std::abs(ref);
      h *= phase;
      v *= phase;
    }
  }
  mode->shape_h = h;
  mode->shape_v = v;
  double largest = 0.0;
  for (const NodeOrbit& o : ModeOrbits(*mode)) largest = std::max(largest, o.major);
  if (largest > 0.0) {
    mode->shape_h /= largest;
    mode->shape_v /= largest;
  }
}

bool IsIntegerList(const std::vector<int>& v) {
  return !v.empty() && std::all_of(v.begin(), v.end(), [](int k) { return k >= 1 && k <= 10; });
}

}  // namespace

std::string ToString(Whirl whirl) {
  switch (whirl) {
    case Whirl::kForward:
      return "forward";
    case Whirl::kBackward:
      return "backward";
    case Whirl::kPlanar:
      return "planar";
  }
  return "unknown";
}

WhirlMeasure MeasureWhirl(const Eigen::VectorXcd& qh, const Eigen::VectorXcd& qv) {
  WhirlMeasure m;
  const int nodes = static_cast<int>(qh.size()) / 2;
  double disp = 0.0, slope = 0.0;
  for (int i = 0; i < nodes; ++i) {
    disp = std::max(disp, std::norm(qh[2 * i]) + std::norm(qv[2 * i]));
    slope = std::max(slope, std::norm(qh[2 * i + 1]) + std::norm(qv[2 * i + 1]));
  }
  if (disp + slope == 0.0) return m;
  m.from_slopes = disp <= kNoDisplacement * (disp + slope);  // slopes in rad against 1 m
  const int off = m.from_slopes ? 1 : 0;
  double best = -1.0;
  for (int i = 0; i < nodes; ++i) {
    const double amp = std::norm(qh[2 * i + off]) + std::norm(qv[2 * i + off]);
    if (amp > best) best = amp, m.node = i;
  }
  const cd a = qh[2 * m.node + off], b = qv[2 * m.node + off];
  m.whirl_hv = best > 0.0 ? -2.0 * (std::conj(a) * b).imag() / best : 0.0;
  return m;
}

Whirl ClassifyWhirl(double whirl_hv, double threshold, int spin_hv) {
  if (std::abs(whirl_hv) < threshold) return Whirl::kPlanar;
  return (whirl_hv > 0.0) == (spin_hv > 0) ? Whirl::kForward : Whirl::kBackward;
}

bool ModesAtSpeedOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (count < 1) return fail("count must be >= 1, got " + std::to_string(count));
  if (!(max_frequency >= 0.0) || !std::isfinite(max_frequency)) {
    return fail("max_frequency must be finite and >= 0");
  }
  if (!(whirl_threshold >= 0.0 && whirl_threshold < 1.0)) {
    return fail("whirl_threshold must be in [0, 1)");
  }
  return true;
}

std::vector<RotorMode> ModesAtSpeed(const RotorModel& rotor, double p,
                                    const ModesAtSpeedOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("modes at speed: " + error);
  if (!std::isfinite(p) || p < 0.0) {
    std::ostringstream os;
    os << "modes at speed: p must be finite and >= 0 rad/s, got " << p;
    throw std::invalid_argument(os.str());
  }
  // Shift σ = −1 s⁻¹: below every physical rotor mode, away from the rigid-body zeros of a free
  // rotor (dropped below RigidBodyThreshold).
  const double sigma = kShift;
  const double rigid = RigidBodyThreshold(rotor);
  const int states = 8 * rotor.nodes;

  // Eigenpairs, then the modes: one per conjugate pair, rigid-body zeros dropped, ascending |λ|.
  auto collect = [&](const Eigenpairs& e) {
    std::vector<RotorMode> modes;
    for (int j = 0; j < e.values.size(); ++j) {
      const cd lambda = e.values[j];
      const double mag = std::abs(lambda);
      if (mag < rigid || mag == 0.0) continue;
      const bool real = std::abs(lambda.imag()) <= 1e-12 * mag;
      if (!real && lambda.imag() < 0.0) continue;
      RotorMode m;
      m.eigenvalue = real ? cd(lambda.real(), 0.0) : lambda;
      m.frequency = mag;
      m.damped_frequency = real ? 0.0 : lambda.imag();
      m.damping_ratio = -lambda.real() / mag;
      m.oscillatory = !real;
      FinishMode(&m, e.vectors.col(j), options.whirl_threshold);
      modes.push_back(std::move(m));
    }
    std::sort(modes.begin(), modes.end(), [](const RotorMode& a, const RotorMode& b) {
      if (a.frequency != b.frequency) return a.frequency < b.frequency;
      return a.eigenvalue.real() < b.eigenvalue.real();
    });
    return modes;
  };

  // Dense for small models or when a large share of all modes is wanted; Arnoldi otherwise. When
  // the planes decouple, each plane is solved alone and its vectors embedded (other plane zero).
  const int N = rotor.dofs_per_plane;
  std::vector<Planes> parts{Planes::kBoth};
  if (PlanesDecouple(rotor, p)) parts = {Planes::kHorizontal, Planes::kVertical};
  auto solve = [&](const SecondOrder& so, bool dense, int nev) {
    bool converged = true;
    Eigenpairs e = dense ? DenseEigenpairs(rotor, so, p, sigma)
                         : SparseEigenpairs(rotor, so, p, sigma, nev, &converged);
    if (!converged) {
      // Arnoldi can stall on clustered spectra (an undamped rotor: every pair exactly ±iω); the
      // dense solve gives every mode where it is affordable.
      if (rotor.nodes > kDenseModalNodes || options.solver != ModalSolver::kAuto) {
        throw std::runtime_error(
            rotor.spec.source + ": Arnoldi eigensolver did not converge at p = " +
            std::to_string(p) + " rad/s (" + std::to_string(nev) + " modes)" +
            (rotor.nodes > kDenseModalNodes ? std::string("; the model is too large for the dense "
                                                          "solve")
                                            : std::string()));
      }
      e = DenseEigenpairs(rotor, so, p, sigma);
    }
    if (so.planes == Planes::kBoth) return e;
    Eigenpairs full;
    full.values = e.values;
    full.vectors = Eigen::MatrixXcd::Zero(2 * N, e.vectors.cols());
    full.vectors.block(so.planes == Planes::kHorizontal ? 0 : N, 0, N, e.vectors.cols()) =
        e.vectors;
    return full;
  };
  auto nev_for = [&](int count, int part_states) {
    return std::min(2 * count + 12, part_states - 3);
  };
  const int first_count = options.max_frequency > 0.0 ? std::max(options.count, 16) : options.count;
  std::vector<RotorMode> modes;
  for (Planes part : parts) {
    const SecondOrder so = BuildSecondOrder(rotor, part);
    const int part_states = 2 * so.dofs;
    const bool dense =
        options.solver == ModalSolver::kDense ||
        (options.solver == ModalSolver::kAuto && rotor.nodes <= kDenseModalNodes &&
         (states <= kDenseModalStates || 4 * nev_for(first_count, part_states) > part_states));
    std::vector<RotorMode> found;
    if (dense) {
      found = collect(solve(so, true, 0));
    } else {
      int count = first_count;
      for (;;) {
        // Two eigenvalues per pair, plus room for rigid-body zeros and real pairs.
        const int nev = nev_for(count, part_states);
        found = collect(solve(so, false, nev));
        const bool enough = options.max_frequency > 0.0
                                ? (!found.empty() && found.back().frequency > options.max_frequency)
                                : static_cast<int>(found.size()) >= options.count;
        if (enough) break;
        if (4 * nev_for(2 * count, part_states) > part_states) {
          if (rotor.nodes <= kDenseModalNodes && options.solver == ModalSolver::kAuto) {
            found = collect(solve(so, true, 0));
          }
          break;
        }
        count *= 2;
      }
    }
    modes.insert(modes.end(), std::make_move_iterator(found.begin()),
                 std::make_move_iterator(found.end()));
  }
  std::sort(modes.begin(), modes.end(), [](const RotorMode& a, const RotorMode& b) {
    if (a.frequency != b.frequency) return a.frequency < b.frequency;
    return a.eigenvalue.real() < b.eigenvalue.real();
  });
  if (options.max_frequency > 0.0) {
    modes.erase(
        std::remove_if(modes.begin(), modes.end(),
                       [&](const RotorMode& m) { return m.frequency > options.max_frequency; }),
        modes.end());
  } else if (static_cast<int>(modes.size()) > options.count) {
    modes.resize(options.count);
  }
  if (!options.shapes) {
    for (RotorMode& m : modes) {
      m.shape_h.resize(0);
      m.shape_v.resize(0);
    }
  }
  return modes;
}

std::vector<NodeOrbit> ModeOrbits(const RotorMode& mode) {
  const int nodes = static_cast<int>(mode.shape_h.size()) / 2;
  const int off = mode.orbit.from_slopes ? 1 : 0;
  std::vector<NodeOrbit> out(nodes);
  Eigen::Vector2cd ref = Eigen::Vector2cd::Zero();
  if (mode.orbit.node >= 0 && mode.orbit.node < nodes) {
    ref << mode.shape_h[2 * mode.orbit.node + off], mode.shape_v[2 * mode.orbit.node + off];
  }
  for (int i = 0; i < nodes; ++i) {
    const Eigen::Vector2cd z(mode.shape_h[2 * i + off], mode.shape_v[2 * i + off]);
    // x(t) = Re(z e^{jφ}) = u cos φ − w sin φ: semi-axes = singular values of [u w].
    Eigen::Matrix2d uw;
    uw << z.real(), z.imag();
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(uw).singularValues();
    out[i].major = s[0];
    out[i].minor = s[1];
    const double proj = (ref.adjoint() * z)(0).real();
    out[i].signed_major = proj < 0.0 ? -s[0] : s[0];
  }
  return out;
}

bool CriticalSpeedOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!IsIntegerList(orders)) return fail("orders must be integers in 1..10");
  if (speeds < 2) return fail("speeds must be >= 2, got " + std::to_string(speeds));
  if (!(max_speed >= 0.0) || !std::isfinite(max_speed)) {
    return fail("max_speed must be finite and >= 0");
  }
  if (!(whirl_threshold >= 0.0 && whirl_threshold < 1.0)) {
    return fail("whirl_threshold must be in [0, 1)");
  }
  return true;
}

std::vector<CriticalSpeed> ComputeCriticalSpeeds(const RotorModel& rotor,
                                                 const CriticalSpeedOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("critical speeds: " + error);
  const double pmax = options.max_speed > 0.0 ? options.max_speed : rotor.spec.max_speed;
  const int top_order = *std::max_element(options.orders.begin(), options.orders.end());
  ModesAtSpeedOptions mo;
  mo.max_frequency = 1.5 * top_order * pmax;
  mo.whirl_threshold = options.whirl_threshold;
  mo.shapes = false;

  // Oscillatory modes at speed p.
  auto modes_at = [&](double p) {
    std::vector<RotorMode> all = ModesAtSpeed(rotor, p, mo), out;
    for (RotorMode& m : all)
      if (m.oscillatory) out.push_back(std::move(m));
    return out;
  };
  auto nearest = [](const std::vector<RotorMode>& modes, cd target) {
    int best = -1;
    double dist = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(modes.size()); ++i) {
      const double d = std::abs(modes[i].eigenvalue - target);
      if (d < dist) dist = d, best = i;
    }
    return best;
  };

  const int count = options.speeds;
  std::vector<double> grid(count);
  for (int j = 0; j < count; ++j) grid[j] = pmax * j / (count - 1);
  std::vector<std::vector<RotorMode>> at(count);
  for (int j = 0; j < count; ++j) at[j] = modes_at(grid[j]);

  std::vector<CriticalSpeed> found;
  for (int j = 0; j + 1 < count; ++j) {
    const std::vector<RotorMode>& a = at[j];
    const std::vector<RotorMode>& b = at[j + 1];
    // Greedy matching of the branches between the two speeds by eigenvalue distance.
    std::vector<std::tuple<double, int, int>> pairs;
    for (int ia = 0; ia < static_cast<int>(a.size()); ++ia)
      for (int ib = 0; ib < static_cast<int>(b.size()); ++ib)
        pairs.emplace_back(std::abs(a[ia].eigenvalue - b[ib].eigenvalue), ia, ib);
    std::sort(pairs.begin(), pairs.end());
    std::vector<int> match(a.size(), -1);
    std::vector<bool> used(b.size(), false);
    for (const auto& [d, ia, ib] : pairs) {
      if (match[ia] >= 0 || used[ib]) continue;
      match[ia] = ib;
      used[ib] = true;
    }
    for (int ia = 0; ia < static_cast<int>(a.size()); ++ia) {
      if (match[ia] < 0) continue;
      const RotorMode& ma = a[ia];
      const RotorMode& mb = b[match[ia]];
      for (int order : options.orders) {
        double pa = grid[j], pb = grid[j + 1];
        double ga = ma.damped_frequency - order * pa, gb = mb.damped_frequency - order * pb;
        if (!(ga > 0.0 && gb <= 0.0) && !(ga < 0.0 && gb >= 0.0)) continue;
        cd la = ma.eigenvalue, lb = mb.eigenvalue;
        RotorMode root = std::abs(gb) < std::abs(ga) ? mb : ma;
        double proot = std::abs(gb) < std::abs(ga) ? pb : pa;
        int side = 0;  // Illinois modification
        for (int it = 0; it < 60; ++it) {
          if (std::abs(pb - pa) <= 1e-12 * std::max(1.0, pb)) break;
          double pm = (pa * gb - pb * ga) / (gb - ga);
          if (!(pm > pa && pm < pb) && !(pm < pa && pm > pb)) pm = 0.5 * (pa + pb);
          const cd target = la + (lb - la) * ((pm - pa) / (pb - pa));
          const std::vector<RotorMode> mm = modes_at(pm);
          const int k = nearest(mm, target);
          if (k < 0) break;
          const double gm = mm[k].damped_frequency - order * pm;
          root = mm[k];
          proot = pm;
          if (std::abs(gm) <= 1e-10 * order * std::max(pm, 1e-300)) break;
          if ((gm > 0.0) == (ga > 0.0)) {
            pa = pm, ga = gm, la = mm[k].eigenvalue;
            if (side == -1) gb *= 0.5;
            side = -1;
          } else {
            pb = pm, gb = gm, lb = mm[k].eigenvalue;
            if (side == 1) ga *= 0.5;
            side = 1;
          }
        }
        if (root.whirl == Whirl::kBackward) continue;
        CriticalSpeed c;
        c.order = order;
        c.speed = proot;
        c.frequency = root.damped_frequency;
        c.damping_ratio = root.damping_ratio;
        c.whirl_hv = root.orbit.whirl_hv;
        c.whirl = root.whirl;
        found.push_back(c);
      }
    }
  }
  std::sort(found.begin(), found.end(), [](const CriticalSpeed& x, const CriticalSpeed& y) {
    if (x.order != y.order) return x.order < y.order;
    return x.speed < y.speed;
  });
  // A double frequency (isotropic rotor, no gyroscopic effect on that mode) crosses twice at the
  // same speed: one critical speed, labelled forward if either member is.
  std::vector<CriticalSpeed> unique;
  for (const CriticalSpeed& c : found) {
    if (!unique.empty() && unique.back().order == c.order &&
        std::abs(unique.back().speed - c.speed) <= 1e-6 * c.speed) {
      if (c.whirl == Whirl::kForward) unique.back() = c;
      continue;
    }
    unique.push_back(c);
  }
  std::sort(unique.begin(), unique.end(), [](const CriticalSpeed& x, const CriticalSpeed& y) {
    if (x.speed != y.speed) return x.speed < y.speed;
    return x.order < y.order;
  });
  return unique;
}

bool CriticalSpeedMapOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(k_min >= 0.0 && std::isfinite(k_min)) || !(k_max >= 0.0 && std::isfinite(k_max))) {
    return fail("k_min, k_max must be finite and >= 0 (0 = automatic)");
  }
  if ((k_min > 0.0) != (k_max > 0.0)) return fail("give both k_min and k_max, or neither");
  if (k_min > 0.0 && !(k_max > k_min)) return fail("k_max must exceed k_min");
  if (points < 2) return fail("points must be >= 2, got " + std::to_string(points));
  if (count < 1) return fail("count must be >= 1, got " + std::to_string(count));
  return true;
}

CriticalSpeedMap ComputeCriticalSpeedMap(const RotorModel& rotor,
                                         const CriticalSpeedMapOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("critical-speed map: " + error);
  CriticalSpeedMap map;
  if (rotor.has_magnetic_bearings()) {
    map.nodes = rotor.spec.bearing_elements;  // the AMBs are the bearings
  } else {
    double actual = 0.0;
    for (const SupportSpec& s : rotor.spec.supports) {
      map.nodes.push_back(s.node);
      actual += 0.5 * (s.k_h + s.k_v);
    }
    if (!map.nodes.empty()) map.actual_stiffness = actual / map.nodes.size();
  }
  std::sort(map.nodes.begin(), map.nodes.end());
  if (map.nodes.size() < 2) {
    throw std::invalid_argument(
        rotor.spec.source +
        ": critical-speed map: needs at least two AMB (or, without AMBs, support) nodes to carry "
        "the springs, "
        "got " +
        std::to_string(map.nodes.size()));
  }
  if (rotor.nodes > 2000) {
    throw std::invalid_argument(rotor.spec.source + ": critical-speed map: at most 2000 nodes (" +
                                "dense symmetric eigensolver), got " + std::to_string(rotor.nodes));
  }
  double k_lo = options.k_min, k_hi = options.k_max;
  if (k_lo == 0.0) {
    const double w = ReferenceFrequency(rotor);
    k_lo = 1e-3 * rotor.total_mass * w * w;
    k_hi = 1e3 * rotor.total_mass * w * w;
  }
  const Eigen::MatrixXd K0(rotor.K0);
  const Eigen::MatrixXd inertia = Eigen::MatrixXd(rotor.M) - Eigen::MatrixXd(rotor.Jp);
  for (int i = 0; i < options.points; ++i) {
    const double k = k_lo * std::pow(k_hi / k_lo, static_cast<double>(i) / (options.points - 1));
    Eigen::MatrixXd K = K0;
    for (int node : map.nodes) K(2 * (node - 1), 2 * (node - 1)) += k;
    // (M − Jp) φ = ν K φ, K ≻ 0: critical speeds p = 1/√ν for ν > 0.
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(inertia, K);
    if (eig.info() != Eigen::Success) {
      throw std::runtime_error(
          rotor.spec.source +
          ": critical-speed map: eigensolver failed at k = " + std::to_string(k) + " N/m");
    }
    std::vector<double> speeds;
    const Eigen::VectorXd nu = eig.eigenvalues();
    const double nu_max = nu.cwiseAbs().maxCoeff();
    for (int j = 0; j < nu.size(); ++j)
      if (nu[j] > 1e-14 * nu_max) speeds.push_back(1.0 / std::sqrt(nu[j]));
    std::sort(speeds.begin(), speeds.end());
    if (static_cast<int>(speeds.size()) > options.count) speeds.resize(options.count);
    map.stiffness.push_back(k);
    map.speeds.push_back(std::move(speeds));
  }
  return map;
}

}  // namespace gyrosyn::model
