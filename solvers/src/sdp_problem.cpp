#include "gyrosyn/solvers/sdp_problem.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace gyrosyn::solvers {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Largest |a_ij| of a sparse matrix (0 for an empty one).
double MaxAbs(const SparseMatrix& a) {
  double largest = 0.0;
  for (int k = 0; k < a.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(a, k); it; ++it) {
      largest = std::max(largest, std::abs(it.value()));
    }
  }
  return largest;
}

// Checks one coefficient matrix of block `block`; `what` names it in the message ("F0", "F_3").
bool CheckMatrix(const SparseMatrix& a, const SdpBlock& block, int block_index,
                 const std::string& what, std::string* error) {
  auto fail = [&](const std::string& rule) {
    if (error) *error = "block " + std::to_string(block_index) + ", " + what + ": " + rule;
    return false;
  };
  if (a.rows() != block.dim || a.cols() != block.dim) {
    return fail("expected a " + std::to_string(block.dim) + "x" + std::to_string(block.dim) +
                " matrix, got " + std::to_string(a.rows()) + "x" + std::to_string(a.cols()));
  }
  for (int k = 0; k < a.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(a, k); it; ++it) {
      if (!std::isfinite(it.value())) {
        return fail("entry (" + std::to_string(it.row()) + ", " + std::to_string(it.col()) +
                    ") is not finite");
      }
      if (block.diagonal && it.row() != it.col() && it.value() != 0.0) {
        return fail("off-diagonal entry (" + std::to_string(it.row()) + ", " +
                    std::to_string(it.col()) + ") in a diagonal block");
      }
    }
  }
  // Symmetry, relative to the largest entry (assembled matrices may carry rounding).
  const double scale = MaxAbs(a);
  if (scale > 0.0) {
    const SparseMatrix transpose = a.transpose();
    const double asymmetry = MaxAbs(SparseMatrix(a - transpose));
    if (asymmetry > 1e-12 * scale) {
      std::ostringstream rule;
      rule << "not symmetric (max |A - A^T| = " << asymmetry << ", max |A| = " << scale << ")";
      return fail(rule.str());
    }
  }
  return true;
}

}  // namespace

int SdpProblem::total_dim() const {
  int total = 0;
  for (const SdpBlock& block : blocks) total += block.dim;
  return total;
}

Eigen::MatrixXd SdpProblem::BlockValue(int j, const Eigen::VectorXd& x) const {
  const SdpBlock& block = blocks.at(static_cast<size_t>(j));
  Eigen::MatrixXd value = -Eigen::MatrixXd(block.F0);
  for (size_t k = 0; k < block.vars.size(); ++k) {
    value += x(block.vars[k]) * Eigen::MatrixXd(block.F[k]);
  }
  return value;
}

bool SdpProblem::IsValid(std::string* error) const {
  auto fail = [&](const std::string& rule) {
    if (error) *error = rule;
    return false;
  };
  for (int i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c(i))) return fail("objective c(" + std::to_string(i) + ") is not finite");
  }
  if (blocks.empty()) return fail("the problem has no blocks");
  const int m = num_vars();
  for (size_t j = 0; j < blocks.size(); ++j) {
    const SdpBlock& block = blocks[j];
    const int index = static_cast<int>(j);
    if (block.dim <= 0) {
      return fail("block " + std::to_string(index) + ": dimension " + std::to_string(block.dim) +
                  " is not positive");
    }
    if (block.vars.size() != block.F.size()) {
      return fail("block " + std::to_string(index) + ": " + std::to_string(block.vars.size()) +
                  " variable indices but " + std::to_string(block.F.size()) + " matrices");
    }
    if (!CheckMatrix(block.F0, block, index, "F0", error)) return false;
    for (size_t k = 0; k < block.vars.size(); ++k) {
      const int var = block.vars[k];
      if (var < 0 || var >= m) {
        return fail("block " + std::to_string(index) + ": variable index " + std::to_string(var) +
                    " out of range [0, " + std::to_string(m) + ")");
      }
      if (k > 0 && var <= block.vars[k - 1]) {
        return fail("block " + std::to_string(index) +
                    ": variable indices are not strictly increasing (" +
                    std::to_string(block.vars[k - 1]) + " then " + std::to_string(var) + ")");
      }
      if (!CheckMatrix(block.F[k], block, index, "F_" + std::to_string(var), error)) {
        return false;
      }
    }
  }
  return true;
}

SdpBuilder::SdpBuilder(int num_vars) {
  if (num_vars < 0) {
    throw std::out_of_range("SdpBuilder: negative number of variables " + std::to_string(num_vars));
  }
  c_ = Eigen::VectorXd::Zero(num_vars);
}

int SdpBuilder::AddBlock(int dim, bool diagonal) {
  if (dim <= 0) {
    throw std::out_of_range("SdpBuilder::AddBlock: dimension " + std::to_string(dim) +
                            " is not positive");
  }
  dims_.push_back(dim);
  diagonal_.push_back(diagonal);
  entries_.emplace_back();
  return static_cast<int>(dims_.size()) - 1;
}

void SdpBuilder::SetObjective(int var, double value) {
  if (var < 0 || var >= c_.size()) {
    throw std::out_of_range("SdpBuilder::SetObjective: variable " + std::to_string(var) +
                            " out of range [0, " + std::to_string(c_.size()) + ")");
  }
  c_(var) = value;
}

void SdpBuilder::Add(int block, int var, int r, int c, double value) {
  // Index errors are programming errors of the caller: std::out_of_range (a logic_error).
  if (block < 0 || block >= static_cast<int>(dims_.size())) {
    throw std::out_of_range("SdpBuilder::Add: block " + std::to_string(block) +
                            " out of range [0, " + std::to_string(dims_.size()) + ")");
  }
  if (var < -1 || var >= c_.size()) {
    throw std::out_of_range("SdpBuilder::Add: variable " + std::to_string(var) +
                            " out of range [-1, " + std::to_string(c_.size()) + ")");
  }
  const int dim = dims_[block];
  if (r < 0 || r >= dim || c < 0 || c >= dim) {
    throw std::out_of_range("SdpBuilder::Add: entry (" + std::to_string(r) + ", " +
                            std::to_string(c) + ") out of range for block " +
                            std::to_string(block) + " of dimension " + std::to_string(dim));
  }
  if (diagonal_[block] && r != c) {
    throw std::out_of_range("SdpBuilder::Add: off-diagonal entry (" + std::to_string(r) + ", " +
                            std::to_string(c) + ") in diagonal block " + std::to_string(block));
  }
  if (value == 0.0) return;
  // Store the upper triangle; Build() mirrors it.
  entries_[block].push_back({var, std::min(r, c), std::max(r, c), value});
}

SdpProblem SdpBuilder::Build(std::string name) const {
  using Triplet = Eigen::Triplet<double>;
  SdpProblem problem;
  problem.name = std::move(name);
  problem.c = c_;
  problem.blocks.resize(dims_.size());
  for (size_t j = 0; j < dims_.size(); ++j) {
    SdpBlock& block = problem.blocks[j];
    block.dim = dims_[j];
    block.diagonal = diagonal_[j];
    // Group the entries by variable (−1 = F0); std::map keeps the variables increasing.
    std::map<int, std::vector<Triplet>> by_var;
    for (const Entry& e : entries_[j]) {
      std::vector<Triplet>& triplets = by_var[e.var];
      triplets.emplace_back(e.r, e.c, e.value);
      if (e.r != e.c) triplets.emplace_back(e.c, e.r, e.value);
    }
    block.F0.resize(block.dim, block.dim);
    for (auto& [var, triplets] : by_var) {
      SparseMatrix a(block.dim, block.dim);
      a.setFromTriplets(triplets.begin(), triplets.end());  // sums duplicates
      a.prune(0.0);                                         // entries that cancelled
      a.makeCompressed();
      if (var < 0) {
        block.F0 = std::move(a);
      } else if (a.nonZeros() > 0) {
        block.vars.push_back(var);
        block.F.push_back(std::move(a));
      }
    }
  }
  return problem;
}

}  // namespace gyrosyn::solvers
