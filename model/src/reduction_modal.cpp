// Per-plane modal truncation and exact gyro / cross-coupled-support reconnection (docs/model.md).
//
// Per plane (no gyro terms): K φ = ω² M φ with K = Kh or Kv (AMB negative stiffness and the
// supports' direct stiffness included), Φᵀ M Φ = I, keep the r smallest ω². With x_p = [ξ; ξ̇]:
//   A_p = [[0, I], [−Ω_r, −Φ_rᵀ C_p Φ_r]],  Bu = [0; Φ_rᵀ F],  Bw = [0; Φ_rᵀ],
//   Cy = [Cq Φ_r, 0],  Cz = [0, Φ_r],  Cd = [Φ_r, 0],  Cyv = [0, Cq Φ_r]
// (C_p = modal damping + the plane's direct support damping). LPV plant x_s = [x_h; x_v]:
//   A0 = [[A_h, −Bw_h (Khv Cd_v + Chv Cz_v)], [−Bw_v (Kvh Cd_h + Cvh Cz_h), A_v]],
//   A1 = [[0, Bw_h Jp Cz_v], [−Bw_v Jp Cz_h, 0]].
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "gyrosyn/model/reduction.h"
#include "reduction_internal.h"
#include "sparse_modes.h"

namespace gyrosyn::model {

std::string ToString(ReductionMethod method) {
  switch (method) {
    case ReductionMethod::kModal:
      return "modal";
    case ReductionMethod::kBalanced:
      return "balanced";
    case ReductionMethod::kCoprime:
      return "coprime";
  }
  return "unknown";
}

const std::vector<ReductionMethod>& AllReductionMethods() {
  static const std::vector<ReductionMethod> all = {
      ReductionMethod::kModal, ReductionMethod::kBalanced, ReductionMethod::kCoprime};
  return all;
}

ReductionMethod ParseReductionMethod(const std::string& name) {
  for (ReductionMethod m : AllReductionMethods()) {
    if (name == ToString(m)) return m;
  }
  throw std::invalid_argument("reduction method '" + name +
                              "': must be one of modal, balanced, coprime");
}

namespace internal {

namespace {

// Dimension above which the lowest modes come from the sparse shift-invert solver.
constexpr int kDenseModesLimit = 400;

void FixSigns(Eigen::MatrixXd* phi) {
  for (int j = 0; j < phi->cols(); ++j) {
    auto col = phi->col(j);
    const double largest = col.cwiseAbs().maxCoeff();
    for (int i = 0; i < col.size(); ++i) {
      if (std::abs(col(i)) >= (1.0 - 1e-6) * largest) {
        if (col(i) < 0.0) col = -col;
        break;
      }
    }
  }
}

}  // namespace

void CheckModesPerPlane(const RotorModel& rotor, int modes_per_plane) {
  const int dofs = rotor.dofs_per_plane;
  if (modes_per_plane < 1 || modes_per_plane > dofs) {
    throw std::invalid_argument(rotor.spec.source +
                                ": modes_per_plane = " + std::to_string(modes_per_plane) +
                                ": must be in 1.." + std::to_string(dofs) +
                                " (2n, n = " + std::to_string(rotor.nodes) + " nodes)");
  }
}

PlaneModes ComputePlaneModes(const RotorModel& rotor, int plane, int count) {
  if (plane != 0 && plane != 1) {
    throw std::invalid_argument("plane must be 0 (horizontal) or 1 (vertical), got " +
                                std::to_string(plane));
  }
  CheckModesPerPlane(rotor, count);
  const Eigen::SparseMatrix<double>& K = plane == 0 ? rotor.Kh : rotor.Kv;
  const int dofs = rotor.dofs_per_plane;
  PlaneModes modes;
  if (dofs <= kDenseModesLimit) {
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd(K),
                                                                  Eigen::MatrixXd(rotor.M));
    if (eig.info() != Eigen::Success) {
      throw std::runtime_error(rotor.spec.source +
                               ": plane eigenproblem K phi = w^2 M phi failed (M not SPD?)");
    }
    modes.omega2 = eig.eigenvalues().head(count);
    modes.phi = eig.eigenvectors().leftCols(count);
  } else {
    // Shift below the spectrum (K0 ⪰ 0, so ω² ≥ −Σ kx / m_node roughly): the modes nearest to
    // the shift are then exactly the lowest ones.
    const double kx = plane == 0 ? rotor.bearings.kx_h : rotor.bearings.kx_v;
    double sigma = 0.0;
    for (int j = 0; j < rotor.num_bearings(); ++j) {
      int dof = 0;
      rotor.F.col(j).cwiseAbs().maxCoeff(&dof);
      sigma -= 2.0 * kx / rotor.M.coeff(dof, dof);
    }
    ModesOptions options;
    options.dense_limit = kDenseModesLimit;
    options.count = count;
    options.shift = sigma < 0.0 ? sigma : -1.0;
    const ModesResult res = LowestModes(K, rotor.M, options);
    if (!res.ok) {
      throw std::runtime_error(rotor.spec.source +
                               ": sparse plane eigenproblem failed: " + res.message);
    }
    std::vector<int> order(res.eigenvalues.size());
    for (int i = 0; i < static_cast<int>(order.size()); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return res.eigenvalues(a) < res.eigenvalues(b); });
    if (static_cast<int>(order.size()) < count) {
      throw std::runtime_error(rotor.spec.source + ": sparse eigensolver returned " +
                               std::to_string(order.size()) + " of " + std::to_string(count) +
                               " modes");
    }
    modes.omega2.resize(count);
    modes.phi.resize(dofs, count);
    for (int i = 0; i < count; ++i) {
      modes.omega2(i) = res.eigenvalues(order[i]);
      modes.phi.col(i) = res.eigenvectors.col(order[i]);
    }
  }
  FixSigns(&modes.phi);
  return modes;
}

Eigen::MatrixXd ProjectedDamping(const RotorModel& rotor, const Eigen::MatrixXd& phi, int plane) {
  Eigen::MatrixXd projected = Eigen::MatrixXd::Zero(phi.cols(), phi.cols());
  if (rotor.damping_modes.cols() > 0) {
    const Eigen::MatrixXd MPhi = rotor.M * phi;                        // (2n×r)
    const Eigen::MatrixXd W = MPhi.transpose() * rotor.damping_modes;  // Φᵀ M Φd (r×k)
    projected = W * rotor.damping_coeffs.asDiagonal() * W.transpose();
  }
  const Eigen::SparseMatrix<double>& Cs = plane == 0 ? rotor.supports.Ch : rotor.supports.Cv;
  if (Cs.nonZeros() > 0) projected += phi.transpose() * (Cs * phi);
  return projected;
}

std::vector<int> CrossCoupledDofs(const RotorModel& rotor) {
  std::vector<int> dofs;
  for (const SupportSpec& s : rotor.spec.supports) {
    if (s.cross_coupled()) dofs.push_back(2 * (s.node - 1));
  }
  std::sort(dofs.begin(), dofs.end());
  return dofs;
}

LpvPlant ConnectPlanes(const RotorModel& rotor, const PlaneBlocks& h, const PlaneBlocks& v,
                       const Eigen::MatrixXd& gyro_hv, const Eigen::MatrixXd& gyro_vh,
                       const Eigen::MatrixXd& couple_hv, const Eigen::MatrixXd& couple_vh,
                       int modes_per_plane, const std::string& method) {
  const int np = static_cast<int>(h.A.rows()), nx = 2 * np;
  const int nb = rotor.num_bearings(), ns = rotor.num_sensors();
  LpvPlant plant;
  plant.A0 = Eigen::MatrixXd::Zero(nx, nx);
  plant.A0.topLeftCorner(np, np) = h.A;
  plant.A0.bottomRightCorner(np, np) = v.A;
  if (couple_hv.size() > 0) plant.A0.topRightCorner(np, np) = couple_hv;
  if (couple_vh.size() > 0) plant.A0.bottomLeftCorner(np, np) = couple_vh;
  plant.A1 = Eigen::MatrixXd::Zero(nx, nx);
  plant.A1.topRightCorner(np, np) = gyro_hv;
  plant.A1.bottomLeftCorner(np, np) = -gyro_vh;
  plant.B = Eigen::MatrixXd::Zero(nx, 2 * nb);
  plant.B.topLeftCorner(np, nb) = h.Bu;
  plant.B.bottomRightCorner(np, nb) = v.Bu;
  plant.C = Eigen::MatrixXd::Zero(2 * ns, nx);
  plant.C.topLeftCorner(ns, np) = h.Cy;
  plant.C.bottomRightCorner(ns, np) = v.Cy;
  plant.Cv = Eigen::MatrixXd::Zero(2 * ns, nx);
  plant.Cv.topLeftCorner(ns, np) = h.Cyv;
  plant.Cv.bottomRightCorner(ns, np) = v.Cyv;
  plant.Bd = Eigen::MatrixXd::Zero(nx, 2);
  plant.Bd.col(0).head(np) = h.bd;
  plant.Bd.col(1).tail(np) = v.bd;
  plant.pmax = rotor.spec.max_speed;
  plant.ki = rotor.bearings.ki;
  plant.modes_per_plane = modes_per_plane;
  plant.method = method;
  plant.state_scale = Eigen::VectorXd::Ones(nx);
  return plant;
}

}  // namespace internal

PlaneModel ModalPlane(const RotorModel& rotor, int plane, int modes) {
  const internal::PlaneModes pm = internal::ComputePlaneModes(rotor, plane, modes);
  const int r = modes;
  const int dofs = rotor.dofs_per_plane;
  const Eigen::MatrixXd& phi = pm.phi;
  PlaneModel p;
  p.omega2 = pm.omega2;
  p.A = Eigen::MatrixXd::Zero(2 * r, 2 * r);
  p.A.topRightCorner(r, r).setIdentity();
  p.A.bottomLeftCorner(r, r) = Eigen::MatrixXd((-pm.omega2).asDiagonal());
  p.A.bottomRightCorner(r, r) = -internal::ProjectedDamping(rotor, phi, plane);
  p.Bu = Eigen::MatrixXd::Zero(2 * r, rotor.num_bearings());
  p.Bu.bottomRows(r) = phi.transpose() * rotor.F;
  p.Bw = Eigen::MatrixXd::Zero(2 * r, dofs);
  p.Bw.bottomRows(r) = phi.transpose();
  p.Cy = Eigen::MatrixXd::Zero(rotor.num_sensors(), 2 * r);
  p.Cy.leftCols(r) = rotor.Cq * phi;
  p.Cz = Eigen::MatrixXd::Zero(dofs, 2 * r);
  p.Cz.rightCols(r) = phi;
  p.Cd = Eigen::MatrixXd::Zero(dofs, 2 * r);
  p.Cd.leftCols(r) = phi;
  p.Cyv = Eigen::MatrixXd::Zero(rotor.num_sensors(), 2 * r);
  p.Cyv.rightCols(r) = rotor.Cq * phi;
  return p;
}

namespace {

LpvPlant ReduceModal(const RotorModel& rotor, int r) {
  const PlaneModel h = ModalPlane(rotor, 0, r);
  const PlaneModel v = ModalPlane(rotor, 1, r);
  const int np = 2 * r, nx = 4 * r;
  auto blocks = [&](const PlaneModel& m) {
    internal::PlaneBlocks b{m.A, m.Bu, m.Cy, m.Cyv, Eigen::VectorXd::Zero(np)};
    if (rotor.unbalance_dof >= 0) b.bd = m.Bw.col(rotor.unbalance_dof);
    return b;
  };
  const Eigen::MatrixXd Jp(rotor.Jp);
  Eigen::MatrixXd couple_hv, couple_vh;
  if (rotor.supports.cross_coupled) {
    const SupportMatrices& s = rotor.supports;
    couple_hv = -h.Bw * (s.Khv * v.Cd + s.Chv * v.Cz);
    couple_vh = -v.Bw * (s.Kvh * h.Cd + s.Cvh * h.Cz);
  }
  LpvPlant plant = internal::ConnectPlanes(rotor, blocks(h), blocks(v), h.Bw * Jp * v.Cz,
                                           v.Bw * Jp * h.Cz, couple_hv, couple_vh, r, "modal");

  // Modal scaling T = diag(|ω_i| on ξ_i, 1 on ξ̇_i) (docs/synthesis.md); guard against ω ≈ 0.
  plant.state_scale = Eigen::VectorXd::Ones(nx);
  const double wmax =
      std::sqrt(std::max(h.omega2.cwiseAbs().maxCoeff(), v.omega2.cwiseAbs().maxCoeff()));
  for (int i = 0; i < r; ++i) {
    plant.state_scale(i) = std::max(std::sqrt(std::abs(h.omega2(i))), 1e-6 * wmax);
    plant.state_scale(np + i) = std::max(std::sqrt(std::abs(v.omega2(i))), 1e-6 * wmax);
    plant.position_states.push_back(i);
  }
  for (int i = 0; i < r; ++i) plant.position_states.push_back(np + i);
  return plant;
}

}  // namespace

LpvPlant ReduceRotor(const RotorModel& rotor, ReductionMethod method, int modes_per_plane) {
  RequireMagneticBearings(rotor, "the plane reduction");
  internal::CheckModesPerPlane(rotor, modes_per_plane);
  switch (method) {
    case ReductionMethod::kModal:
      return ReduceModal(rotor, modes_per_plane);
    case ReductionMethod::kBalanced:
      return internal::ReduceBalancedPlanes(rotor, /*coprime=*/false, modes_per_plane);
    case ReductionMethod::kCoprime:
      return internal::ReduceBalancedPlanes(rotor, /*coprime=*/true, modes_per_plane);
  }
  throw std::invalid_argument("ReduceRotor: unknown reduction method");
}

}  // namespace gyrosyn::model
