// Per-plane balanced and coprime-factor balanced truncation with the gyro channel (and the
// cross-coupled supports' channel) kept (docs/model.md).
//
// Each plane (no gyro terms) is reduced as one LTI system with inputs [u, w̃, d] and outputs
// [y, z̃, yv]. The gyro channel is factored through Jp = L Lᵀ (L: 2n×k, k = rank Jp):
//   w̃ enters as Bw L √pmax, z̃ = √pmax Lᵀ Cz x,
// so that p·Bw Jp Cz = (p / pmax)·(Bw L √pmax)(√pmax Lᵀ Cz) and the reconnection
//   A1 = [[0, B̃w,h C̃z,v], [−B̃w,v C̃z,h, 0]] / pmax
// is exact for the reduced planes whatever the truncation (every input/output of the plane goes
// through the same projection).
//
// Cross-coupled supports are reconnected the same way, in A0. With S (2n×s) selecting the
// displacement DOFs of the s cross-coupled supports and per support the reference stiffness
// k_j = max(|k_hv|, |k_vh|, pmax |c_hv|, pmax |c_vh|), each plane gets the input
// w̃_c = Bw S √k (support forces), and the outputs z̃_d = √k Sᵀ Cd (displacements) and
// z̃_v = √k / pmax Sᵀ Cz (velocities), so that
//   −Bw_h (Khv Cd_v + Chv Cz_v) = −B̃c,h (diag(k_hv/k) z̃_d,v + diag(pmax c_hv/k) z̃_v,v)
// after any truncation. These channels exist only when a support is cross coupled, and carry the
// gyro weight.
//
// Channel weights decide what the truncation keeps. u and y are normalised by the
// reference values of docs/synthesis.md (i_ref = 0.5 A, y_ref = 1e-4 m); the gyro channel, whose
// loop gain at pmax is 1 in the units above, is weighted by kGyroWeight on each side; d (unbalance
// force) and yv (sensor velocity) are carried with a negligible weight: projected, not influencing
// the truncation. Measured on the MBC500 stand-in (band error of the left horizontal current →
// sensor response over 10–2000 rad/s, r = 3, p = 0 / 628 / 1571 rad/s): gyro weight 1 → 14 % (the
// stiff conical mode, strongly coupled gyroscopically, displaces the rigid-body mirror poles); 0.1
// → 0.7 / 0.7 / 1.3 %; 0.03 → 0.65 / 0.69 / 1.2 %; 0.01 → same. Weighting yv like y (v_ref = 0.1
// m/s) lets the high modes' velocities dominate (13.5 %), hence passive.
//
// `coprime`: left coprime factorisation with inner denominator, G = R⁻¹Q, and Balance & Truncate
// of [Q R] (SLICOT AB09FD). It is not scale invariant: the plane is scaled so that the Hankel norm
// of its stable part equals 1, the Hankel norm of the inner factor. (For much smaller scalings the
// method degenerates to the stable/unstable split of `balanced`; for much larger ones R is
// truncated and the unstable poles are lost.)
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/state_space.h"
#include "reduction_internal.h"

namespace gyrosyn::model::internal {
namespace {

constexpr double kCurrentRef = 0.5;        // A    (docs/synthesis.md i_ref)
constexpr double kDisplacementRef = 1e-4;  // m   (docs/synthesis.md y_ref)
constexpr double kGyroWeight = 0.03;       // on w̃ and on z̃ (see the file comment)
constexpr double kPassiveWeight = 1e-6;    // weight of projected-only channels (d, yv)
// Large planes are first truncated modally to PreModes(r) modes (exact for the default rotor,
// whose planes have 6 modes), so the dense O(n³) balanced truncation stays cheap on fine meshes.
// Only damped modes are kept: modes above the damped free–free set have no projected damping,
// i.e. poles on the imaginary axis, which AB09MD/AB09FD cannot treat as stable.
int PreModes(const RotorModel& rotor, int r) {
  const int damped = static_cast<int>(rotor.damping_coeffs.size()) + 2;  // + 2 rigid-body modes
  return std::min({rotor.dofs_per_plane, std::max(10 * r, 40), std::max(damped, r)});
}

// A factor L (2n×k) with Φ_hᵀ Jp Φ_v = (Φ_hᵀ L)(Lᵀ Φ_v) for the two planes' (pre-truncated)
// modal bases, without factoring the full 2n×2n Jp: with Q an orthonormal basis of
// span[Φ_h, Φ_v], Φ = Q Qᵀ Φ, so Jp may be replaced by Q (Qᵀ Jp Q) Qᵀ, and the small
// Qᵀ Jp Q = U D Uᵀ gives L = Q U D^½ (positive eigenvalues only; Jp ⪰ 0).
Eigen::MatrixXd GyroFactor(const RotorModel& rotor, const Eigen::MatrixXd& phi_h,
                           const Eigen::MatrixXd& phi_v) {
  Eigen::MatrixXd basis(phi_h.rows(), phi_h.cols() + phi_v.cols());
  basis << phi_h, phi_v;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(basis);
  const int rank = static_cast<int>(qr.rank());
  const Eigen::MatrixXd Q =
      Eigen::MatrixXd(qr.householderQ()) * Eigen::MatrixXd::Identity(basis.rows(), rank);
  const Eigen::MatrixXd JpQ = Q.transpose() * (rotor.Jp * Q);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (JpQ + JpQ.transpose()));
  const Eigen::VectorXd d = eig.eigenvalues();
  const double dmax = d.size() ? d.cwiseAbs().maxCoeff() : 0.0;
  int k = 0;
  for (int i = 0; i < d.size(); ++i)
    if (d(i) > 1e-12 * dmax) ++k;
  Eigen::MatrixXd L(Q.rows(), k);
  int col = 0;
  for (int i = 0; i < d.size(); ++i) {
    if (d(i) > 1e-12 * dmax) L.col(col++) = Q * eig.eigenvectors().col(i) * std::sqrt(d(i));
  }
  return L;
}

struct ReducedPlane {
  Eigen::MatrixXd A, Bu, Bw, Bd, Cy, Cz, Cyv;  // Bw, Cz in the factored gyro units (w̃, z̃)
  Eigen::MatrixXd Bc, Cc_d, Cc_v;              // cross-coupled supports' channels (empty when none)
};

// The cross-coupled supports' channel of the file comment: S (2n×s) and √k_j.
struct CouplingChannel {
  Eigen::MatrixXd S;                       // (2n×s) selection of the displacement DOFs
  Eigen::VectorXd root_k;                  // (s) √k_j
  Eigen::VectorXd k_hv, k_vh, c_hv, c_vh;  // (s) per support, in the order of S
  int size() const { return static_cast<int>(S.cols()); }
};

CouplingChannel MakeCouplingChannel(const RotorModel& rotor, double pmax) {
  CouplingChannel ch;
  std::vector<const SupportSpec*> coupled;
  for (const SupportSpec& s : rotor.spec.supports)
    if (s.cross_coupled()) coupled.push_back(&s);
  const int s = static_cast<int>(coupled.size());
  ch.S = Eigen::MatrixXd::Zero(rotor.dofs_per_plane, s);
  ch.root_k.resize(s);
  ch.k_hv.resize(s);
  ch.k_vh.resize(s);
  ch.c_hv.resize(s);
  ch.c_vh.resize(s);
  for (int j = 0; j < s; ++j) {
    const SupportSpec& sp = *coupled[j];
    ch.S(2 * (sp.node - 1), j) = 1.0;
    const double k = std::max(
        {std::abs(sp.k_hv), std::abs(sp.k_vh), pmax * std::abs(sp.c_hv), pmax * std::abs(sp.c_vh)});
    ch.root_k(j) = std::sqrt(k);
    ch.k_hv(j) = sp.k_hv;
    ch.k_vh(j) = sp.k_vh;
    ch.c_hv(j) = sp.c_hv;
    ch.c_vh(j) = sp.c_vh;
  }
  return ch;
}

// Poles that AB09MD keeps in its unstable part: Re λ ≥ −√eps (its boundary for ALPHA = 0).
int CountUnstable(const Eigen::MatrixXd& A) {
  const double boundary = -std::sqrt(std::numeric_limits<double>::epsilon());
  const Eigen::VectorXcd ev = Eigenvalues(A);
  int count = 0;
  for (int i = 0; i < ev.size(); ++i)
    if (ev(i).real() >= boundary) ++count;
  return count;
}

ReducedPlane ReducePlane(const RotorModel& rotor, const PlaneModel& full, int plane, bool coprime,
                         int r, const Eigen::MatrixXd& Lw, const CouplingChannel& coupling,
                         double pmax) {
  const int nb = rotor.num_bearings(), ns = rotor.num_sensors(), k = static_cast<int>(Lw.cols());
  const bool unbalance = rotor.unbalance_dof >= 0;
  const int nd = unbalance ? 1 : 0;
  const int sc = coupling.size();
  const int n = static_cast<int>(full.A.rows());
  const char* plane_name = plane == 0 ? "horizontal" : "vertical";

  const int unstable = CountUnstable(full.A);
  if (2 * r < unstable) {
    throw std::invalid_argument(rotor.spec.source + ": modes_per_plane = " + std::to_string(r) +
                                ": the " + plane_name + " plane has " + std::to_string(unstable) +
                                " unstable poles, which balanced truncation keeps whole: need "
                                "2r >= " +
                                std::to_string(unstable));
  }

  StateSpace sys;
  sys.A = full.A;
  sys.B = Eigen::MatrixXd::Zero(n, nb + k + nd + sc);
  sys.B.leftCols(nb) = full.Bu * kCurrentRef;
  sys.B.middleCols(nb, k) = full.Bw * Lw * kGyroWeight;
  if (unbalance) sys.B.col(nb + k) = full.Bw.col(rotor.unbalance_dof) * kPassiveWeight;
  const Eigen::MatrixXd Sk = coupling.S * coupling.root_k.asDiagonal();  // S √k
  if (sc > 0) sys.B.rightCols(sc) = full.Bw * Sk * kGyroWeight;
  sys.C = Eigen::MatrixXd::Zero(ns + k + ns + 2 * sc, n);
  sys.C.topRows(ns) = full.Cy / kDisplacementRef;
  sys.C.middleRows(ns, k) = Lw.transpose() * full.Cz * kGyroWeight;
  sys.C.middleRows(ns + k, ns) = full.Cyv * kPassiveWeight;
  if (sc > 0) {
    sys.C.middleRows(2 * ns + k, sc) = Sk.transpose() * full.Cd * kGyroWeight;
    sys.C.bottomRows(sc) = Sk.transpose() * full.Cz * (kGyroWeight / pmax);
  }
  sys.D = Eigen::MatrixXd::Zero(sys.C.rows(), sys.B.cols());

  ReductionResult res = BalancedTruncation(sys, 2 * r);
  if (coprime && res.ok) {
    // Scale G so that the Hankel norm of its stable part (from AB09MD) is 1.
    const double scale = res.hsv.size() > 0 && res.hsv(0) > 0.0 ? 1.0 / res.hsv(0) : 1.0;
    sys.B *= scale;
    res = CoprimeBalancedTruncation(sys, 2 * r);
    res.reduced.B /= scale;
  }
  if (!res.ok) {
    throw std::runtime_error(rotor.spec.source + ": " + plane_name +
                             " plane reduction failed: " + res.message);
  }
  const StateSpace& red = res.reduced;
  ReducedPlane out;
  out.A = red.A;
  out.Bu = red.B.leftCols(nb) / kCurrentRef;
  out.Bw = red.B.middleCols(nb, k) / kGyroWeight;
  out.Bd = unbalance ? Eigen::MatrixXd(red.B.col(nb + k) / kPassiveWeight)
                     : Eigen::MatrixXd::Zero(2 * r, 1);
  out.Cy = red.C.topRows(ns) * kDisplacementRef;
  out.Cz = red.C.middleRows(ns, k) / kGyroWeight;
  out.Cyv = red.C.middleRows(ns + k, ns) / kPassiveWeight;
  if (sc > 0) {
    out.Bc = red.B.rightCols(sc) / kGyroWeight;                 // B̃c = Wᵀ Bw S √k
    out.Cc_d = red.C.middleRows(2 * ns + k, sc) / kGyroWeight;  // √k Sᵀ Cd V
    out.Cc_v = red.C.bottomRows(sc) / kGyroWeight;              // √k / pmax Sᵀ Cz V
  }
  return out;
}

}  // namespace

LpvPlant ReduceBalancedPlanes(const RotorModel& rotor, bool coprime, int r) {
  CheckModesPerPlane(rotor, r);
  const double pmax = rotor.spec.max_speed > 0.0 ? rotor.spec.max_speed : 1.0;
  const int modes = PreModes(rotor, r);
  const PlaneModel full_h = ModalPlane(rotor, 0, modes);
  const PlaneModel full_v = ModalPlane(rotor, 1, modes);
  const Eigen::MatrixXd Lw =
      GyroFactor(rotor, full_h.Cz.rightCols(modes), full_v.Cz.rightCols(modes)) * std::sqrt(pmax);
  const CouplingChannel coupling = MakeCouplingChannel(rotor, pmax);
  const ReducedPlane h = ReducePlane(rotor, full_h, 0, coprime, r, Lw, coupling, pmax);
  const ReducedPlane v = ReducePlane(rotor, full_v, 1, coprime, r, Lw, coupling, pmax);
  const PlaneBlocks hb{h.A, h.Bu, h.Cy, h.Cyv, h.Bd.col(0)};
  const PlaneBlocks vb{v.A, v.Bu, v.Cy, v.Cyv, v.Bd.col(0)};
  Eigen::MatrixXd couple_hv, couple_vh;
  if (coupling.size() > 0) {
    // −Bw_h (Khv Cd_v + Chv Cz_v) = −B̃c,h (diag(k_hv / k) z̃_d,v + diag(pmax c_hv / k) z̃_v,v).
    const Eigen::ArrayXd k = coupling.root_k.array().square();
    const Eigen::VectorXd khv = (coupling.k_hv.array() / k).matrix();
    const Eigen::VectorXd kvh = (coupling.k_vh.array() / k).matrix();
    const Eigen::VectorXd chv = (pmax * coupling.c_hv.array() / k).matrix();
    const Eigen::VectorXd cvh = (pmax * coupling.c_vh.array() / k).matrix();
    couple_hv = -h.Bc * (khv.asDiagonal() * v.Cc_d + chv.asDiagonal() * v.Cc_v);
    couple_vh = -v.Bc * (kvh.asDiagonal() * h.Cc_d + cvh.asDiagonal() * h.Cc_v);
  }
  // In the factored gyro units p·Bw Jp Cz = (p / pmax)·B̃w C̃z (file comment).
  return ConnectPlanes(rotor, hb, vb, h.Bw * v.Cz / pmax, v.Bw * h.Cz / pmax, couple_hv, couple_vh,
                       r, coprime ? "coprime" : "balanced");
}

}  // namespace gyrosyn::model::internal
