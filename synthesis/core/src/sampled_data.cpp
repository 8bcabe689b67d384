#include "gyrosyn/synthesis/sampled_data.h"

#include <algorithm>
#include <cassert>

#include <unsupported/Eigen/MatrixFunctions>

namespace gyrosyn::synthesis {
namespace {

// Row k and weight t with value = (1 − t)·v[k] + t·v[k+1] (clamped outside).
void Bracket(const std::vector<double>& speeds, double p, size_t* k, double* t) {
  assert(!speeds.empty());
  if (speeds.size() == 1 || p <= speeds.front()) {
    *k = 0;
    *t = 0.0;
    return;
  }
  if (p >= speeds.back()) {
    *k = speeds.size() - 2;
    *t = 1.0;
    return;
  }
  const size_t hi = std::upper_bound(speeds.begin(), speeds.end(), p) - speeds.begin();
  *k = hi - 1;
  *t = (p - speeds[*k]) / (speeds[hi] - speeds[*k]);
}

Eigen::MatrixXd Blend(const std::vector<Eigen::MatrixXd>& v, size_t k, double t) {
  if (v.size() == 1) return v[0];
  return (1.0 - t) * v[k] + t * v[k + 1];
}

}  // namespace

ZohDiscretisation ZohDiscretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double Ts) {
  assert(Ts > 0.0 && A.rows() == A.cols() && B.rows() == A.rows());
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * Ts;
  M.topRightCorner(n, m) = B * Ts;
  const Eigen::MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

void DiscreteController::At(double p, Eigen::MatrixXd* Phi_p, Eigen::MatrixXd* Gamma_p,
                            Eigen::MatrixXd* Ld_p, Eigen::MatrixXd* K_p) const {
  size_t k = 0;
  double t = 0.0;
  Bracket(speeds, p, &k, &t);
  if (Phi_p) *Phi_p = Blend(Phi, k, t);
  if (Gamma_p) *Gamma_p = Blend(Gamma, k, t);
  if (Ld_p) *Ld_p = Blend(Ld, k, t);
  if (K_p) *K_p = Blend(K, k, t);
}

void DiscreteController::Step(Eigen::VectorXd* state, const Eigen::VectorXd& y, double p,
                              Eigen::VectorXd* u) const {
  const int n = states(), nu = inputs();
  assert(state->size() == n + nu && y.size() == outputs());
  Eigen::MatrixXd Phi_p, Gamma_p, Ld_p, K_p;
  At(p, &Phi_p, &Gamma_p, &Ld_p, &K_p);
  const Eigen::VectorXd xhat = state->head(n);
  const Eigen::VectorXd uk = state->tail(nu);
  *u = uk;
  const Eigen::VectorXd innovation = y - C * xhat;
  const Eigen::VectorXd next = Phi_p * xhat + Gamma_p * uk + Ld_p * innovation;
  state->head(n) = next;
  state->tail(nu) = K_p * next;
}

void DiscreteController::ClosedLoopParts(double p, Eigen::MatrixXd* Acz,
                                         Eigen::MatrixXd* Bcz) const {
  const int n = states(), nu = inputs();
  Eigen::MatrixXd Phi_p, Gamma_p, Ld_p, K_p;
  At(p, &Phi_p, &Gamma_p, &Ld_p, &K_p);
  const Eigen::MatrixXd F = Phi_p - Ld_p * C;
  Acz->resize(n + nu, n + nu);
  Acz->topLeftCorner(n, n) = F;
  Acz->topRightCorner(n, nu) = Gamma_p;
  Acz->bottomLeftCorner(nu, n) = K_p * F;
  Acz->bottomRightCorner(nu, nu) = K_p * Gamma_p;
  Bcz->resize(n + nu, outputs());
  Bcz->topRows(n) = Ld_p;
  Bcz->bottomRows(nu) = K_p * Ld_p;
}

DiscreteController DiscretiseObserverController(const ContinuousObserverTable& table, double Ts) {
  assert(Ts > 0.0 && !table.speeds.empty());
  DiscreteController c;
  c.sample_time = Ts;
  c.speeds = table.speeds;
  c.C = table.C;
  const Eigen::Index n = table.B.rows(), nu = table.B.cols(), ny = table.C.rows();
  for (size_t k = 0; k < table.speeds.size(); ++k) {
    Eigen::MatrixXd BL(n, nu + ny);
    BL << table.B, table.L[k];
    const ZohDiscretisation zoh = ZohDiscretise(table.A[k], BL, Ts);
    c.Phi.push_back(zoh.Phi);
    c.Gamma.push_back(zoh.Gamma.leftCols(nu));
    c.Ld.push_back(zoh.Gamma.rightCols(ny));
    c.K.push_back(table.K[k]);
  }
  return c;
}

SensitivityLoop SampledSensitivityLoop(const ZohDiscretisation& truth, const Eigen::MatrixXd& Ct,
                                       const DiscreteController& controller, double p_controller) {
  const Eigen::Index nt = truth.Phi.rows(), nu = truth.Gamma.cols();
  const Eigen::Index nz = controller.states() + controller.inputs();
  Eigen::MatrixXd Acz, Bcz;
  controller.ClosedLoopParts(p_controller, &Acz, &Bcz);
  SensitivityLoop loop;
  loop.sample_time = controller.sample_time;
  loop.A = Eigen::MatrixXd::Zero(nt + nz, nt + nz);
  loop.A.topLeftCorner(nt, nt) = truth.Phi;
  loop.A.block(0, nt + controller.states(), nt, nu) = truth.Gamma;
  loop.A.bottomLeftCorner(nz, nt) = Bcz * Ct;
  loop.A.bottomRightCorner(nz, nz) = Acz;
  loop.B = Eigen::MatrixXd::Zero(nt + nz, nu);
  loop.B.topRows(nt) = truth.Gamma;
  loop.C = Eigen::MatrixXd::Zero(nu, nt + nz);
  loop.C.rightCols(nu) = Eigen::MatrixXd::Identity(nu, nu);
  return loop;
}

}  // namespace gyrosyn::synthesis
