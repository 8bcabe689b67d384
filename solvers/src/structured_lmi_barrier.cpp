// Structured LMI problems and their fast log-det barrier (see structured_lmi.h and
// docs/solvers.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Sparse>

#include "gyrosyn/solvers/structured_lmi.h"
#include "parallel_internal.h"

namespace gyrosyn::solvers {
namespace {

// Flat index of (i, j), i ≤ j, in a symmetric variable's upper triangle (column by column).
inline int SymIndex(int i, int j) { return j * (j + 1) / 2 + i; }

// Maps the gradient of a scalar function w.r.t. the full matrix V (G_ij = ∂f/∂V_ij, all entries
// independent) to the flat unknowns of variable `var`: sym off-diagonal unknowns drive both
// V_ij and V_ji, so they collect G_ij + G_ji.
void AddFlatGradient(const MatrixVariable& var, const Eigen::MatrixXd& G, Eigen::VectorXd* out) {
  double* g = out->data() + var.offset;
  if (var.symmetric) {
    for (int j = 0; j < var.cols; ++j) {
      for (int i = 0; i < j; ++i) g[SymIndex(i, j)] += G(i, j) + G(j, i);
      g[SymIndex(j, j)] += G(j, j);
    }
  } else {
    for (int j = 0; j < var.cols; ++j) {
      for (int i = 0; i < var.rows; ++i) g[i + var.rows * j] += G(i, j);
    }
  }
}

// Newton kernel of a term pair (t, u) in flat coordinates (s_t × s_u, column-major into K):
//   K[(ij), (kl)] = Σ_σ 2 (M1t(i,l)·M2(j,k) + N1t(i,k)·N2(j,l))
// summed over the symmetrisations σ of (i,j) (if t is symmetric) and (k,l) (if u is), with
// M1t = (R_uᵀ S P_t)ᵀ (a_t×b_u), M2 = R_tᵀ S P_u (b_t×a_u), N1t = (P_uᵀ S P_t)ᵀ (a_t×a_u),
// N2 = R_tᵀ S R_u (b_t×b_u). This is tr(S dF_t(E_ij) S dF_u(E_kl)) (structured_lmi.h).
//
// Special cases: `kUpper` (t = u, K symmetric) fills only rows ≤ column; `kPropU` (u symmetric
// with P_u = β R_u, e.g. rate and LMI2 terms) uses M2 = β N2, N1t = β M1t, so the two products
// coincide under k ↔ l and K = 2β·c_kl·Σ_σ(ij) (M1t(i,l) N2(j,k) + M1t(i,k) N2(j,l)) with
// c_kl = 2 (k ≠ l) or 1: half the work. The inner loops run over contiguous memory.
struct KernelArgs {
  int at, bt, au, bu;
  const double *M1t, *M2, *N1t, *N2;
  double beta;  // kPropU only
  double* K;    // column c0 of K (columns [c0, c1) are stored, ldk apart)
  int ldk;
  int c0, c1;  // the kernel columns (flat unknowns of u) to compute
};

template <bool SymT, bool SymU, bool kPropU, bool kUpper>
void Kernel(const KernelArgs& a) {
  const int at = a.at, bt = a.bt, au = a.au, bu = a.bu;
  const double *M1t = a.M1t, *M2 = a.M2, *N1t = a.N1t, *N2 = a.N2;
  int col = 0;
  for (int l = 0; l < bu; ++l) {
    const int kmax = SymU ? l + 1 : au;
    if (col + kmax <= a.c0) {  // the whole column group lies before the range
      col += kmax;
      continue;
    }
    for (int k = 0; k < kmax; ++k, ++col) {
      if (col < a.c0) continue;
      if (col >= a.c1) return;
      double* out = a.K + static_cast<std::ptrdiff_t>(a.ldk) * (col - a.c0);
      const double* m1l = M1t + at * l;                                         // M1t(·, l)
      const double* m1k = M1t + at * k;                                         // M1t(·, k)
      const double* n1k = N1t + at * k;                                         // N1t(·, k)
      const double* n1l = N1t + at * l;                                         // N1t(·, l)
      const double* m2k = M2 + bt * k;                                          // M2(·, k)
      const double* m2l = M2 + bt * l;                                          // M2(·, l)
      const double* n2l = N2 + bt * l;                                          // N2(·, l)
      const double* n2k = N2 + bt * k;                                          // N2(·, k)
      const double scale = kPropU ? 2.0 * a.beta * (k != l ? 2.0 : 1.0) : 2.0;  // K = scale · Σ
      for (int j = 0; j < bt; ++j) {
        const int row0 = SymT ? j * (j + 1) / 2 : at * j;
        if (kUpper && row0 > col) break;
        int count = SymT ? j + 1 : at;
        if (kUpper) count = std::min(count, col - row0 + 1);
        double* o = out + row0;
        // Off-diagonal rows (i ≠ j when SymT) without branches, then i = j.
        const int off = (SymT && count == j + 1) ? j : count;
        if (kPropU) {
          const double bk = n2k[j], bl = n2l[j];
          if (SymT) {
            const double al = m1l[j], ak = m1k[j];
            for (int i = 0; i < off; ++i) {
              o[i] = scale * (m1l[i] * bk + m1k[i] * bl + al * n2k[i] + ak * n2l[i]);
            }
          } else {
            for (int i = 0; i < off; ++i) o[i] = scale * (m1l[i] * bk + m1k[i] * bl);
          }
          if (off < count) o[j] = scale * (m1l[j] * bk + m1k[j] * bl);
        } else if (SymU) {
          const double m2kj = m2k[j], n2lj = n2l[j], m2lj = m2l[j], n2kj = n2k[j];
          if (SymT) {
            const double m1lj = m1l[j], n1kj = n1k[j], m1kj = m1k[j], n1lj = n1l[j];
            for (int i = 0; i < off; ++i) {
              o[i] = scale * (m1l[i] * m2kj + n1k[i] * n2lj + m1k[i] * m2lj + n1l[i] * n2kj +
                              m1lj * m2k[i] + n1kj * n2l[i] + m1kj * m2l[i] + n1lj * n2k[i]);
            }
          } else {
            for (int i = 0; i < off; ++i) {
              o[i] = scale * (m1l[i] * m2kj + n1k[i] * n2lj + m1k[i] * m2lj + n1l[i] * n2kj);
            }
          }
          if (off < count) {
            o[j] = scale * (m1l[j] * m2kj + n1k[j] * n2lj + m1k[j] * m2lj + n1l[j] * n2kj);
          }
          if (k == l) {  // σ(k,l) has one element: the swapped products were counted twice
            for (int i = 0; i < count; ++i) o[i] *= 0.5;
          }
        } else {
          const double m2kj = m2k[j], n2lj = n2l[j];
          if (SymT) {
            const double m1lj = m1l[j], n1kj = n1k[j];
            for (int i = 0; i < off; ++i) {
              o[i] = scale * (m1l[i] * m2kj + n1k[i] * n2lj + m1lj * m2k[i] + n1kj * n2l[i]);
            }
          } else {
            for (int i = 0; i < off; ++i) o[i] = scale * (m1l[i] * m2kj + n1k[i] * n2lj);
          }
          if (off < count) o[j] = scale * (m1l[j] * m2kj + n1k[j] * n2lj);
        }
      }
    }
  }
}

template <bool kPropU, bool kUpper>
void DispatchKernel(bool sym_t, bool sym_u, const KernelArgs& a) {
  if (sym_t && sym_u) {
    Kernel<true, true, kPropU, kUpper>(a);
  } else if (sym_t) {
    Kernel<true, false, false, kUpper>(a);
  } else if (sym_u) {
    Kernel<false, true, kPropU, kUpper>(a);
  } else {
    Kernel<false, false, false, kUpper>(a);
  }
}

// β with P = β R exactly (up to rounding), or NaN.
double ProportionalFactor(const Eigen::MatrixXd& P, const Eigen::MatrixXd& R) {
  // Only same-shaped P and R can be proportional (the element-wise products below need it).
  if (P.rows() != R.rows() || P.cols() != R.cols()) return std::numeric_limits<double>::quiet_NaN();
  const double rr = R.squaredNorm();
  if (!(rr > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double beta = (P.array() * R.array()).sum() / rr;
  if ((P - beta * R).norm() <= 1e-14 * std::max(P.norm(), 1e-300)) return beta;
  return std::numeric_limits<double>::quiet_NaN();
}

// Fills columns [c0, c1) of K (s_t × s_u) for the term pair into *K (s_t × (c1 − c0)); `same`
// means t = u (K symmetric): then only the rows ≤ column are computed (the rest of *K is left
// unspecified).
void ComputeKernel(const MatrixVariable& vt, const MatrixVariable& vu, bool same, double beta_u,
                   const Eigen::MatrixXd& M1t, const Eigen::MatrixXd& M2,
                   const Eigen::MatrixXd& N1t, const Eigen::MatrixXd& N2, int c0, int c1,
                   Eigen::MatrixXd* K) {
  K->resize(vt.size(), c1 - c0);
  KernelArgs a{vt.rows,
               vt.cols,
               vu.rows,
               vu.cols,
               M1t.data(),
               M2.data(),
               N1t.data(),
               N2.data(),
               beta_u,
               K->data(),
               static_cast<int>(K->rows()),
               c0,
               c1};
  const bool prop = vu.symmetric && std::isfinite(beta_u);
  if (prop && same) {
    DispatchKernel<true, true>(vt.symmetric, vu.symmetric, a);
  } else if (prop) {
    DispatchKernel<true, false>(vt.symmetric, vu.symmetric, a);
  } else if (same) {
    DispatchKernel<false, true>(vt.symmetric, vu.symmetric, a);
  } else {
    DispatchKernel<false, false>(vt.symmetric, vu.symmetric, a);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// StructuredLmiProblem

int StructuredLmiProblem::AddVariable(const std::string& name, int rows, int cols, bool symmetric) {
  if (rows <= 0 || cols <= 0 || (symmetric && rows != cols)) {
    throw std::invalid_argument("StructuredLmiProblem::AddVariable '" + name + "': bad shape " +
                                std::to_string(rows) + "x" + std::to_string(cols) +
                                (symmetric ? " (symmetric needs a square shape)" : ""));
  }
  MatrixVariable var;
  var.name = name;
  var.rows = rows;
  var.cols = cols;
  var.symmetric = symmetric;
  var.offset = num_unknowns_;
  num_unknowns_ += var.size();
  variables_.push_back(var);
  c_.conservativeResize(num_unknowns_);
  c_.tail(var.size()).setZero();
  return static_cast<int>(variables_.size()) - 1;
}

int StructuredLmiProblem::AddBlock(const Eigen::MatrixXd& constant) {
  if (constant.rows() != constant.cols() || constant.rows() == 0) {
    throw std::invalid_argument(
        "StructuredLmiProblem::AddBlock: constant term must be square, got " +
        std::to_string(constant.rows()) + "x" + std::to_string(constant.cols()));
  }
  StructuredBlock block;
  block.constant = 0.5 * (constant + constant.transpose());
  blocks_.push_back(std::move(block));
  return static_cast<int>(blocks_.size()) - 1;
}

void StructuredLmiProblem::AddTerm(int block, const Eigen::MatrixXd& P, const Eigen::MatrixXd& R,
                                   const std::vector<std::pair<int, double>>& vars) {
  const std::string where = "StructuredLmiProblem::AddTerm (block " + std::to_string(block) + ")";
  if (block < 0 || block >= static_cast<int>(blocks_.size())) {
    throw std::invalid_argument(where + ": no such block");
  }
  if (vars.empty()) throw std::invalid_argument(where + ": a term needs a variable");
  const int dim = blocks_[block].dim();
  for (const auto& [v, coefficient] : vars) {
    if (v < 0 || v >= static_cast<int>(variables_.size())) {
      throw std::invalid_argument(where + ": no variable " + std::to_string(v));
    }
    const MatrixVariable& var = variables_[v];
    const MatrixVariable& first = variables_[vars.front().first];
    if (var.rows != first.rows || var.cols != first.cols || var.symmetric != first.symmetric) {
      throw std::invalid_argument(where + ": variables '" + first.name + "' and '" + var.name +
                                  "' differ in shape");
    }
    if (!std::isfinite(coefficient))
      throw std::invalid_argument(where + ": coefficient not finite");
  }
  const MatrixVariable& var = variables_[vars.front().first];
  if (P.rows() != dim || P.cols() != var.rows || R.rows() != dim || R.cols() != var.cols) {
    throw std::invalid_argument(where + ": expected P " + std::to_string(dim) + "x" +
                                std::to_string(var.rows) + " and R " + std::to_string(dim) + "x" +
                                std::to_string(var.cols) + ", got P " + std::to_string(P.rows()) +
                                "x" + std::to_string(P.cols()) + " and R " +
                                std::to_string(R.rows()) + "x" + std::to_string(R.cols()));
  }
  StructuredTerm term{vars, P, R, ProportionalFactor(P, R), {}};
  // R = a selection of identity columns (one 1 per column, zeros elsewhere)?
  std::vector<int> rows;
  for (int c = 0; c < R.cols(); ++c) {
    int row = -1, nonzeros = 0;
    for (int r = 0; r < R.rows(); ++r) {
      if (R(r, c) != 0.0) {
        ++nonzeros;
        row = r;
      }
    }
    if (nonzeros != 1 || R(row, c) != 1.0) {
      rows.clear();
      break;
    }
    rows.push_back(row);
  }
  term.r_rows = rows;
  blocks_[block].terms.push_back(std::move(term));
}

void StructuredLmiProblem::AddObjective(int var, const Eigen::MatrixXd& W) {
  const MatrixVariable& v = variables_.at(var);
  if (W.rows() != v.rows || W.cols() != v.cols) {
    throw std::invalid_argument("StructuredLmiProblem::AddObjective: weight of '" + v.name +
                                "' must be " + std::to_string(v.rows) + "x" +
                                std::to_string(v.cols));
  }
  Eigen::VectorXd flat = Eigen::VectorXd::Zero(num_unknowns_);
  AddFlatGradient(v, W, &flat);
  c_ += flat;
}

Eigen::MatrixXd StructuredLmiProblem::Value(int var,
                                            const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const MatrixVariable& v = variables_.at(var);
  Eigen::MatrixXd value(v.rows, v.cols);
  const double* p = x.data() + v.offset;
  if (v.symmetric) {
    for (int j = 0; j < v.cols; ++j) {
      for (int i = 0; i <= j; ++i) value(i, j) = value(j, i) = p[SymIndex(i, j)];
    }
  } else {
    for (int j = 0; j < v.cols; ++j) {
      for (int i = 0; i < v.rows; ++i) value(i, j) = p[i + v.rows * j];
    }
  }
  return value;
}

void StructuredLmiProblem::SetValue(int var, const Eigen::MatrixXd& value,
                                    Eigen::VectorXd* x) const {
  const MatrixVariable& v = variables_.at(var);
  if (value.rows() != v.rows || value.cols() != v.cols) {
    throw std::invalid_argument("StructuredLmiProblem::SetValue: '" + v.name + "' must be " +
                                std::to_string(v.rows) + "x" + std::to_string(v.cols));
  }
  if (x->size() != num_unknowns_) x->conservativeResize(num_unknowns_);
  double* p = x->data() + v.offset;
  if (v.symmetric) {
    for (int j = 0; j < v.cols; ++j) {
      for (int i = 0; i <= j; ++i) p[SymIndex(i, j)] = value(i, j);
    }
  } else {
    for (int j = 0; j < v.cols; ++j) {
      for (int i = 0; i < v.rows; ++i) p[i + v.rows * j] = value(i, j);
    }
  }
}

Eigen::MatrixXd StructuredLmiProblem::BlockValue(int j,
                                                 const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const StructuredBlock& block = blocks_.at(j);
  Eigen::MatrixXd F = block.constant;
  Eigen::MatrixXd Q;
  for (const StructuredTerm& term : block.terms) {
    Eigen::MatrixXd U = Eigen::MatrixXd::Zero(term.P.cols(), term.R.cols());
    for (const auto& [v, coefficient] : term.vars) U += coefficient * Value(v, x);
    if (term.r_rows.empty()) {
      Q.noalias() = term.P * U * term.R.transpose();
    } else {
      // R selects identity columns: P U Rᵀ is P U placed in the columns r_rows.
      Q.setZero(block.dim(), block.dim());
      const Eigen::MatrixXd PU = term.P * U;
      Q(Eigen::all, term.r_rows) = PU;
    }
    F += Q + Q.transpose();  // one rounding per entry pair: F stays exactly symmetric
  }
  return F;
}

SdpProblem StructuredLmiProblem::ToSdp(const std::string& name) const {
  SdpProblem sdp;
  sdp.name = name;
  sdp.c = c_;
  sdp.blocks.reserve(blocks_.size());
  for (const StructuredBlock& block : blocks_) {
    SdpBlock out;
    out.dim = block.dim();
    out.diagonal = false;
    out.F0 = (-block.constant).sparseView(0.0, 0.0);
    // Which variables enter this block, with all terms they appear in.
    std::vector<std::vector<std::pair<const StructuredTerm*, double>>> uses(variables_.size());
    for (const StructuredTerm& term : block.terms) {
      for (const auto& [v, coefficient] : term.vars) uses[v].push_back({&term, coefficient});
    }
    Eigen::MatrixXd F(out.dim, out.dim);
    for (size_t v = 0; v < variables_.size(); ++v) {
      if (uses[v].empty()) continue;
      const MatrixVariable& var = variables_[v];
      // Basis matrix of each unknown, in flat order: E_ij (+ E_ji when symmetric, i ≠ j).
      std::vector<std::pair<int, int>> basis;
      for (int j = 0; j < var.cols; ++j) {
        const int imax = var.symmetric ? j + 1 : var.rows;
        for (int i = 0; i < imax; ++i) basis.push_back({i, j});
      }
      for (int local = 0; local < var.size(); ++local) {
        const auto [i, j] = basis[local];
        F.setZero();
        for (const auto& [term, coefficient] : uses[v]) {
          // He(P E_ij Rᵀ) = P_:i R_:jᵀ + R_:j P_:iᵀ.
          Eigen::MatrixXd Q = coefficient * term->P.col(i) * term->R.col(j).transpose();
          if (var.symmetric && i != j) {
            Q += coefficient * term->P.col(j) * term->R.col(i).transpose();
          }
          F += Q + Q.transpose();
        }
        if ((F.array() != 0.0).any()) {
          out.vars.push_back(var.offset + local);
          out.F.push_back(F.sparseView(0.0, 0.0));
        }
      }
    }
    sdp.blocks.push_back(std::move(out));
  }
  return sdp;
}

bool StructuredLmiProblem::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (variables_.empty() || num_unknowns_ == 0) return fail("no decision variables");
  if (blocks_.empty()) return fail("no LMI blocks");
  if (!c_.allFinite()) return fail("objective has a non-finite entry");
  for (size_t j = 0; j < blocks_.size(); ++j) {
    const StructuredBlock& block = blocks_[j];
    const std::string where = "block " + std::to_string(j);
    if (!block.constant.allFinite()) return fail(where + ": constant term is not finite");
    for (size_t t = 0; t < block.terms.size(); ++t) {
      const StructuredTerm& term = block.terms[t];
      if (!term.P.allFinite() || !term.R.allFinite()) {
        return fail(where + ", term " + std::to_string(t) + ": P or R is not finite");
      }
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// StructuredLmiBarrier

StructuredLmiBarrier::StructuredLmiBarrier(StructuredLmiProblem problem)
    : problem_(std::move(problem)),
      factors_(problem_.blocks().size()),
      inverses_(problem_.blocks().size()),
      inverse_ready_(problem_.blocks().size(), 0),
      products_(problem_.blocks().size()) {}

const Eigen::MatrixXd& StructuredLmiBarrier::inverse(int j) const {
  if (!inverse_ready_[j]) {
    const int dim = problem_.blocks()[j].dim();
    Eigen::MatrixXd& S = inverses_[j];
    S = factors_[j].solve(Eigen::MatrixXd::Identity(dim, dim));
    S = 0.5 * (S + S.transpose()).eval();
    inverse_ready_[j] = 1;
  }
  return inverses_[j];
}

Eigen::MatrixXd StructuredLmiBarrier::BlockValue(int j,
                                                 const Eigen::Ref<const Eigen::VectorXd>& x) const {
  return problem_.BlockValue(j, x);
}

bool StructuredLmiBarrier::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                    double* value, Eigen::VectorXd* gradient,
                                    Eigen::MatrixXd* hessian) {
  const std::vector<MatrixVariable>& vars = problem_.variables();
  const std::vector<StructuredBlock>& blocks = problem_.blocks();
  const int m = problem_.num_vars();
  const int nb = static_cast<int>(blocks.size());
  std::vector<Eigen::MatrixXd> V(vars.size());
  for (size_t v = 0; v < vars.size(); ++v) V[v] = problem_.Value(static_cast<int>(v), x);

  // Per block, in parallel (every block writes only its own slots): F, its Cholesky factor and
  // log det, S = F⁻¹ and the products S·P_t, S·R_t, and the gradient of every term
  // ∂/∂U_t = −2 P_tᵀ S R_t. The sums over blocks follow in block order.
  std::vector<double> logdet(static_cast<size_t>(nb), 0.0);
  std::vector<char> inside(static_cast<size_t>(nb), 0);
  std::vector<std::vector<Eigen::MatrixXd>> term_gradient(gradient ? nb : 0);
  const bool need_inverse = gradient != nullptr || hessian != nullptr;
  internal::RunTasks(threads_, nb, [&](int b) {
    const StructuredBlock& block = blocks[b];
    const int dim = block.dim();
    Eigen::MatrixXd F = block.constant;
    F.diagonal().array() += shift;
    for (const StructuredTerm& term : block.terms) {
      Eigen::MatrixXd U = Eigen::MatrixXd::Zero(term.P.cols(), term.R.cols());
      for (const auto& [v, coefficient] : term.vars) U += coefficient * V[v];
      const Eigen::MatrixXd PU = term.P * U;
      if (!term.r_rows.empty()) {  // R selects rows: He(PU Rᵀ) adds PU to columns and rows
        for (size_t c = 0; c < term.r_rows.size(); ++c) {
          F.col(term.r_rows[c]) += PU.col(c);
          F.row(term.r_rows[c]) += PU.col(c).transpose();
        }
      } else {
        const Eigen::MatrixXd Q = PU * term.R.transpose();
        F += Q + Q.transpose();
      }
    }
    if (!F.allFinite()) return;
    factors_[b].compute(F);
    inverse_ready_[b] = 0;
    if (factors_[b].info() != Eigen::Success) return;
    const auto L = factors_[b].matrixLLT().diagonal();
    double sum = 0.0;
    for (int i = 0; i < dim; ++i) {
      if (!(L(i) > 0.0)) return;
      sum += 2.0 * std::log(L(i));
    }
    logdet[b] = sum;
    inside[b] = 1;
    if (!need_inverse) return;  // S_j is formed on demand by inverse(j)
    const Eigen::MatrixXd& S = inverse(b);
    ScaledProducts(block, S, &products_[b]);
    if (gradient) {
      const Products& pr = products_[b];
      term_gradient[b].resize(block.terms.size());
      for (size_t t = 0; t < block.terms.size(); ++t) {
        const StructuredTerm& term = block.terms[t];
        // Pᵀ S R = (S P)ᵀ R.
        term_gradient[b][t] =
            term.r_rows.empty()
                ? Eigen::MatrixXd(-2.0 * term.P.transpose() * pr.SR[t])
                : Eigen::MatrixXd(-2.0 * pr.SP[t](term.r_rows, Eigen::all).transpose());
      }
    }
  });
  double phi = 0.0;
  for (int b = 0; b < nb; ++b) {
    if (!inside[b]) return false;
    phi -= logdet[b];
  }
  if (value) *value = phi;
  if (gradient) {
    // Gradient w.r.t. the full matrices (entries independent), mapped to flat at the end.
    std::vector<Eigen::MatrixXd> G(vars.size());
    for (size_t v = 0; v < vars.size(); ++v) G[v].setZero(vars[v].rows, vars[v].cols);
    for (int b = 0; b < nb; ++b) {
      for (size_t t = 0; t < blocks[b].terms.size(); ++t) {
        for (const auto& [v, coefficient] : blocks[b].terms[t].vars) {
          G[v] += coefficient * term_gradient[b][t];
        }
      }
    }
    gradient->setZero(m);
    for (size_t v = 0; v < vars.size(); ++v) AddFlatGradient(vars[v], G[v], gradient);
  }
  if (hessian) AssembleHessian(hessian);
  return true;
}

void StructuredLmiBarrier::ScaledProducts(const StructuredBlock& block, const Eigen::MatrixXd& S,
                                          Products* products) const {
  std::vector<Eigen::MatrixXd>& SP = products->SP;
  std::vector<Eigen::MatrixXd>& SR = products->SR;
  const size_t nt = block.terms.size();
  SP.resize(nt);
  SR.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    const StructuredTerm& term = block.terms[t];
    if (term.r_rows.empty()) {
      SR[t].noalias() = S * term.R;
    } else {
      SR[t] = S(Eigen::all, term.r_rows);
    }
    if (std::isfinite(term.p_over_r)) {
      SP[t] = term.p_over_r * SR[t];
    } else {
      SP[t].noalias() = S * term.P;
    }
  }
}

// H = A + Aᵀ with A = Σ over blocks and term pairs t ≤ u of the kernels K_tu (structured_lmi.h)
// scattered to the variable tiles: for t < u, A[v, w] += c_v c_w K_tu for v ∈ t, w ∈ u; for
// t = u (K symmetric, K = U + Uᵀ + D with U strictly upper and D diagonal), A[v, w] +=
// c_v c_w (U + D/2) for every ordered pair v, w ∈ t, which gives H[v, w] = c_v c_w K.
//
// Threads: slice τ of T owns a fixed range of local columns of every variable of s unknowns
// (SliceBounds), i.e. a fixed set of columns of A, and computes only those kernel columns.
// Every entry of A is thus summed by one thread, in the order (block, t, u, v, w) whatever T
// is: the result is the same bit for bit for any thread count.
const std::vector<std::vector<int>>& StructuredLmiBarrier::SliceBounds(int slices) {
  if (bounds_slices_ == slices) return slice_bounds_;
  // The work of local column c of a variable of s unknowns, over every term pair whose column
  // variable has s unknowns (the kernel columns are scattered to every variable of that term,
  // so all variables of one size share their cut): its kernel rows (c + 1 when t = u: the
  // upper triangle only, else s_t), each one kernel evaluation (weight 4: a few fused
  // products) plus one scatter per variable pair. Equal shares of the prefix sums give the
  // bounds. A function of the structure and T only, so the same for every call.
  const std::vector<MatrixVariable>& vars = problem_.variables();
  std::map<int, std::vector<double>> work;  // size → work per column
  for (const MatrixVariable& v : vars) work[v.size()].assign(static_cast<size_t>(v.size()), 0.0);
  for (const StructuredBlock& block : problem_.blocks()) {
    const size_t nt = block.terms.size();
    for (size_t t = 0; t < nt; ++t) {
      const StructuredTerm& tt = block.terms[t];
      const int st = vars[tt.vars.front().first].size();
      for (size_t u = t; u < nt; ++u) {
        const StructuredTerm& tu = block.terms[u];
        const int su = vars[tu.vars.front().first].size();
        const double per_row = 4.0 + static_cast<double>(tt.vars.size() * tu.vars.size());
        std::vector<double>& w = work[su];
        for (int c = 0; c < su; ++c) w[c] += per_row * (t == u ? c + 1 : st);
      }
    }
  }
  std::map<int, std::vector<int>> by_size;
  for (const auto& [size, w] : work) {
    std::vector<int>& bounds = by_size[size];
    bounds.assign(static_cast<size_t>(slices) + 1, size);
    bounds[0] = 0;
    double total = 0.0;
    for (double x : w) total += x;
    double sum = 0.0;
    int tau = 1;
    for (int c = 0; c < size && tau < slices; ++c) {
      sum += w[c];
      while (tau < slices && sum >= total * tau / slices) bounds[tau++] = c + 1;
    }
  }
  slice_bounds_.clear();
  for (const MatrixVariable& v : vars) slice_bounds_.push_back(by_size.at(v.size()));
  bounds_slices_ = slices;
  return slice_bounds_;
}

void StructuredLmiBarrier::AssembleHessian(Eigen::MatrixXd* hessian) {
  const std::vector<MatrixVariable>& vars = problem_.variables();
  const std::vector<StructuredBlock>& blocks = problem_.blocks();
  const int m = problem_.num_vars();
  const int slices = std::max(1, threads_);
  accumulator_.resize(m, m);
  // Made before the tasks start (the cache is not thread-safe); the tasks only read it.
  const std::vector<std::vector<int>>& bounds = SliceBounds(slices);
  internal::RunTasks(slices, slices, [&](int slice) {
    // Zero this slice's columns of A.
    for (size_t v = 0; v < vars.size(); ++v) {
      const int c0 = bounds[v][slice], c1 = bounds[v][slice + 1];
      accumulator_.middleCols(vars[v].offset + c0, c1 - c0).setZero();
    }
    Eigen::MatrixXd M1t, M2, N1t, N2, K;
    for (size_t b = 0; b < blocks.size(); ++b) {
      const StructuredBlock& block = blocks[b];
      const std::vector<Eigen::MatrixXd>& SP = products_[b].SP;
      const std::vector<Eigen::MatrixXd>& SR = products_[b].SR;
      const size_t nt = block.terms.size();
      for (size_t t = 0; t < nt; ++t) {
        const StructuredTerm& tt = block.terms[t];
        const MatrixVariable& vt = vars[tt.vars.front().first];
        for (size_t u = t; u < nt; ++u) {
          const StructuredTerm& tu = block.terms[u];
          const MatrixVariable& vu = vars[tu.vars.front().first];
          const std::vector<int>& b_u = bounds[tu.vars.front().first];
          const int c0 = b_u[slice], c1 = b_u[slice + 1];
          if (c0 >= c1) continue;
          // M1t = (R_uᵀ S P_t)ᵀ, M2 = R_tᵀ S P_u, N1t = (P_uᵀ S P_t)ᵀ, N2 = R_tᵀ S R_u;
          // selections R are row gathers.
          if (tu.r_rows.empty()) {
            M1t.noalias() = SP[t].transpose() * tu.R;
          } else {
            M1t = SP[t](tu.r_rows, Eigen::all).transpose();
          }
          if (tt.r_rows.empty()) {
            M2.noalias() = tt.R.transpose() * SP[u];
            N2.noalias() = tt.R.transpose() * SR[u];
          } else {
            M2 = SP[u](tt.r_rows, Eigen::all);
            N2 = SR[u](tt.r_rows, Eigen::all);
          }
          const bool prop_u = vu.symmetric && std::isfinite(tu.p_over_r);
          if (!prop_u) N1t.noalias() = SP[t].transpose() * tu.P;
          const bool same = t == u;
          ComputeKernel(vt, vu, same, tu.p_over_r, M1t, M2, N1t, N2, c0, c1, &K);
          const int st = vt.size();
          if (same) {
            for (int c = c0; c < c1; ++c) K(c, c - c0) *= 0.5;  // U + D/2 (rows ≤ c only)
          }
          for (const auto& [v, cv] : tt.vars) {
            for (const auto& [w, cw] : tu.vars) {
              const double weight = cv * cw;
              double* a = accumulator_.data() + static_cast<std::ptrdiff_t>(m) * vars[w].offset +
                          vars[v].offset;
              for (int c = c0; c < c1; ++c) {
                double* column = a + static_cast<std::ptrdiff_t>(m) * c;
                const double* k = K.data() + static_cast<std::ptrdiff_t>(st) * (c - c0);
                const int rows = same ? c + 1 : st;
                for (int r = 0; r < rows; ++r) column[r] += weight * k[r];
              }
            }
          }
        }
      }
    }
  });
  hessian->resize(m, m);
  // H = A + Aᵀ, by column slices (each entry one addition: no order to fix).
  internal::RunTasks(slices, slices, [&](int slice) {
    const int c0 = m * slice / slices, c1 = m * (slice + 1) / slices;
    for (int c = c0; c < c1; ++c) {
      hessian->col(c) = accumulator_.col(c) + accumulator_.row(c).transpose();
    }
  });
}

bool StructuredLmiBarrier::ScaledHessian(const std::vector<Eigen::MatrixXd>& S,
                                         Eigen::MatrixXd* hessian) {
  const size_t nb = problem_.blocks().size();
  if (S.size() != nb) return false;
  for (size_t b = 0; b < nb; ++b) {
    const StructuredBlock& block = problem_.blocks()[b];
    if (S[b].rows() != block.dim() || S[b].cols() != block.dim() || !S[b].allFinite()) {
      return false;
    }
  }
  internal::RunTasks(threads_, static_cast<int>(nb),
                     [&](int b) { ScaledProducts(problem_.blocks()[b], S[b], &products_[b]); });
  AssembleHessian(hessian);
  return true;
}

void StructuredLmiBarrier::Adjoint(const std::vector<Eigen::MatrixXd>& W,
                                   Eigen::VectorXd* out) const {
  const std::vector<MatrixVariable>& vars = problem_.variables();
  const std::vector<StructuredBlock>& blocks = problem_.blocks();
  // The products per term in parallel (each block writes its own), summed below in the order
  // (block, term) whatever the thread count.
  std::vector<std::vector<Eigen::MatrixXd>> term_products(blocks.size());
  internal::RunTasks(threads_, static_cast<int>(blocks.size()), [&](int b) {
    const std::vector<StructuredTerm>& terms = blocks[b].terms;
    term_products[b].resize(terms.size());
    for (size_t t = 0; t < terms.size(); ++t) {
      // tr(W He(P U Rᵀ)) = 2 tr(Rᵀ W P U) for symmetric W: ∂/∂U = 2 Pᵀ W R, where W R is
      // a column gather when R selects identity columns.
      const StructuredTerm& term = terms[t];
      if (term.r_rows.empty()) {
        term_products[b][t].noalias() = 2.0 * term.P.transpose() * W[b] * term.R;
      } else {
        const Eigen::MatrixXd WR = W[b](Eigen::all, term.r_rows);
        term_products[b][t].noalias() = 2.0 * term.P.transpose() * WR;
      }
    }
  });
  std::vector<Eigen::MatrixXd> G(vars.size());
  for (size_t v = 0; v < vars.size(); ++v) G[v].setZero(vars[v].rows, vars[v].cols);
  for (size_t b = 0; b < blocks.size(); ++b) {
    for (size_t t = 0; t < blocks[b].terms.size(); ++t) {
      for (const auto& [v, coefficient] : blocks[b].terms[t].vars) {
        G[v] += coefficient * term_products[b][t];
      }
    }
  }
  out->setZero(problem_.num_vars());
  for (size_t v = 0; v < vars.size(); ++v) AddFlatGradient(vars[v], G[v], out);
}

}  // namespace gyrosyn::solvers
