// Presolve of SDPA problems (sdp_presolve.h).
#include "sdp_presolve.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace gyrosyn::solvers::internal {
namespace {

// Rows r of the block with a nonzero entry in F0 or some F_k (row r or column r: symmetric).
std::vector<char> UsedRows(const SdpBlock& block) {
  std::vector<char> used(static_cast<size_t>(block.dim), 0);
  auto mark = [&used](const Eigen::SparseMatrix<double>& a) {
    for (int col = 0; col < a.outerSize(); ++col) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(a, col); it; ++it) {
        if (it.value() != 0.0) used[it.row()] = used[it.col()] = 1;
      }
    }
  };
  mark(block.F0);
  for (const Eigen::SparseMatrix<double>& f : block.F) mark(f);
  return used;
}

bool HasNonzero(const Eigen::SparseMatrix<double>& a) {
  for (int col = 0; col < a.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, col); it; ++it) {
      if (it.value() != 0.0) return true;
    }
  }
  return false;
}

// a restricted to rows/columns `keep` (ascending), as a keep.size()² sparse matrix.
Eigen::SparseMatrix<double> Restrict(const Eigen::SparseMatrix<double>& a,
                                     const std::vector<int>& position, int size) {
  std::vector<Eigen::Triplet<double>> entries;
  for (int col = 0; col < a.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, col); it; ++it) {
      if (it.value() == 0.0) continue;
      entries.emplace_back(position[it.row()], position[it.col()], it.value());
    }
  }
  Eigen::SparseMatrix<double> out(size, size);
  out.setFromTriplets(entries.begin(), entries.end());
  return out;
}

}  // namespace

SdpPresolve PresolveSdp(const SdpProblem& problem) {
  SdpPresolve out;
  const int m = problem.num_vars();
  std::vector<char> appears(static_cast<size_t>(m), 0);
  for (const SdpBlock& block : problem.blocks) {
    for (size_t k = 0; k < block.vars.size(); ++k) {
      if (HasNonzero(block.F[k])) appears[block.vars[k]] = 1;
    }
  }
  std::vector<int> new_index(static_cast<size_t>(m), -1);
  for (int i = 0; i < m; ++i) {
    if (appears[i]) {
      new_index[i] = static_cast<int>(out.kept_vars.size());
      out.kept_vars.push_back(i);
    } else {
      out.free_vars.push_back(i);
    }
  }
  SdpProblem& r = out.reduced;
  r.name = problem.name;
  r.c.resize(static_cast<Eigen::Index>(out.kept_vars.size()));
  for (size_t k = 0; k < out.kept_vars.size(); ++k) r.c(k) = problem.c(out.kept_vars[k]);
  for (int j = 0; j < problem.num_blocks(); ++j) {
    const SdpBlock& block = problem.blocks[j];
    const std::vector<char> used = UsedRows(block);
    std::vector<int> rows, position(static_cast<size_t>(block.dim), -1);
    for (int a = 0; a < block.dim; ++a) {
      if (used[a]) {
        position[a] = static_cast<int>(rows.size());
        rows.push_back(a);
      }
    }
    out.removed_rows += block.dim - static_cast<int>(rows.size());
    if (rows.empty()) {
      ++out.removed_blocks;
      continue;
    }
    SdpBlock reduced;
    reduced.dim = static_cast<int>(rows.size());
    reduced.diagonal = block.diagonal;
    const bool same = reduced.dim == block.dim;
    reduced.F0 = same ? block.F0 : Restrict(block.F0, position, reduced.dim);
    for (size_t k = 0; k < block.vars.size(); ++k) {
      const int var = new_index[block.vars[k]];
      if (var < 0) continue;  // all-zero coefficient matrix of a variable that appears nowhere
      reduced.vars.push_back(var);
      reduced.F.push_back(same ? block.F[k] : Restrict(block.F[k], position, reduced.dim));
    }
    r.blocks.push_back(std::move(reduced));
    out.kept_blocks.push_back(j);
    out.kept_rows.push_back(std::move(rows));
  }
  return out;
}

SdpResult SolvePresolved(
    const SdpProblem& problem, const SdpOptions& options,
    const std::function<SdpResult(const SdpProblem&, const SdpOptions&)>& solve) {
  const SdpPresolve pre = PresolveSdp(problem);
  if (!pre.changed()) return solve(problem, options);
  const int m = problem.num_vars();
  std::ostringstream summary;
  summary << "removed " << pre.removed_rows << " zero rows/columns (" << pre.removed_blocks
          << " empty blocks) and " << pre.free_vars.size() << " variables in no block";
  // Free variables: which have a nonzero cost (each is a recession direction ±e_i).
  int unbounded_var = -1;
  for (int i : pre.free_vars) {
    if (problem.c(i) != 0.0) {
      unbounded_var = i;
      break;
    }
  }

  SdpResult result;
  if (pre.reduced.num_vars() == 0 || pre.reduced.num_blocks() == 0) {
    // Nothing left to constrain: F(x) ⪰ 0 holds for every x (every row was zero).
    result.status = unbounded_var >= 0 ? SdpStatus::kUnbounded : SdpStatus::kOptimal;
    if (pre.reduced.num_blocks() > 0) {
      // Variables gone but blocks left: F(x) = −F0 must be ⪰ 0 by itself.
      double lowest = std::numeric_limits<double>::infinity();
      for (const SdpBlock& block : pre.reduced.blocks) {
        const Eigen::MatrixXd f = -Eigen::MatrixXd(block.F0);
        lowest = std::min(lowest,
                          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(f, Eigen::EigenvaluesOnly)
                              .eigenvalues()(0));
      }
      if (lowest < 0.0) result.status = SdpStatus::kInfeasible;
    }
    result.x = Eigen::VectorXd::Zero(m);
    result.objective = 0.0;
    result.dual_objective = 0.0;
    result.duality_gap = 0.0;
    result.errors = {};
    for (const SdpBlock& block : problem.blocks) {
      result.Z.push_back(Eigen::MatrixXd::Zero(block.dim, block.dim));
    }
  } else {
    SdpOptions reduced_options = options;
    Eigen::VectorXd warm;
    if (options.warm_start != nullptr && options.warm_start->size() == m) {
      warm.resize(pre.reduced.num_vars());
      for (int k = 0; k < pre.reduced.num_vars(); ++k)
        warm(k) = (*options.warm_start)(pre.kept_vars[k]);
      reduced_options.warm_start = &warm;
    }
    const SdpResult inner = solve(pre.reduced, reduced_options);
    result = inner;
    if (inner.x.size() == pre.reduced.num_vars()) {
      result.x = Eigen::VectorXd::Zero(m);
      for (int k = 0; k < pre.reduced.num_vars(); ++k) result.x(pre.kept_vars[k]) = inner.x(k);
    }
    if (inner.Z.size() == pre.kept_blocks.size()) {
      result.Z.clear();
      size_t next = 0;
      for (int j = 0; j < problem.num_blocks(); ++j) {
        const int dim = problem.blocks[j].dim;
        Eigen::MatrixXd z = Eigen::MatrixXd::Zero(dim, dim);
        if (next < pre.kept_blocks.size() && pre.kept_blocks[next] == j) {
          const std::vector<int>& rows = pre.kept_rows[next];
          for (size_t a = 0; a < rows.size(); ++a) {
            for (size_t b = 0; b < rows.size(); ++b) z(rows[a], rows[b]) = inner.Z[next](a, b);
          }
          ++next;
        }
        result.Z.push_back(std::move(z));
      }
    }
    if (unbounded_var >= 0 && IsSolved(inner.status)) result.status = SdpStatus::kUnbounded;
  }
  if (result.status == SdpStatus::kUnbounded && unbounded_var >= 0) {
    std::ostringstream msg;
    msg << "unbounded: variable x" << unbounded_var + 1 << " appears in no constraint and has "
        << "cost " << problem.c(unbounded_var) << ", and the constraints are feasible (cᵀx → −∞ "
        << "along x" << unbounded_var + 1 << " → " << (problem.c(unbounded_var) > 0 ? "−∞" : "+∞")
        << ")";
    result.message = msg.str();
    result.objective = -std::numeric_limits<double>::infinity();
    result.dual_objective = std::numeric_limits<double>::quiet_NaN();
    result.duality_gap = std::numeric_limits<double>::quiet_NaN();
    result.Z.clear();
  } else if (result.status == SdpStatus::kInfeasible && pre.reduced.num_blocks() > 0 &&
             pre.reduced.num_vars() == 0) {
    result.message = "infeasible: the constant LMIs −F0 ⪰ 0 do not hold";
  }
  result.details["presolve"] = summary.str();
  return result;
}

}  // namespace gyrosyn::solvers::internal
