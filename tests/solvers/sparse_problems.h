// Generated block-sparse SDPs for the sparse Newton path (tests and benchmarks/sparse_newton_
// bench.cpp): a chain of small LMIs, optionally with an "arrow" variable in every block, plus a
// diagonal (LP) block of bounds, so that the barrier Hessian is sparse.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "gyrosyn/solvers/sdp_problem.h"

namespace gyrosyn::solvers::testing {

// `nodes` groups of `vars_per_node` variables (+1 hub variable if `arrow`, the last one); LMI
// block j (dim × dim, j = 0 … nodes−2) couples the variables of nodes j and j+1 (and the hub)
// with random dense symmetric F_i; small diagonal blocks hold the bounds |x_i − x̂_i| ≤ 2 and one
// row x_{j,0} − x_{j+1,0} ≤ |x̂_{j,0} − x̂_{j+1,0}| + 1 per pair of nodes, where x̂ is a random
// point with F_j(x̂) = I. So x̂ is strictly feasible, x = 0 usually is not (phase I runs), the
// feasible set is bounded and the optimum of the random objective is attained.
inline SdpProblem BlockSparseProblem(int nodes, int vars_per_node, int dim, bool arrow,
                                     unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  const int p = vars_per_node;
  const int m = nodes * p + (arrow ? 1 : 0);
  Eigen::VectorXd x_hat(m);
  for (int i = 0; i < m; ++i) x_hat(i) = 0.5 * normal(rng);
  SdpBuilder b(m);
  for (int i = 0; i < m; ++i) b.SetObjective(i, normal(rng));
  for (int j = 0; j + 1 < nodes; ++j) {
    const int block = b.AddBlock(dim);
    Eigen::MatrixXd f_hat = Eigen::MatrixXd::Zero(dim, dim);  // Σ x̂_i F_i
    auto add_var = [&](int var, double weight) {
      for (int r = 0; r < dim; ++r) {
        for (int c = r; c < dim; ++c) {
          const double v = weight * normal(rng) / dim;
          b.Add(block, var, r, c, v);
          f_hat(r, c) += x_hat(var) * v;
        }
      }
    };
    for (int k = 0; k < 2 * p; ++k) add_var(j * p + k, 1.0);
    if (arrow) add_var(m - 1, 0.3);
    // F0 = Σ x̂_i F_i − I, so that F_j(x̂) = Σ x̂_i F_i − F0 = I.
    for (int r = 0; r < dim; ++r) {
      for (int c = r; c < dim; ++c) b.Add(block, -1, r, c, f_hat(r, c) - (r == c ? 1.0 : 0.0));
    }
  }
  // One small diagonal block per node (the driver treats every block densely, so no big one):
  // x̂_i + 2 − x_i ≥ 0 and x_i − x̂_i + 2 ≥ 0 for the node's variables (and the hub's, with the
  // last node), then d_j − x_{j,0} + x_{j+1,0} ≥ 0 (SDPA: Σ x_i F_i − F0 ⪰ 0).
  for (int j = 0; j < nodes; ++j) {
    const bool hub = arrow && j + 1 == nodes;
    const int first = j * p, count = p + (hub ? 1 : 0);
    const int lp = b.AddBlock(2 * count + (j + 1 < nodes ? 1 : 0), /*diagonal=*/true);
    int row = 0;
    for (int k = 0; k < count; ++k) {
      const int i = hub && k == p ? m - 1 : first + k;
      b.Add(lp, i, row, row, -1.0);
      b.Add(lp, -1, row, row, -(x_hat(i) + 2.0));
      ++row;
      b.Add(lp, i, row, row, 1.0);
      b.Add(lp, -1, row, row, x_hat(i) - 2.0);
      ++row;
    }
    if (j + 1 < nodes) {
      const int u = j * p, v = (j + 1) * p;
      b.Add(lp, u, row, row, -1.0);
      b.Add(lp, v, row, row, 1.0);
      b.Add(lp, -1, row, row, -(std::abs(x_hat(u) - x_hat(v)) + 1.0));
    }
  }
  return b.Build(std::string(arrow ? "arrow" : "chain") + std::to_string(m));
}

}  // namespace gyrosyn::solvers::testing
