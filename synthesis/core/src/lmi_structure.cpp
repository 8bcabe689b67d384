// The gain-scheduled LMIs of docs/synthesis.md#the-lmis as a structured LMI problem (see
// lmi_structure.h).
#include "lmi_structure.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace gyrosyn::synthesis::internal {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

[[noreturn]] void Reject(const std::string& what) {
  throw std::invalid_argument("gain-scheduled synthesis: " + what);
}

std::string Shape(const MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

void CheckMatrix(const MatrixXd& m, long rows, long cols, const std::string& name) {
  if (m.rows() != rows || m.cols() != cols) {
    Reject("plant." + name + ": expected " + std::to_string(rows) + "x" + std::to_string(cols) +
           ", got " + Shape(m));
  }
  if (!m.allFinite()) Reject("plant." + name + ": entries must be finite");
}

// Validates the plant fields the LMIs use.
void CheckPlant(const model::LpvPlant& plant, const SynthesisOptions& opts) {
  const long n = plant.A0.rows();
  if (n <= 0) Reject("plant.A0: the plant has no states");
  CheckMatrix(plant.A0, n, n, "A0");
  CheckMatrix(plant.A1, n, n, "A1");
  if (plant.B.cols() <= 0) Reject("plant.B: the plant has no inputs");
  CheckMatrix(plant.B, n, plant.B.cols(), "B");
  if (plant.C.rows() <= 0) Reject("plant.C: the plant has no outputs");
  CheckMatrix(plant.C, plant.C.rows(), n, "C");
  if (plant.Cv.size() > 0) CheckMatrix(plant.Cv, plant.Cv.rows(), n, "Cv");
  if (!(plant.pmax > 0.0) || !std::isfinite(plant.pmax)) {
    Reject("plant.pmax: must be a positive speed (got " + std::to_string(plant.pmax) + ")");
  }
  if (opts.gamma_mode == GammaMode::kPhysical && !(plant.ki > 0.0 && std::isfinite(plant.ki))) {
    Reject("plant.ki: gamma_mode 'physical' needs a positive current gain (got " +
           std::to_string(plant.ki) + ")");
  }
  if (plant.state_scale.size() != 0) {
    if (plant.state_scale.size() != n) {
      Reject("plant.state_scale: expected " + std::to_string(n) + " entries, got " +
             std::to_string(plant.state_scale.size()));
    }
    if (!plant.state_scale.allFinite() || (plant.state_scale.array() <= 0.0).any()) {
      Reject("plant.state_scale: entries must be positive and finite");
    }
  }
  if (opts.lyapunov == LyapunovStructure::kPaper) {
    const auto& pos = plant.position_states;
    if (pos.empty() || pos.size() % 2 != 0) {
      Reject("lyapunov 'paper' needs a modal plant with position_states (ξ_h, ξ_v), got " +
             std::to_string(pos.size()) + " position states (method '" + plant.method + "')");
    }
    for (size_t i = 0; i < pos.size(); ++i) {
      if (pos[i] < 0 || pos[i] >= n || (i > 0 && pos[i] <= pos[i - 1])) {
        Reject("plant.position_states: indices must be ascending and in [0, " + std::to_string(n) +
               ")");
      }
    }
  }
}

}  // namespace

std::vector<double> SynthesisSpeeds(const model::LpvPlant& plant, const SynthesisOptions& opts) {
  opts.Validate();
  std::vector<double> speeds;
  const int N = opts.grid_points;
  for (int k = 0; k < N; ++k) {
    speeds.push_back(k == N - 1 ? plant.pmax : plant.pmax * k / (N - 1));
  }
  for (double p : opts.extra_speeds) {
    if (!(p >= 0.0 && p <= plant.pmax)) {
      std::ostringstream msg;
      msg << "extra_speeds: " << p << " rad/s is outside [0, pmax = " << plant.pmax << "]";
      Reject(msg.str());
    }
    speeds.push_back(p);
  }
  std::sort(speeds.begin(), speeds.end());
  std::vector<double> unique;
  for (double p : speeds) {
    if (unique.empty() || p - unique.back() > 1e-12 * plant.pmax) unique.push_back(p);
  }
  return unique;
}

GainScheduledStructure BuildStructure(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                      const std::vector<double>& speeds) {
  opts.Validate();
  CheckPlant(plant, opts);
  if (speeds.empty()) Reject("no synthesis speeds");

  GainScheduledStructure s;
  s.structure = opts.lyapunov;
  s.speeds = speeds;
  s.pmax = plant.pmax;
  const int n = plant.states();
  const int nu = plant.inputs();
  s.n = n;
  s.nu = nu;
  s.scale = plant.state_scale.size() == n ? VectorXd(plant.state_scale) : VectorXd::Ones(n);
  const VectorXd& T = s.scale;
  const VectorXd Tinv = T.cwiseInverse();

  // Weights (docs/synthesis.md#the-lmis): Qh = [C / y_ref; Cv / v_ref], R = I / i_ref².
  const Weights& w = opts.weights;
  const int ny = plant.outputs();
  const int nv = static_cast<int>(plant.Cv.rows());
  MatrixXd Qh(ny + nv, n);
  Qh.topRows(ny) = plant.C / w.displacement_ref;
  if (nv > 0) Qh.bottomRows(nv) = plant.Cv / w.velocity_ref;
  const int nq = static_cast<int>(Qh.rows());
  const double Rinv = w.current_ref * w.current_ref;

  s.Bw = opts.gamma_mode == GammaMode::kPhysical ? MatrixXd(plant.B / plant.ki)
                                                 : MatrixXd(MatrixXd::Identity(n, n));
  s.nw = static_cast<int>(s.Bw.cols());
  const int nw = s.nw;

  // Scaled data.
  const MatrixXd A0 = T.asDiagonal() * plant.A0 * Tinv.asDiagonal();
  const MatrixXd A1 = T.asDiagonal() * plant.A1 * Tinv.asDiagonal();
  const MatrixXd B = T.asDiagonal() * plant.B;
  const MatrixXd Qs = Qh * Tinv.asDiagonal();
  // Z = Dz Z̃ Dz with Dz = column norms of T Bw: LMI2 becomes [[Z̃, (T Bw Dz⁻¹)ᵀ], [.., X̃]] and
  // γ = Σ Dz_i² Z̃_ii (for gamma_mode `paper`, T Bw = T spans several decades).
  const MatrixXd TBw = T.asDiagonal() * s.Bw;
  s.z_scale = TBw.colwise().norm().transpose();
  for (int i = 0; i < nw; ++i) {
    if (!(s.z_scale(i) > 0.0)) s.z_scale(i) = 1.0;
  }
  const MatrixXd Bw = TBw * s.z_scale.cwiseInverse().asDiagonal();

  solvers::StructuredLmiProblem& problem = s.problem;
  s.x0 = problem.AddVariable("X0", n, n, true);
  if (opts.lyapunov == LyapunovStructure::kAffine) {
    s.xp = problem.AddVariable("XP", n, n, true);
  } else if (opts.lyapunov == LyapunovStructure::kPaper) {
    const auto& pos = plant.position_states;
    const int r = static_cast<int>(pos.size() / 2);
    s.xp_positions_h.assign(pos.begin(), pos.begin() + r);
    s.xp_positions_v.assign(pos.begin() + r, pos.end());
    s.xp_d.resize(r);
    s.xp_embedding = MatrixXd::Zero(n, r);
    for (int i = 0; i < r; ++i) {
      const int h = s.xp_positions_h[i], v = s.xp_positions_v[i];
      s.xp_d(i) = std::sqrt(T(h) * T(v));
      s.xp_embedding(h, i) = T(h) / s.xp_d(i);
      s.xp_embedding(v, i) = T(v) / s.xp_d(i);
    }
    s.xp = problem.AddVariable("XP11", r, r, true);
  }
  s.y0 = problem.AddVariable("Y0", nu, n, false);
  s.yp = problem.AddVariable("YP", nu, n, false);
  s.z = problem.AddVariable("Z", nw, nw, true);
  problem.AddObjective(s.z, MatrixXd(s.z_scale.cwiseAbs2().asDiagonal()));

  const bool has_rate = opts.lyapunov != LyapunovStructure::kConstant && opts.rate > 0.0;
  const double rate = opts.rate / plant.pmax;  // |θ̇| bound
  std::vector<double> vertices =
      has_rate ? std::vector<double>{-rate, rate} : std::vector<double>{0.0};

  const int m1 = n + nq + nu;
  MatrixXd C1 = MatrixXd::Zero(m1, m1);
  C1.block(n, n, nq, nq).setIdentity();
  C1.block(n + nq, n + nq, nu, nu) = Rinv * MatrixXd::Identity(nu, nu);
  MatrixXd E0 = MatrixXd::Zero(m1, n);
  E0.topRows(n).setIdentity();
  MatrixXd PY = MatrixXd::Zero(m1, nu);
  PY.topRows(n) = -B;
  PY.bottomRows(nu).setIdentity();

  const int m2 = nw + n;
  MatrixXd C2 = MatrixXd::Zero(m2, m2);
  C2.block(nw, 0, n, nw) = Bw;
  C2.block(0, nw, nw, n) = Bw.transpose();
  MatrixXd EZ = MatrixXd::Zero(m2, nw);
  EZ.topRows(nw).setIdentity();
  MatrixXd EX = MatrixXd::Zero(m2, n);
  EX.bottomRows(n).setIdentity();

  for (double p : speeds) {
    const double theta = p / plant.pmax;
    MatrixXd PX = MatrixXd::Zero(m1, n);
    PX.topRows(n) = -(A0 + p * A1);
    PX.middleRows(n, nq) = Qs;
    for (double theta_dot : vertices) {
      const int b = problem.AddBlock(C1);
      if (opts.lyapunov == LyapunovStructure::kAffine) {
        problem.AddTerm(b, PX, E0, {{s.x0, 1.0}, {s.xp, theta}});
        if (theta_dot != 0.0) problem.AddTerm(b, 0.5 * theta_dot * E0, E0, {{s.xp, 1.0}});
      } else {
        problem.AddTerm(b, PX, E0, {{s.x0, 1.0}});
        if (opts.lyapunov == LyapunovStructure::kPaper) {
          const MatrixXd PP = (theta * PX + 0.5 * theta_dot * E0) * s.xp_embedding;
          problem.AddTerm(b, PP, E0 * s.xp_embedding, {{s.xp, 1.0}});
        }
      }
      problem.AddTerm(b, PY, E0, {{s.y0, 1.0}, {s.yp, theta}});
    }
    const int b = problem.AddBlock(C2);
    problem.AddTerm(b, 0.5 * EZ, EZ, {{s.z, 1.0}});
    if (opts.lyapunov == LyapunovStructure::kAffine) {
      problem.AddTerm(b, 0.5 * EX, EX, {{s.x0, 1.0}, {s.xp, theta}});
    } else {
      problem.AddTerm(b, 0.5 * EX, EX, {{s.x0, 1.0}});
      if (opts.lyapunov == LyapunovStructure::kPaper && theta != 0.0) {
        const MatrixXd EE = EX * s.xp_embedding;
        problem.AddTerm(b, 0.5 * theta * EE, EE, {{s.xp, 1.0}});
      }
    }
  }
  return s;
}

LyapunovSolution ExtractSolution(const GainScheduledStructure& s, const Eigen::VectorXd& x) {
  const VectorXd Tinv = s.scale.cwiseInverse();
  LyapunovSolution out;
  out.X0 = Tinv.asDiagonal() * s.problem.Value(s.x0, x) * Tinv.asDiagonal();
  if (s.structure == LyapunovStructure::kAffine) {
    out.XP = Tinv.asDiagonal() * s.problem.Value(s.xp, x) * Tinv.asDiagonal();
  } else if (s.structure == LyapunovStructure::kPaper) {
    const MatrixXd XPs = s.xp_embedding * s.problem.Value(s.xp, x) * s.xp_embedding.transpose();
    out.XP = Tinv.asDiagonal() * XPs * Tinv.asDiagonal();
  } else {
    out.XP = MatrixXd::Zero(s.n, s.n);
  }
  out.Y0 = s.problem.Value(s.y0, x) * Tinv.asDiagonal();
  out.YP = s.problem.Value(s.yp, x) * Tinv.asDiagonal();
  out.Z = s.z_scale.asDiagonal() * s.problem.Value(s.z, x) * s.z_scale.asDiagonal();
  return out;
}

bool FlattenSolution(const GainScheduledStructure& s, const LyapunovSolution& solution,
                     Eigen::VectorXd* x) {
  const int n = s.n, nu = s.nu, nw = s.nw;
  auto is = [](const MatrixXd& m, int r, int c) { return m.rows() == r && m.cols() == c; };
  if (!is(solution.X0, n, n) || !is(solution.Y0, nu, n) || !is(solution.YP, nu, n) ||
      !is(solution.Z, nw, nw)) {
    return false;
  }
  if (s.structure != LyapunovStructure::kConstant && !is(solution.XP, n, n)) return false;
  const VectorXd& T = s.scale;
  x->setZero(s.problem.num_vars());
  s.problem.SetValue(s.x0, T.asDiagonal() * solution.X0 * T.asDiagonal(), x);
  if (s.structure == LyapunovStructure::kAffine) {
    s.problem.SetValue(s.xp, T.asDiagonal() * solution.XP * T.asDiagonal(), x);
  } else if (s.structure == LyapunovStructure::kPaper) {
    // XP11 = XP[ξ_h, ξ_h]; V = D XP11 D.
    const int r = static_cast<int>(s.xp_d.size());
    MatrixXd V(r, r);
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < r; ++j) {
        V(i, j) = s.xp_d(i) * solution.XP(s.xp_positions_h[i], s.xp_positions_h[j]) * s.xp_d(j);
      }
    }
    s.problem.SetValue(s.xp, V, x);
  }
  s.problem.SetValue(s.y0, solution.Y0 * T.asDiagonal(), x);
  s.problem.SetValue(s.yp, solution.YP * T.asDiagonal(), x);
  const VectorXd Dinv = s.z_scale.cwiseInverse();
  s.problem.SetValue(s.z, Dinv.asDiagonal() * solution.Z * Dinv.asDiagonal(), x);
  return true;
}

}  // namespace gyrosyn::synthesis::internal
