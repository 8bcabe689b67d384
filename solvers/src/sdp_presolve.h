// Internal: presolve of SDPA problems for the native backends (ipopt, newton, fast,
// fast-barrier). Not a public header.
//
// Two reductions that a barrier method cannot do for itself, because each leaves the LMIs
// without a strictly feasible point or the barrier Hessian singular:
//  - a row/column r of block j that is zero in F0 and in every F_i constrains nothing
//    (F_j(x) ⪰ 0 ⟺ the block without r is ⪰ 0) but makes F_j(x) singular for every x: it is
//    removed, and a block left without rows disappears (an all-zero constraint);
//  - a variable that appears in no block is free: with c_i = 0 it is fixed to 0; with c_i ≠ 0
//    the problem is unbounded exactly when the remaining constraints are feasible.
// The dual matrices of the reduced problem are padded with zeros on the removed rows/columns
// (Z ⪰ 0, tr(F_i Z) and tr(F0 Z) are unchanged), so certificates carry over.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "gyrosyn/solvers/sdp_problem.h"
#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers::internal {

struct SdpPresolve {
  SdpProblem reduced;
  std::vector<int> kept_vars;               ///< reduced variable → original variable
  std::vector<int> free_vars;               ///< original variables that appear in no block
  std::vector<int> kept_blocks;             ///< reduced block → original block
  std::vector<std::vector<int>> kept_rows;  ///< per reduced block: the original rows kept
  int removed_rows = 0;                     ///< rows/columns removed (all blocks)
  int removed_blocks = 0;                   ///< blocks removed (every row was zero)
  bool changed() const { return removed_rows > 0 || !free_vars.empty(); }
};

/// The reductions of the file comment (problem must be valid).
SdpPresolve PresolveSdp(const SdpProblem& problem);

/// Solves `problem` with `solve` (a native backend's SDPA method), through the presolve when it
/// changes anything: the reduced problem is solved and x, Z mapped back; a free variable with
/// c_i ≠ 0 turns a solved reduced problem into kUnbounded (and an infeasible one stays
/// kInfeasible). Adds "presolve" to the result's details when it acted.
SdpResult SolvePresolved(
    const SdpProblem& problem, const SdpOptions& options,
    const std::function<SdpResult(const SdpProblem&, const SdpOptions&)>& solve);

}  // namespace gyrosyn::solvers::internal
