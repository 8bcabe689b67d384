// The full FE model as an affine LPV plant (docs/model.md):
//   x = [q_h; q_v; q̇_h; q̇_v] (8n states),
//   A0 = [[0, I], [−M⁻¹K, −M⁻¹C]] with K = [[Kh, Khv], [Kvh, Kv]],
//   C = [[C_m + Ch, Chv], [Cvh, C_m + Cv]] (modal damping C_m, support damping and cross terms),
//   A1 = −M⁻¹ G(p)/p in the velocity rows, G(p)/p = [[0, −Jp], [Jp, 0]],
//   B = [0; M⁻¹F], C = [Cq 0], Cv = [0 Cq], Bd = unbalance force [f_h, f_v] at the node.
#include <Eigen/SparseCholesky>

#include <stdexcept>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {

LpvPlant FullModel(const RotorModel& rotor) {
  const int N = rotor.dofs_per_plane;  // 2n per plane
  const int nq = 2 * N;                // q = [q_h; q_v]
  const int nx = 2 * nq;
  const int nb = rotor.num_bearings(), ns = rotor.num_sensors();

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> mass(rotor.M);
  if (mass.info() != Eigen::Success) {
    throw std::runtime_error(rotor.spec.source + ": mass matrix is not positive definite");
  }
  const Eigen::MatrixXd MinvKh = mass.solve(Eigen::MatrixXd(rotor.Kh));
  const Eigen::MatrixXd MinvKv = mass.solve(Eigen::MatrixXd(rotor.Kv));
  const Eigen::MatrixXd Cm = rotor.DampingDense();
  const Eigen::MatrixXd MinvCh = mass.solve(Cm + Eigen::MatrixXd(rotor.supports.Ch));
  const Eigen::MatrixXd MinvCv = mass.solve(Cm + Eigen::MatrixXd(rotor.supports.Cv));
  const Eigen::MatrixXd MinvJp = mass.solve(Eigen::MatrixXd(rotor.Jp));
  const Eigen::MatrixXd MinvF = mass.solve(rotor.F);

  LpvPlant plant;
  plant.A0 = Eigen::MatrixXd::Zero(nx, nx);
  plant.A0.topRightCorner(nq, nq).setIdentity();
  plant.A0.block(nq, 0, N, N) = -MinvKh;
  plant.A0.block(nq + N, N, N, N) = -MinvKv;
  plant.A0.block(nq, nq, N, N) = -MinvCh;
  plant.A0.block(nq + N, nq + N, N, N) = -MinvCv;
  if (rotor.supports.cross_coupled) {
    plant.A0.block(nq, N, N, N) = -mass.solve(Eigen::MatrixXd(rotor.supports.Khv));
    plant.A0.block(nq + N, 0, N, N) = -mass.solve(Eigen::MatrixXd(rotor.supports.Kvh));
    plant.A0.block(nq, nq + N, N, N) = -mass.solve(Eigen::MatrixXd(rotor.supports.Chv));
    plant.A0.block(nq + N, nq, N, N) = -mass.solve(Eigen::MatrixXd(rotor.supports.Cvh));
  }

  // Horizontal plane receives +p Jp q̇_v, vertical −p Jp q̇_h (docs/model.md).
  plant.A1 = Eigen::MatrixXd::Zero(nx, nx);
  plant.A1.block(nq, nq + N, N, N) = MinvJp;
  plant.A1.block(nq + N, nq, N, N) = -MinvJp;

  plant.B = Eigen::MatrixXd::Zero(nx, 2 * nb);
  plant.B.block(nq, 0, N, nb) = MinvF;
  plant.B.block(nq + N, nb, N, nb) = MinvF;

  plant.C = Eigen::MatrixXd::Zero(2 * ns, nx);
  plant.C.block(0, 0, ns, N) = rotor.Cq;
  plant.C.block(ns, N, ns, N) = rotor.Cq;
  plant.Cv = Eigen::MatrixXd::Zero(2 * ns, nx);
  plant.Cv.block(0, nq, ns, N) = rotor.Cq;
  plant.Cv.block(ns, nq + N, ns, N) = rotor.Cq;

  plant.Bd = Eigen::MatrixXd::Zero(nx, 2);
  if (rotor.unbalance_dof >= 0) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(N);
    e[rotor.unbalance_dof] = 1.0;
    const Eigen::VectorXd Minv_e = mass.solve(e);
    plant.Bd.block(nq, 0, N, 1) = Minv_e;
    plant.Bd.block(nq + N, 1, N, 1) = Minv_e;
  }

  plant.pmax = rotor.spec.max_speed;
  plant.ki = rotor.bearings.ki;
  plant.modes_per_plane = 0;
  plant.method = "full";
  plant.state_scale = Eigen::VectorXd::Ones(nx);
  return plant;
}

}  // namespace gyrosyn::model
