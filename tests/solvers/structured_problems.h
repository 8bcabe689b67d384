// A generated structured LMI problem for the solver tests (no synthesis code involved) with every
// kind of term the structured barrier distinguishes: symmetric and general matrix variables, a
// term combining two variables (X(θ) = X0 + θ X1), a term with P = β R (the rate-term kernel),
// row-selection R (identity columns) and dense random P, R.
//
//   variables  X0, X1 (symmetric n×n), Y (general p×n)
//   blocks     for θ_k = k/(K − 1), k = 0…K−1 (dimension n + p):
//                10·I + He(P_k (X0 + θ_k X1) E1ᵀ) + He(Q_k Y E1ᵀ) + He(β E1 X1 E1ᵀ)
//              with random P_k, Q_k ((n + p)×n, (n + p)×p) and E1 = [I_n; 0] (a selection);
//              and bounds that make the feasible set compact: I ± X0 ⪰ 0, I ± X1 ⪰ 0 (n×n),
//              [[I, Y], [Yᵀ, I]] ⪰ 0 (p + n).
//   objective  random c (any c is bounded on a compact set), x = 0 strictly feasible.
#pragma once

#include <random>

#include <Eigen/Dense>

#include "gyrosyn/solvers/structured_lmi.h"

namespace gyrosyn::solvers::testing {

inline StructuredLmiProblem GeneratedStructuredProblem(int n, int p, int K, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto random = [&](int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int j = 0; j < cols; ++j) {
      for (int i = 0; i < rows; ++i) m(i, j) = normal(rng);
    }
    return m;
  };
  StructuredLmiProblem problem;
  const int x0 = problem.AddVariable("X0", n, n, true);
  const int x1 = problem.AddVariable("X1", n, n, true);
  const int y = problem.AddVariable("Y", p, n, false);
  const int dim = n + p;
  Eigen::MatrixXd E1 = Eigen::MatrixXd::Zero(dim, n);
  E1.topRows(n).setIdentity();
  for (int k = 0; k < K; ++k) {
    const double theta = K > 1 ? static_cast<double>(k) / (K - 1) : 0.0;
    const int b = problem.AddBlock(10.0 * Eigen::MatrixXd::Identity(dim, dim));
    problem.AddTerm(b, random(dim, n), E1, {{x0, 1.0}, {x1, theta}});
    problem.AddTerm(b, random(dim, p), E1, {{y, 1.0}});
    problem.AddTerm(b, 0.3 * E1, E1, {{x1, 1.0}});  // P = β R
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  for (int var : {x0, x1}) {
    for (double sign : {1.0, -1.0}) {
      const int b = problem.AddBlock(I);
      problem.AddTerm(b, 0.5 * sign * I, I, {{var, 1.0}});
    }
  }
  Eigen::MatrixXd Ep = Eigen::MatrixXd::Zero(p + n, p);
  Ep.topRows(p).setIdentity();
  Eigen::MatrixXd En = Eigen::MatrixXd::Zero(p + n, n);
  En.bottomRows(n).setIdentity();
  const int bound = problem.AddBlock(Eigen::MatrixXd::Identity(p + n, p + n));
  problem.AddTerm(bound, Ep, En, {{y, 1.0}});
  const Eigen::MatrixXd W0 = random(n, n), W1 = random(n, n);
  problem.AddObjective(x0, W0 + W0.transpose());
  problem.AddObjective(x1, W1 + W1.transpose());
  problem.AddObjective(y, random(p, n));
  return problem;
}

}  // namespace gyrosyn::solvers::testing
