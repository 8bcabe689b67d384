// Tiny SDPs with analytic solutions, shared by the tests of every backend.
//
// Convention (docs/formats.md): minimise cᵀx subject to F_j(x) = Σ_i x_i F_ij − F_0j ⪰ 0.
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
  /// The LMIs have no strictly feasible point: a barrier method may only reach a relaxation
  /// (status kInaccurate, F(x) ⪰ −εI), never report infeasible.
  bool no_interior = false;
  /// Degenerate input that the external programs need not handle (checked for ours only).
  bool native_only = false;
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

/// Feasible without interior: min x s.t. diag(x, 0) ⪰ 0 (the second row is zero in F0 and F1).
/// x* = 0, optimum 0 (CSDP: optimal 0).
inline TinyProblem ZeroRow() {
  SdpBuilder b(1);
  const int blk = b.AddBlock(2);
  b.SetObjective(0, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  TinyProblem t{"zero_row", b.Build("zero_row"), SdpStatus::kOptimal, 0.0,
                Eigen::VectorXd::Zero(1)};
  return t;
}

/// An all-zero constraint next to a real one: min x s.t. x − 1 ⪰ 0 and 0 ⪰ 0 (a 1×1 block with
/// no entries). x* = 1, optimum 1.
inline TinyProblem ZeroBlock() {
  SdpBuilder b(1);
  const int blk = b.AddBlock(1);
  b.AddBlock(1);  // all zero
  b.SetObjective(0, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  TinyProblem t{"zero_block", b.Build("zero_block"), SdpStatus::kOptimal, 1.0,
                Eigen::VectorXd::Constant(1, 1.0)};
  t.native_only = true;  // DSDP rejects an empty block
  return t;
}

/// Feasible, no interior, no zero row to remove: min x1 + x2 s.t. [x1] ⪰ 0, [−x1] ⪰ 0,
/// [x2 − 1] ⪰ 0, i.e. x1 = 0. x* = (0, 1), optimum 1.
inline TinyProblem NoInterior() {
  SdpBuilder b(2);
  const int up = b.AddBlock(1), down = b.AddBlock(1), other = b.AddBlock(1);
  b.SetObjective(0, 1.0);
  b.SetObjective(1, 1.0);
  b.Add(up, 0, 0, 0, 1.0);
  b.Add(down, 0, 0, 0, -1.0);
  b.Add(other, 1, 0, 0, 1.0);
  b.Add(other, -1, 0, 0, 1.0);
  Eigen::VectorXd x(2);
  x << 0.0, 1.0;
  TinyProblem t{"no_interior", b.Build("no_interior"), SdpStatus::kOptimal, 1.0, x};
  t.no_interior = true;
  t.native_only = true;  // the external programs may stop short of optimal here
  return t;
}

/// Unbounded through a free variable: min x1 + x2 s.t. x1 − 1 ⪰ 0 (x2 appears in no block),
/// the SDPA file `2 1 1 / 1 1 / 0 1 1 1 1 / 1 1 1 1 1`.
inline TinyProblem FreeVariable() {
  SdpBuilder b(2);
  const int blk = b.AddBlock(1);
  b.SetObjective(0, 1.0);
  b.SetObjective(1, 1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  TinyProblem t;
  t.name = "free_variable";
  t.problem = b.Build("free_variable");
  t.status = SdpStatus::kUnbounded;
  t.native_only = true;  // CSDP reports it, DSDP/SDPA need not
  return t;
}

/// Unbounded through a direction, not a variable: min x1 − x2 s.t. [x1 + x2 − 1] ⪰ 0; the
/// direction (−1, 1) keeps the block constant and lowers cᵀx.
inline TinyProblem RecessionDirection() {
  SdpBuilder b(2);
  const int blk = b.AddBlock(1);
  b.SetObjective(0, 1.0);
  b.SetObjective(1, -1.0);
  b.Add(blk, 0, 0, 0, 1.0);
  b.Add(blk, 1, 0, 0, 1.0);
  b.Add(blk, -1, 0, 0, 1.0);
  TinyProblem t;
  t.name = "recession_direction";
  t.problem = b.Build("recession_direction");
  t.status = SdpStatus::kUnbounded;
  t.native_only = true;
  return t;
}

inline std::vector<TinyProblem> TinyProblems() {
  return {OneByOne(), TwoByTwo(),  Lyapunov(),   DiagonalBlock(), Infeasible(),        Unbounded(),
          ZeroRow(),  ZeroBlock(), NoInterior(), FreeVariable(),  RecessionDirection()};
}

}  // namespace gyrosyn::solvers::testing
