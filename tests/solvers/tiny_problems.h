// Tiny SDPs with analytic solutions, shared by the tests of every backend.
//
// Convention (SPEC §7): minimise cᵀx subject to F_j(x) = Σ_i x_i F_ij − F_0j ⪰ 0.
// Each problem carries its expected status and, when optimal, the optimum and minimiser.
//
//   for (const TinyProblem& t : TinyProblems()) { ... t.problem, t.status, t.objective, t.x ... }
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/solvers/sdp_problem.h"
#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers::testing {

struct TinyProblem {
  std::string name;
  SdpProblem problem;
  SdpStatus status = SdpStatus::kOptimal;
  double objective = std::numeric_limits<double>::quiet_NaN();  ///< cᵀx* (NaN if not optimal)
  Eigen::VectorXd x;                                            ///< x* (empty if not optimal)
};

/// min x  s.t.  x − 1 ⪰ 0 (1×1).  x* = 1, optimum 1.
inline TinyProblem OneByOne() {
  SdpBuilder b(1);
  const int blk = b.AddBlock(1);
  b.SetObjective(0, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  TinyProblem t{"one_by_one", b.Build("one_by_one"), SdpStatus::kOptimal, 1.0,
                Eigen::VectorXd::Constant(1, 1.0)};
  return t;
}

/// min 2 x1 + x2  s.t.  [[x1, 1], [1, x2]] ⪰ 0, i.e. x1, x2 ≥ 0, x1 x2 ≥ 1.
/// x* = (1/√2, √2), optimum 2√2.
inline TinyProblem TwoByTwo() {
  SdpBuilder b(2);
  const int blk = b.AddBlock(2);
  b.SetObjective(0, 2.0);
  b.SetObjective(1, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, 1, 1, 1, 1.0);
  b.Add(blk, -1, 0, 1, -1.0);  // −F0 puts +1 off the diagonal
  Eigen::VectorXd x(2);
  x << 1.0 / std::sqrt(2.0), std::sqrt(2.0);
  return {"two_by_two", b.Build("two_by_two"), SdpStatus::kOptimal, 2.0 * std::sqrt(2.0), x};
}

/// Lyapunov LMI: min tr P  s.t.  −(AᵀP + PA) − I ⪰ 0,  P ⪰ 0,  A = [[−1, 1], [0, −2]],
/// P = [[x1, x2], [x2, x3]]. The optimum is the Lyapunov solution AᵀP + PA + I = 0:
/// P* = [[1/2, 1/6], [1/6, 1/3]], tr P* = 5/6.
inline TinyProblem Lyapunov() {
  Eigen::Matrix2d A;
  A << -1.0, 1.0, 0.0, -2.0;
  SdpBuilder b(3);
  const int lyap = b.AddBlock(2);
  const int pos = b.AddBlock(2);
  b.SetObjective(0, 1.0);
  b.SetObjective(2, 1.0);
  const Eigen::Matrix2d basis[3] = {(Eigen::Matrix2d() << 1, 0, 0, 0).finished(),
                                    (Eigen::Matrix2d() << 0, 1, 1, 0).finished(),
                                    (Eigen::Matrix2d() << 0, 0, 0, 1).finished()};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix2d Fi = -(A.transpose() * basis[i] + basis[i] * A);
    for (int r = 0; r < 2; ++r) {
      for (int c = r; c < 2; ++c) {
        b.Add(lyap, i, r, c, Fi(r, c));
        b.Add(pos, i, r, c, basis[i](r, c));
      }
    }
  }
  b.Add(lyap, -1, 0, 0, 1.0);
  b.Add(lyap, -1, 1, 1, 1.0);
  Eigen::VectorXd x(3);
  x << 0.5, 1.0 / 6.0, 1.0 / 3.0;
  return {"lyapunov", b.Build("lyapunov"), SdpStatus::kOptimal, 5.0 / 6.0, x};
}

/// LP block (SDPA negative block size) next to a 1×1 matrix block:
/// min −x1 − x2  s.t.  diag(x1 − 1, 3 − x1, x2) ⪰ 0 (diagonal block),  [2 − x2] ⪰ 0.
/// x* = (3, 2), optimum −5.
inline TinyProblem DiagonalBlock() {
  SdpBuilder b(2);
  const int lp = b.AddBlock(3, /*diagonal=*/true);
  const int mat = b.AddBlock(1);
  b.SetObjective(0, -1.0);
  b.SetObjective(1, -1.0);
  b.Add(lp, 0, 0, 0, 1.0);
  b.Add(lp, -1, 0, 0, 1.0);
  b.Add(lp, 0, 1, 1, -1.0);
  b.Add(lp, -1, 1, 1, -3.0);
  b.Add(lp, 1, 2, 2, 1.0);
  b.Add(mat, 1, 0, 0, -1.0);
  b.Add(mat, -1, 0, 0, -2.0);
  Eigen::VectorXd x(2);
  x << 3.0, 2.0;
  return {"diagonal_block", b.Build("diagonal_block"), SdpStatus::kOptimal, -5.0, x};
}

/// Infeasible: [[x − 1, 0], [0, −x]] ⪰ 0 needs x ≥ 1 and x ≤ 0 (min x).
inline TinyProblem Infeasible() {
  SdpBuilder b(1);
  const int blk = b.AddBlock(2);
  b.SetObjective(0, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  b.Add(blk, 0, 1, 1, -1.0);
  TinyProblem t;
  t.name = "infeasible";
  t.problem = b.Build("infeasible");
  t.status = SdpStatus::kInfeasible;
  return t;
}

/// Unbounded: min −x1  s.t.  [[x1 − 1, x2], [x2, x1 + 1]] ⪰ 0 (strictly feasible, x1 → ∞).
inline TinyProblem Unbounded() {
  SdpBuilder b(2);
  const int blk = b.AddBlock(2);
  b.SetObjective(0, -1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, 0, 1, 1, 1.0);
  b.Add(blk, 1, 0, 1, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  b.Add(blk, -1, 1, 1, -1.0);
  TinyProblem t;
  t.name = "unbounded";
  t.problem = b.Build("unbounded");
  t.status = SdpStatus::kUnbounded;
  return t;
}

inline std::vector<TinyProblem> TinyProblems() {
  return {OneByOne(), TwoByTwo(), Lyapunov(), DiagonalBlock(), Infeasible(), Unbounded()};
}

}  // namespace gyrosyn::solvers::testing
