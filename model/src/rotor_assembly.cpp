// Finite-element assembly of the rotor (docs/model.md, docs/rotors.md): lumped elements joined by
// massless Euler–Bernoulli beams, optional distributed-mass shaft segments (Euler–Bernoulli or
// Timoshenko), rigid disks, passive supports, AMB linearisation, modal damping on the free–free
// flexible modes, actuator and sensor maps.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "gyrosyn/model/rotor.h"
#include "rotor_internal.h"
#include "sparse_modes.h"

namespace gyrosyn::model {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;
using Matrix4 = Eigen::Matrix4d;

// Number of modes of (K0, M) computed by the sparse path (nodes > kDenseNodeLimit).
constexpr int kDenseNodeLimit = 200;
constexpr int kSparseModeCount = 24;

// Euler–Bernoulli beam stiffness for DOFs [w1, θ1, w2, θ2] (docs/model.md).
Matrix4 BeamStiffness(double EI, double a) {
  Matrix4 k;
  k << 12, 6 * a, -12, 6 * a,               //
      6 * a, 4 * a * a, -6 * a, 2 * a * a,  //
      -12, -6 * a, 12, -6 * a,              //
      6 * a, 2 * a * a, -6 * a, 4 * a * a;
  return EI / (a * a * a) * k;
}

// Consistent translational mass of a uniform beam element (mass per length mu).
Matrix4 ConsistentMass(double mu, double L) {
  Matrix4 m;
  m << 156, 22 * L, 54, -13 * L,              //
      22 * L, 4 * L * L, 13 * L, -3 * L * L,  //
      54, 13 * L, 156, -22 * L,               //
      -13 * L, -3 * L * L, -22 * L, 4 * L * L;
  return mu * L / 420.0 * m;
}

// ∫ N'ᵀ N' dx · density: consistent rotary (Rayleigh) inertia for density ρI, and the consistent
// polar-inertia (gyroscopic) matrix for density ρIp = 2ρI.
Matrix4 ConsistentRotary(double density, double L) {
  Matrix4 m;
  m << 36, 3 * L, -36, 3 * L,            //
      3 * L, 4 * L * L, -3 * L, -L * L,  //
      -36, -3 * L, 36, -3 * L,           //
      3 * L, -L * L, -3 * L, 4 * L * L;
  return density / (30.0 * L) * m;
}

// Timoshenko beam element (Nelson 1980; Friedman & Kosmatka 1993) with shear parameter
// Φ = 12 EI / (κ G A L²): stiffness, consistent translational mass (density mu = ρA) and
// consistent rotary matrix (density ρI, or ρIp for the gyroscopic matrix). Φ = 0 gives the
// Euler–Bernoulli matrices above.
Matrix4 TimoshenkoStiffness(double EI, double L, double phi) {
  Matrix4 k;
  k << 12, 6 * L, -12, 6 * L,                               //
      6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L,  //
      -12, -6 * L, 12, -6 * L,                              //
      6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L;
  return EI / ((1 + phi) * L * L * L) * k;
}

Matrix4 TimoshenkoMass(double mu, double L, double phi) {
  const double f2 = phi * phi;
  const double a = 13.0 / 35 + 7 * phi / 10 + f2 / 3,
               b = (11.0 / 210 + 11 * phi / 120 + f2 / 24) * L;
  const double c = 9.0 / 70 + 3 * phi / 10 + f2 / 6, d = (13.0 / 420 + 3 * phi / 40 + f2 / 24) * L;
  const double e = (1.0 / 105 + phi / 60 + f2 / 120) * L * L;
  const double f = (1.0 / 140 + phi / 60 + f2 / 120) * L * L;
  Matrix4 m;
  m << a, b, c, -d,  //
      b, e, d, -f,   //
      c, d, a, -b,   //
      -d, -f, -b, e;
  return mu * L / ((1 + phi) * (1 + phi)) * m;
}

Matrix4 TimoshenkoRotary(double density, double L, double phi) {
  const double a = 6.0 / 5, b = (1.0 / 10 - phi / 2) * L;
  const double e = (2.0 / 15 + phi / 6 + phi * phi / 3) * L * L;
  const double f = (-1.0 / 30 - phi / 6 + phi * phi / 6) * L * L;
  Matrix4 m;
  m << a, b, -a, b,   //
      b, e, -b, f,    //
      -a, -b, a, -b,  //
      b, f, -b, e;
  return density / ((1 + phi) * (1 + phi) * L) * m;
}

void AddBlock(Triplets& t, int node, const Matrix4& block) {
  const int base = 2 * node;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (block(i, j) != 0.0) t.emplace_back(base + i, base + j, block(i, j));
}

Eigen::SparseMatrix<double> FromTriplets(int n, const Triplets& t) {
  Eigen::SparseMatrix<double> m(n, n);
  m.setFromTriplets(t.begin(), t.end());
  m.makeCompressed();
  return m;
}

// Shift for the sparse shift-invert eigensolver: −1 % of the Rayleigh quotient of a smooth
// bending shape, M-orthogonalised against the two rigid modes (an upper bound on the first
// flexible eigenvalue, so K0 − σM is positive definite and the rigid modes stay the nearest).
double EstimateShift(const Eigen::SparseMatrix<double>& K0, const Eigen::SparseMatrix<double>& M,
                     const Eigen::VectorXd& x) {
  const int n = static_cast<int>(x.size());
  Eigen::VectorXd r1 = Eigen::VectorXd::Zero(2 * n), r2 = r1, v = r1;
  const double c = x.mean();
  for (int i = 0; i < n; ++i) {
    const double s = x[i] - c;
    r1[2 * i] = 1.0;
    r2[2 * i] = s;
    r2[2 * i + 1] = 1.0;
    v[2 * i] = s * s;
    v[2 * i + 1] = 2.0 * s;
  }
  auto mdot = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return a.dot(M * b); };
  r2 -= mdot(r1, r2) / mdot(r1, r1) * r1;
  v -= mdot(r1, v) / mdot(r1, r1) * r1;
  v -= mdot(r2, v) / mdot(r2, r2) * r2;
  const double rq = v.dot(K0 * v) / mdot(v, v);
  return rq > 0.0 && std::isfinite(rq) ? -0.01 * rq : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

void RequireMagneticBearings(const RotorModel& rotor, const std::string& where) {
  if (rotor.has_magnetic_bearings()) return;
  throw std::invalid_argument(
      rotor.spec.source + ": " + where +
      " needs magnetic bearings to control, but the rotor has none (no [bearings] table): a "
      "rotor on passive supports alone can be analysed with `gyrosyn model`, not reduced or "
      "controlled");
}

Eigen::MatrixXd RotorModel::DampingDense() const {
  const Eigen::MatrixXd MPhi = M * damping_modes;
  return MPhi * damping_coeffs.asDiagonal() * MPhi.transpose();
}

RotorModel AssembleRotor(const RotorSpec& spec) {
  internal::ValidateRotorSpec(spec);

  RotorModel model;
  model.spec = spec;
  const int n = internal::NodeCount(spec);
  const int N = 2 * n;
  model.nodes = n;
  model.dofs_per_plane = N;
  model.node_positions = Eigen::VectorXd::Zero(n);

  Triplets tm, tk, tj;
  const double E = spec.youngs_modulus, rho = spec.density;

  // Lumped elements at their centre nodes, joined by massless beams of length a_k.
  const int n0 = static_cast<int>(spec.elements.size());
  const double EI_shaft = E * M_PI * std::pow(spec.shaft_diameter, 4) / 64.0;
  for (int k = 0; k < n0; ++k) {
    const ElementSpec& e = spec.elements[k];
    const double m = e.mass ? *e.mass : rho * M_PI * e.radius * e.radius * e.length;
    const double jd = m * (3.0 * e.radius * e.radius + e.length * e.length) / 12.0;
    const double jp = m * e.radius * e.radius / 2.0;
    tm.emplace_back(2 * k, 2 * k, m);
    tm.emplace_back(2 * k + 1, 2 * k + 1, jd);
    tj.emplace_back(2 * k + 1, 2 * k + 1, jp);
    if (k == 0) {
      model.node_positions[0] = e.length / 2.0;
    } else {
      const double a = (spec.elements[k - 1].length + e.length) / 2.0;
      model.node_positions[k] = model.node_positions[k - 1] + a;
      AddBlock(tk, k - 1, BeamStiffness(EI_shaft, a));
    }
  }

  // Distributed shaft segments continue the chain from the last node.
  int node = n0 > 0 ? n0 - 1 : 0;
  for (const ShaftSegmentSpec& s : spec.shaft_segments) {
    const double d = s.diameter;
    const double area = M_PI * d * d / 4.0, I = M_PI * std::pow(d, 4) / 64.0;
    const double L = s.length / s.elements;
    Matrix4 ke = BeamStiffness(E * I, L);
    Matrix4 me = ConsistentMass(rho * area, L) + ConsistentRotary(rho * I, L);
    Matrix4 je = ConsistentRotary(2.0 * rho * I, L);
    if (s.theory == "timoshenko") {
      // Shear modulus G (default E / 2.6, i.e. ν = 0.3); Cowper's κ for a solid circle.
      const double G = spec.shear_modulus > 0.0 ? spec.shear_modulus : E / 2.6;
      const double nu = E / (2.0 * G) - 1.0;
      const double kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
      const double phi = 12.0 * E * I / (kappa * G * area * L * L);
      ke = TimoshenkoStiffness(E * I, L, phi);
      me = TimoshenkoMass(rho * area, L, phi) + TimoshenkoRotary(rho * I, L, phi);
      je = TimoshenkoRotary(2.0 * rho * I, L, phi);
    }
    for (int e = 0; e < s.elements; ++e, ++node) {
      AddBlock(tk, node, ke);
      AddBlock(tm, node, me);
      AddBlock(tj, node, je);
      model.node_positions[node + 1] = model.node_positions[node] + L;
    }
  }

  // Rigid disks: m on the displacement DOF, I_d on the rotation DOF, I_p in Jp.
  for (const DiskSpec& d : spec.disks) {
    const int dof = 2 * (d.node - 1);
    tm.emplace_back(dof, dof, d.mass);
    if (d.diametral_inertia != 0.0) tm.emplace_back(dof + 1, dof + 1, d.diametral_inertia);
    if (d.polar_inertia != 0.0) tj.emplace_back(dof + 1, dof + 1, d.polar_inertia);
  }

  model.M = FromTriplets(N, tm);
  model.K0 = FromTriplets(N, tk);
  model.Jp = FromTriplets(N, tj);
  model.total_mass = internal::TotalMass(spec);

  // AMB linearisation (docs/model.md) and the direct stiffness of the passive supports.
  model.bearings = internal::LineariseBearings(spec, model.total_mass);
  const int nb = static_cast<int>(spec.bearing_elements.size());
  Triplets th, tv;
  model.F = Eigen::MatrixXd::Zero(N, nb);
  for (int j = 0; j < nb; ++j) {
    const int dof = 2 * (spec.bearing_elements[j] - 1);
    th.emplace_back(dof, dof, -model.bearings.kx_h);
    tv.emplace_back(dof, dof, -model.bearings.kx_v);
    model.F(dof, j) = model.bearings.ki;
  }
  Triplets tch, tcv, tkhv, tkvh, tchv, tcvh;
  for (const SupportSpec& s : spec.supports) {
    const int dof = 2 * (s.node - 1);
    th.emplace_back(dof, dof, s.k_h);
    tv.emplace_back(dof, dof, s.k_v);
    auto add = [dof](Triplets& t, double value) {
      if (value != 0.0) t.emplace_back(dof, dof, value);
    };
    add(tch, s.c_h);
    add(tcv, s.c_v);
    add(tkhv, s.k_hv);
    add(tkvh, s.k_vh);
    add(tchv, s.c_hv);
    add(tcvh, s.c_vh);
    model.supports.damped = model.supports.damped || s.c_h != 0.0 || s.c_v != 0.0;
    model.supports.cross_coupled = model.supports.cross_coupled || s.cross_coupled();
  }
  model.supports.Ch = FromTriplets(N, tch);
  model.supports.Cv = FromTriplets(N, tcv);
  model.supports.Khv = FromTriplets(N, tkhv);
  model.supports.Kvh = FromTriplets(N, tkvh);
  model.supports.Chv = FromTriplets(N, tchv);
  model.supports.Cvh = FromTriplets(N, tcvh);
  model.Kh = model.K0 + FromTriplets(N, th);
  model.Kv = model.K0 + FromTriplets(N, tv);
  model.Kh.makeCompressed();
  model.Kv.makeCompressed();

  const std::vector<int>& sensors =
      spec.sensor_elements.empty() ? spec.bearing_elements : spec.sensor_elements;
  model.Cq = Eigen::MatrixXd::Zero(static_cast<int>(sensors.size()), N);
  for (size_t s = 0; s < sensors.size(); ++s) model.Cq(s, 2 * (sensors[s] - 1)) = 1.0;

  model.unbalance_dof = spec.unbalance_element > 0 ? 2 * (spec.unbalance_element - 1) : -1;

  // Free–free modes of (K0, M) and modal damping on the flexible ones (docs/model.md).
  internal::ModesOptions options;
  options.dense_limit = 2 * kDenseNodeLimit;
  options.count = std::min(N, kSparseModeCount);
  if (n > kDenseNodeLimit) options.shift = EstimateShift(model.K0, model.M, model.node_positions);
  const internal::ModesResult modes = internal::LowestModes(model.K0, model.M, options);
  if (!modes.ok) {
    throw std::runtime_error(spec.source + ": free-free modal analysis failed: " + modes.message);
  }
  const int count = static_cast<int>(modes.eigenvalues.size());
  model.free_free.resize(count);
  for (int i = 0; i < count; ++i)
    model.free_free[i] = std::sqrt(std::max(modes.eigenvalues[i], 0.0));
  // The free shaft has exactly two rigid-body modes per plane (translation and tilt: K0's null
  // space), the two lowest; their computed ω is rounding noise (0.002–0.009 rad/s on the
  // compressor's meshes). Every other mode is flexible and damped. (A rule relative to the
  // highest frequency, ω < 1e-3·ω_max, took the first bending mode of a fine Timoshenko mesh for
  // a rigid one: with 156 elements ω_max exceeds 3.7e6 rad/s, and the 3719 rad/s mode lost its
  // damping.) Should the two lowest not stand apart from the third, the relative rule decides.
  std::vector<int> flexible;
  const bool two_rigid = count >= 3 && model.free_free[1] < 1e-3 * model.free_free[2];
  const double omega_max = count > 0 ? model.free_free.maxCoeff() : 0.0;
  for (int i = 0; i < count; ++i) {
    const bool rigid =
        two_rigid ? i < 2 : !(model.free_free[i] >= 1e-3 * omega_max && omega_max > 0.0);
    if (!rigid) flexible.push_back(i);
  }
  model.damping_modes.resize(N, static_cast<int>(flexible.size()));
  model.damping_coeffs.resize(static_cast<int>(flexible.size()));
  for (size_t i = 0; i < flexible.size(); ++i) {
    model.damping_modes.col(i) = modes.eigenvectors.col(flexible[i]);
    model.damping_coeffs[i] = 2.0 * spec.modal_damping * model.free_free[flexible[i]];
  }
  return model;
}

}  // namespace gyrosyn::model
