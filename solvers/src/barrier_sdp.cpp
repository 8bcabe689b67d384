// LmiBarrier defaults, the generic SdpLmiBarrier and the phase-I ShiftedLmiBarrier.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "gyrosyn/solvers/barrier.h"
#include "parallel_internal.h"

namespace gyrosyn::solvers {

int LmiBarrier::barrier_parameter() const {
  int nu = 0;
  for (int j = 0; j < num_blocks(); ++j) nu += block_dim(j);
  return nu;
}

void LmiBarrier::Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const {
  const int m = num_vars();
  out->setZero(m);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
  for (int j = 0; j < num_blocks(); ++j) {
    const Eigen::MatrixXd offset = BlockValue(j, x);
    for (int i = 0; i < m; ++i) {
      x(i) = 1.0;
      (*out)(i) += (BlockValue(j, x) - offset).cwiseProduct(W[j]).sum();
      x(i) = 0.0;
    }
  }
}

bool LmiBarrier::EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                double* value, Eigen::VectorXd* gradient,
                                Eigen::SparseMatrix<double>* hessian) {
  if (hessian == nullptr) return Evaluate(x, shift, value, gradient, nullptr);
  assert(hessian->isCompressed() && hessian->rows() == num_vars());
  Eigen::MatrixXd dense;
  if (!Evaluate(x, shift, value, gradient, &dense)) return false;
  for (int c = 0; c < hessian->outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(*hessian, c); it; ++it) {
      it.valueRef() = dense(it.row(), c);
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// SdpLmiBarrier

namespace {

// One block of the problem, preprocessed for barrier evaluations.
struct BlockData {
  int dim = 0;
  bool diagonal = false;
  std::vector<int> vars;  // global variable indices, ascending

  // Lower-triangle entries (r ≥ c) of every F_k, concatenated; entries of local var k are
  // [start[k], start[k+1]). idx = r + c·dim (column-major position), weight = value·(2 if r≠c).
  std::vector<int> start;
  std::vector<int> idx;
  std::vector<double> value;      // F_k[r, c]
  std::vector<double> weight;     // F_k[r, c]·(r ≠ c ? 2 : 1), so tr(F_k G) = Σ weight·G[idx]
  Eigen::MatrixXd minus_f0;       // −F0 (dense, full), dense blocks only
  Eigen::VectorXd minus_f0_diag;  // diagonal blocks

  // G_k = S F_k S. Low-rank route: F_k = P-cover (rows cover_rows) ⇒ G_k = M + Mᵀ, M = S_R (S U)ᵀ.
  std::vector<bool> use_cover;
  std::vector<std::vector<int>> cover_rows;
  std::vector<Eigen::SparseMatrix<double>> cover_u;   // (dim × |R|)
  std::vector<Eigen::SparseMatrix<double>> sparse_f;  // full F_k when not using the cover

  // Pair route (chosen per block when it costs less, see ChoosePairRoute): with every F_k
  // written through its cover, F_k = Σ_{p∈k} (e_{r_p} u_pᵀ + u_p e_{r_p}ᵀ),
  //   tr(F_i S F_k S) = 2 Σ_{p∈i, q∈k} [S(r_p, r_q)·W(p, q) + SU(r_q, p)·SU(r_p, q)],
  // SU = S U and W = Uᵀ S U over all C cover columns U of the block: two GEMMs per assembly,
  // then O(|cover_i|·|cover_k|) per Hessian entry instead of a product S F_k S per variable
  // and a gather of nnz(F_i) per entry.
  bool pair_route = false;
  Eigen::MatrixXd U;                   // (dim × C) the cover columns of every variable, in order
  std::vector<int> col_row;            // r_p of each cover column
  std::vector<int> var_cols;           // columns [var_cols[k], var_cols[k+1]) belong to local var k
  mutable Eigen::MatrixXd SU, SUt, W;  // workspace of the last assembly

  // Dot route of the gathers (dense blocks off the pair route): for a variable i whose cover
  // columns are mostly full, tr(F_i G) = 2 Σ_{p∈i} u_pᵀ G(·, r_p) with G symmetric, one
  // contiguous dot product of length dim per cover column instead of nnz(F_i) indirect loads.
  // dot_first[i] < 0: gather; else variable i's cover columns are dot_u's columns
  // [dot_first[i], dot_first[i] + |cover_rows[i]|).
  std::vector<int> dot_first;
  std::vector<int> dot_row;  // r_p per dot column
  Eigen::MatrixXd dot_u;     // (dim × dot columns)
  bool any_dot = false;

  // Diagonal blocks: per row a, the (global var, value) pairs, vars ascending.
  std::vector<std::vector<std::pair<int, double>>> rows;

  // Sparse Hessian (built with the pattern): position in the pattern's values of the entry
  // (vars[k], vars[i]), i ≤ k, at hpos[k(k+1)/2 + i]; for diagonal blocks, of the entry
  // (rows[a][p].first, rows[a][q].first), q ≤ p, at hpos[row_offset[a] + p(p+1)/2 + q].
  std::vector<int> hpos;
  std::vector<size_t> row_offset;

  // Workspace of the last evaluation: F, its factor, S = F⁻¹ (dense blocks) or d = F and
  // s_diag = 1/d (diagonal blocks), the block's gradient contributions per local variable.
  Eigen::MatrixXd F, S;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd d, s_diag, grad;
  double logdet = 0.0;
  bool inside = false;
};

// Per-thread workspace of the Hessian assembly: G_k = S F_k S from its row cover (P, Q) or a
// dense product (M).
struct AssemblyWork {
  Eigen::MatrixXd G, P, Q, M;
};

// Greedy row cover of the symmetric pattern given by lower triplets: returns rows R and the
// (dim × |R|) matrix U with F = Σ_r e_r u_rᵀ + u_r e_rᵀ.
void BuildCover(int dim, const std::vector<int>& rr, const std::vector<int>& cc,
                const std::vector<double>& vv, std::vector<int>* rows,
                Eigen::SparseMatrix<double>* u) {
  const size_t n = rr.size();
  std::vector<bool> covered(n, false);
  std::vector<int> count(static_cast<size_t>(dim), 0);
  for (size_t t = 0; t < n; ++t) {
    ++count[rr[t]];
    if (cc[t] != rr[t]) ++count[cc[t]];
  }
  std::vector<Eigen::Triplet<double>> trip;
  size_t remaining = n;
  rows->clear();
  while (remaining > 0) {
    const int r = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
    const int col = static_cast<int>(rows->size());
    rows->push_back(r);
    for (size_t t = 0; t < n; ++t) {
      if (covered[t] || (rr[t] != r && cc[t] != r)) continue;
      covered[t] = true;
      --remaining;
      --count[rr[t]];
      if (cc[t] != rr[t]) --count[cc[t]];
      if (rr[t] == cc[t]) {
        trip.emplace_back(r, col, 0.5 * vv[t]);
      } else {
        const int other = rr[t] == r ? cc[t] : rr[t];
        trip.emplace_back(other, col, vv[t]);
      }
    }
  }
  u->resize(dim, static_cast<int>(rows->size()));
  u->setFromTriplets(trip.begin(), trip.end());
}

// Variable k's cover columns u_p, dense, into columns first, first + 1, … of *U (zeroed by the
// caller), and their rows r_p appended to *rows.
void CopyCover(const BlockData& b, int k, int first, Eigen::MatrixXd* U, std::vector<int>* rows) {
  const Eigen::SparseMatrix<double>& u = b.cover_u[k];
  for (int c = 0; c < u.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(u, c); it; ++it) {
      (*U)(it.row(), first + c) = it.value();
    }
    rows->push_back(b.cover_rows[k][c]);
  }
}

// Sets b.pair_route (and U, col_row, var_cols) when the pair formula is cheaper for this dense
// block than the per-variable products and gathers. Costs in multiply-adds, the GEMMs counted
// at half (they run at about twice the rate of the indirect gathers here).
void ChoosePairRoute(BlockData* b) {
  const int n = b->dim;
  const int nv = static_cast<int>(b->vars.size());
  // Blocks below 20 rows keep the per-variable route: their products cost next to nothing.
  if (n < 20) return;
  // columns: C so far; pairs: Σ_k |cover_k|·Σ_{i≤k} |cover_i|; gathered: Σ_{i≤k} nnz(F_i).
  double columns = 0.0, pairs = 0.0, old_cost = 0.0, gathered = 0.0;
  for (int k = 0; k < nv; ++k) {
    const double c = static_cast<double>(b->cover_rows[k].size());
    columns += c;
    pairs += c * columns;
    // G_k = S F_k S: the cover's two products and the symmetrisation, or two dense products.
    old_cost += b->use_cover[k] ? (2.0 * c + 1.0) * n * n : 2.0 * n * n * n;
    gathered += b->start[k + 1] - b->start[k];
    old_cost += gathered;  // the entries i ≤ k gather nnz(F_i) each
  }
  const double new_cost = 0.5 * (2.0 * n * n * columns + n * columns * columns) + 2.0 * pairs;
  // W is C × C: at most 3000 columns (72 MB) per block. A fifth of margin: the estimate is
  // rough, and near a tie the GEMMs lose (theta1: 0.96).
  if (!(new_cost < 0.8 * old_cost) || columns > 3000.0) return;
  b->pair_route = true;
  const int C = static_cast<int>(columns);
  b->U.setZero(n, C);
  b->col_row.clear();
  b->var_cols.assign(1, 0);
  for (int k = 0; k < nv; ++k) {
    CopyCover(*b, k, b->var_cols.back(), &b->U, &b->col_row);
    b->var_cols.push_back(b->var_cols.back() + static_cast<int>(b->cover_rows[k].size()));
  }
}

// The dot route per variable (see BlockData::dot_first), in blocks of at least 20 rows: taken
// when the variable's cover columns hold at least two thirds of a dense column's entries on
// average, i.e. the dot products read at most 1.5× the entries the gather would.
void ChooseDotRoute(BlockData* b) {
  const int n = b->dim;
  const int nv = static_cast<int>(b->vars.size());
  b->dot_first.assign(static_cast<size_t>(nv), -1);
  b->dot_row.clear();
  b->any_dot = false;
  if (n < 20) return;  // small blocks: the gathers cost next to nothing
  std::vector<int> chosen;
  int columns = 0;
  for (int k = 0; k < nv; ++k) {
    const double nnz = b->start[k + 1] - b->start[k];
    const double c = static_cast<double>(b->cover_rows[k].size());
    if (c > 0 && c * n <= 1.5 * nnz) {
      chosen.push_back(k);
      b->dot_first[k] = columns;
      columns += static_cast<int>(c);
    }
  }
  b->any_dot = !chosen.empty();
  if (!b->any_dot) return;
  b->dot_u.setZero(n, columns);
  for (int k : chosen) CopyCover(*b, k, b->dot_first[k], &b->dot_u, &b->dot_row);
}

// Where the Hessian contributions of a block go: a dense lower triangle ...
struct DenseSink {
  double* data;
  Eigen::Index ld;
  void Clear(int m) {
    for (int c = 0; c < m; ++c) std::fill(data + c * ld + c, data + c * ld + m, 0.0);
  }
  // H(vars[k], vars[i]) += v, i ≤ k.
  void Add(const BlockData& b, int k, int i, double v) const {
    data[b.vars[k] + ld * b.vars[i]] += v;
  }
  // H(rows[a][p].var, rows[a][q].var) += v, q ≤ p.
  void AddDiagonal(const BlockData& b, int a, int p, int q, double v) const {
    data[b.rows[a][p].first + ld * b.rows[a][q].first] += v;
  }
};

// ... or the values of a sparse lower triangle with the barrier's pattern.
struct SparseSink {
  double* values;
  Eigen::Index nnz;
  void Clear(int /*m*/) { std::fill(values, values + nnz, 0.0); }
  void Add(const BlockData& b, int k, int i, double v) const {
    values[b.hpos[static_cast<size_t>(k) * (k + 1) / 2 + i]] += v;
  }
  void AddDiagonal(const BlockData& b, int a, int p, int q, double v) const {
    values[b.hpos[b.row_offset[a] + static_cast<size_t>(p) * (p + 1) / 2 + q]] += v;
  }
};

// Position of entry (row, col) in a compressed lower-triangle pattern (must exist).
int PatternPosition(const Eigen::SparseMatrix<double>& pattern, int row, int col) {
  const int* begin = pattern.innerIndexPtr() + pattern.outerIndexPtr()[col];
  const int* end = pattern.innerIndexPtr() + pattern.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  assert(it != end && *it == row);
  return static_cast<int>(it - pattern.innerIndexPtr());
}

}  // namespace

struct SdpLmiBarrier::Impl {
  const SdpProblem* problem = nullptr;
  std::vector<BlockData> blocks;
  int64_t hessian_nonzeros = -2;  // −2: not counted yet
  bool pattern_built = false;
  Eigen::SparseMatrix<double> pattern;

  // Rows of column c (≥ c) of the Hessian structure, unsorted, via the stamp array `mark`.
  // var_blocks[c]: dense blocks containing c; var_rows[c]: (diagonal block, row) containing c.
  template <class Visit>
  void ForEachColumn(const Visit& visit) const {
    const int m = problem->num_vars();
    std::vector<std::vector<int>> var_blocks(static_cast<size_t>(m));
    std::vector<std::vector<std::pair<int, int>>> var_rows(static_cast<size_t>(m));
    for (size_t j = 0; j < blocks.size(); ++j) {
      const BlockData& b = blocks[j];
      if (b.diagonal) {
        for (int a = 0; a < b.dim; ++a) {
          for (const auto& entry : b.rows[a]) {
            var_rows[entry.first].emplace_back(static_cast<int>(j), a);
          }
        }
      } else {
        for (int v : b.vars) var_blocks[v].push_back(static_cast<int>(j));
      }
    }
    std::vector<int> mark(static_cast<size_t>(m), -1);
    std::vector<int> rows;
    for (int c = 0; c < m; ++c) {
      rows.assign(1, c);
      mark[c] = c;
      for (int j : var_blocks[c]) {
        const std::vector<int>& vars = blocks[j].vars;
        for (auto it = std::lower_bound(vars.begin(), vars.end(), c); it != vars.end(); ++it) {
          if (mark[*it] != c) {
            mark[*it] = c;
            rows.push_back(*it);
          }
        }
      }
      for (const auto& [j, a] : var_rows[c]) {
        for (const auto& entry : blocks[j].rows[a]) {
          if (entry.first > c && mark[entry.first] != c) {
            mark[entry.first] = c;
            rows.push_back(entry.first);
          }
        }
      }
      visit(c, &rows);
    }
  }

  void BuildPattern() {
    const int m = problem->num_vars();
    std::vector<int> outer(static_cast<size_t>(m) + 1, 0);
    std::vector<int> inner;
    inner.reserve(static_cast<size_t>(std::max<int64_t>(hessian_nonzeros, 0)));
    ForEachColumn([&](int c, std::vector<int>* rows) {
      std::sort(rows->begin(), rows->end());
      inner.insert(inner.end(), rows->begin(), rows->end());
      outer[c + 1] = static_cast<int>(inner.size());
    });
    pattern.resize(m, m);
    pattern.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
    std::copy(outer.begin(), outer.end(), pattern.outerIndexPtr());
    std::copy(inner.begin(), inner.end(), pattern.innerIndexPtr());
    std::fill(pattern.valuePtr(), pattern.valuePtr() + inner.size(), 0.0);
    for (BlockData& b : blocks) {
      b.hpos.clear();
      b.row_offset.clear();
      if (b.diagonal) {
        for (int a = 0; a < b.dim; ++a) {
          b.row_offset.push_back(b.hpos.size());
          const auto& row = b.rows[a];
          for (size_t p = 0; p < row.size(); ++p) {
            for (size_t q = 0; q <= p; ++q) {
              b.hpos.push_back(PatternPosition(pattern, row[p].first, row[q].first));
            }
          }
        }
      } else {
        const size_t nv = b.vars.size();
        b.hpos.reserve(nv * (nv + 1) / 2);
        for (size_t k = 0; k < nv; ++k) {
          for (size_t i = 0; i <= k; ++i) {
            b.hpos.push_back(PatternPosition(pattern, b.vars[k], b.vars[i]));
          }
        }
      }
    }
    pattern_built = true;
  }

  template <class Sink>
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Sink* sink, int threads);
  // H_ik += Σ_j tr(S_j F_ij S_j F_kj) (lower triangle) with S_j = *S[j] (dense blocks) or
  // diag(*s[j]) (diagonal blocks). Threads: the rows of H are dealt out (row r to slice
  // r mod T); each slice adds all blocks' contributions to its rows, in block order.
  template <class Sink>
  // `fast_routes`: the pair and dot routes may be taken (the primal-dual Schur complement).
  // The barrier's own Hessian keeps the gathers, whose contraction is the one Adjoint() uses:
  // the barrier method's dual certificate Z = (S − S L(d) S)/t is dual feasible to the extent
  // that H d and A*(S L(d) S) agree, and late on the path d is large enough for a different
  // rounding of H to show there (SDPLIB control2: ‖A*(Z) − c‖ 0.25 instead of 1e-9).
  void Assemble(const std::vector<const Eigen::MatrixXd*>& S,
                const std::vector<const Eigen::VectorXd*>& s, Sink* sink, int threads,
                bool fast_routes) const;
  // The scalings of ScaledHessian(): pointers to G_j (dense) and diag(G_j) (diagonal blocks).
  bool Scalings(const std::vector<Eigen::MatrixXd>& G, std::vector<const Eigen::MatrixXd*>* S,
                std::vector<const Eigen::VectorXd*>* s);
  std::vector<Eigen::VectorXd> scaling_diagonals;  // workspace of Scalings()
};

SdpLmiBarrier::SdpLmiBarrier(const SdpProblem& problem) : impl_(std::make_unique<Impl>()) {
  impl_->problem = &problem;
  impl_->blocks.resize(problem.blocks.size());
  for (size_t j = 0; j < problem.blocks.size(); ++j) {
    const SdpBlock& in = problem.blocks[j];
    BlockData& b = impl_->blocks[j];
    b.dim = in.dim;
    b.diagonal = in.diagonal;
    b.vars = in.vars;
    const int n = in.dim;
    if (b.diagonal) {
      b.minus_f0_diag = -Eigen::VectorXd(Eigen::MatrixXd(in.F0).diagonal());
      b.rows.assign(static_cast<size_t>(n), {});
      for (size_t k = 0; k < in.vars.size(); ++k) {
        for (int col = 0; col < in.F[k].outerSize(); ++col) {
          for (Eigen::SparseMatrix<double>::InnerIterator it(in.F[k], col); it; ++it) {
            if (it.row() == it.col() && it.value() != 0.0) {
              b.rows[it.row()].emplace_back(in.vars[k], it.value());
            }
          }
        }
      }
      b.d.resize(n);
      b.s_diag.resize(n);
      b.S.setZero(n, n);
    } else {
      b.minus_f0 = -Eigen::MatrixXd(in.F0);
      b.F.resize(n, n);
      b.S.resize(n, n);
      b.llt = Eigen::LLT<Eigen::MatrixXd>(n);
    }
    b.start.push_back(0);
    b.use_cover.resize(in.vars.size());
    b.cover_rows.resize(in.vars.size());
    b.cover_u.resize(in.vars.size());
    b.sparse_f.resize(in.vars.size());
    for (size_t k = 0; k < in.vars.size(); ++k) {
      std::vector<int> rr, cc;
      std::vector<double> vv;
      for (int col = 0; col < in.F[k].outerSize(); ++col) {
        for (Eigen::SparseMatrix<double>::InnerIterator it(in.F[k], col); it; ++it) {
          if (it.row() < it.col() || it.value() == 0.0) continue;
          rr.push_back(static_cast<int>(it.row()));
          cc.push_back(static_cast<int>(it.col()));
          vv.push_back(it.value());
          b.idx.push_back(static_cast<int>(it.row() + it.col() * n));
          b.value.push_back(it.value());
          b.weight.push_back(it.row() == it.col() ? it.value() : 2.0 * it.value());
        }
      }
      b.start.push_back(static_cast<int>(b.idx.size()));
      if (!b.diagonal) {
        BuildCover(n, rr, cc, vv, &b.cover_rows[k], &b.cover_u[k]);
        b.use_cover[k] = 4 * static_cast<int>(b.cover_rows[k].size()) <= n;
        if (!b.use_cover[k]) b.sparse_f[k] = in.F[k];
      }
    }
    if (!b.diagonal && !b.vars.empty()) {
      ChoosePairRoute(&b);
      if (!b.pair_route) ChooseDotRoute(&b);
    }
  }
}

SdpLmiBarrier::~SdpLmiBarrier() = default;

int SdpLmiBarrier::num_vars() const { return impl_->problem->num_vars(); }
int SdpLmiBarrier::num_blocks() const { return static_cast<int>(impl_->blocks.size()); }
int SdpLmiBarrier::block_dim(int j) const { return impl_->blocks[j].dim; }

Eigen::MatrixXd SdpLmiBarrier::BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const BlockData& b = impl_->blocks[j];
  if (b.diagonal) {
    Eigen::VectorXd d = b.minus_f0_diag;
    for (int a = 0; a < b.dim; ++a) {
      for (const auto& [var, v] : b.rows[a]) d(a) += x(var) * v;
    }
    return d.asDiagonal();
  }
  Eigen::MatrixXd F = b.minus_f0;
  for (size_t k = 0; k < b.vars.size(); ++k) {
    const double xk = x(b.vars[k]);
    for (int t = b.start[k]; t < b.start[k + 1]; ++t) {
      const int r = b.idx[t] % b.dim, c = b.idx[t] / b.dim;
      F(r, c) += xk * b.value[t];
      if (r != c) F(c, r) += xk * b.value[t];
    }
  }
  return F;
}

bool SdpLmiBarrier::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                             double* value, Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) {
  const int m = num_vars();
  if (!hessian) return impl_->Evaluate<DenseSink>(x, shift, value, gradient, nullptr, threads_);
  if (hessian->rows() != m || hessian->cols() != m) hessian->resize(m, m);
  DenseSink sink{hessian->data(), hessian->rows()};
  return impl_->Evaluate(x, shift, value, gradient, &sink, threads_);
}

bool SdpLmiBarrier::Impl::Scalings(const std::vector<Eigen::MatrixXd>& G,
                                   std::vector<const Eigen::MatrixXd*>* S,
                                   std::vector<const Eigen::VectorXd*>* s) {
  if (G.size() != blocks.size()) return false;
  S->assign(blocks.size(), nullptr);
  s->assign(blocks.size(), nullptr);
  scaling_diagonals.resize(blocks.size());
  for (size_t j = 0; j < blocks.size(); ++j) {
    const BlockData& b = blocks[j];
    if (G[j].rows() != b.dim || G[j].cols() != b.dim || !G[j].allFinite()) return false;
    if (b.diagonal) {
      scaling_diagonals[j] = G[j].diagonal();
      (*s)[j] = &scaling_diagonals[j];
    } else {
      (*S)[j] = &G[j];
    }
  }
  return true;
}

bool SdpLmiBarrier::ScaledHessian(const std::vector<Eigen::MatrixXd>& G, Eigen::MatrixXd* M) {
  std::vector<const Eigen::MatrixXd*> S;
  std::vector<const Eigen::VectorXd*> s;
  if (!impl_->Scalings(G, &S, &s)) return false;
  const int m = num_vars();
  M->resize(m, m);
  DenseSink sink{M->data(), M->rows()};
  sink.Clear(m);
  impl_->Assemble(S, s, &sink, threads_, /*fast_routes=*/true);
  M->triangularView<Eigen::StrictlyUpper>() = M->transpose();
  return true;
}

bool SdpLmiBarrier::ScaledHessianSparse(const std::vector<Eigen::MatrixXd>& G,
                                        Eigen::SparseMatrix<double>* M) {
  std::vector<const Eigen::MatrixXd*> S;
  std::vector<const Eigen::VectorXd*> s;
  if (!impl_->Scalings(G, &S, &s)) return false;
  HessianPattern();
  assert(M->isCompressed() && M->rows() == num_vars() &&
         M->nonZeros() == impl_->pattern.nonZeros());
  SparseSink sink{M->valuePtr(), M->nonZeros()};
  sink.Clear(num_vars());
  impl_->Assemble(S, s, &sink, threads_, /*fast_routes=*/true);
  return true;
}

int64_t SdpLmiBarrier::HessianNonzeros() {
  if (impl_->hessian_nonzeros == -2) {
    int64_t count = 0;
    impl_->ForEachColumn(
        [&count](int, std::vector<int>* rows) { count += static_cast<int64_t>(rows->size()); });
    impl_->hessian_nonzeros = count;
  }
  return impl_->hessian_nonzeros;
}

const Eigen::SparseMatrix<double>* SdpLmiBarrier::HessianPattern() {
  if (!impl_->pattern_built) {
    HessianNonzeros();
    impl_->BuildPattern();
  }
  return &impl_->pattern;
}

bool SdpLmiBarrier::EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                   double* value, Eigen::VectorXd* gradient,
                                   Eigen::SparseMatrix<double>* hessian) {
  if (!hessian) return impl_->Evaluate<SparseSink>(x, shift, value, gradient, nullptr, threads_);
  HessianPattern();
  assert(hessian->isCompressed() && hessian->rows() == num_vars() &&
         hessian->nonZeros() == impl_->pattern.nonZeros());
  SparseSink sink{hessian->valuePtr(), hessian->nonZeros()};
  return impl_->Evaluate(x, shift, value, gradient, &sink, threads_);
}

template <class Sink>
bool SdpLmiBarrier::Impl::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                   double* value, Eigen::VectorXd* gradient, Sink* sink,
                                   int threads) {
  const int m = problem->num_vars();
  assert(x.size() == m);
  const bool need_inverse = gradient != nullptr || sink != nullptr;
  const int nb = static_cast<int>(blocks.size());
  // Per block, in parallel (each block writes only its own workspace): F, log det, S = F⁻¹ and
  // the block's gradient terms. Sums over blocks follow in block order.
  internal::RunTasks(threads, nb, [&](int j) {
    BlockData& b = blocks[j];
    const int n = b.dim;
    const int nv = static_cast<int>(b.vars.size());
    b.inside = false;
    b.logdet = 0.0;
    if (b.diagonal) {
      b.d = b.minus_f0_diag.array() + shift;
      for (int a = 0; a < n; ++a) {
        for (const auto& [var, v] : b.rows[a]) b.d(a) += x(var) * v;
      }
      double logdet = 0.0;
      for (int a = 0; a < n; ++a) {
        if (!(b.d(a) > 0.0)) return;
        logdet += std::log(b.d(a));
      }
      b.logdet = logdet;
      b.inside = true;
      b.s_diag = b.d.cwiseInverse();
      b.S.diagonal() = b.s_diag;
      return;
    }
    // Dense block: F = −F0 + Σ x_k F_k + shift·I (lower triangle suffices for the Cholesky).
    b.F = b.minus_f0;
    double* f = b.F.data();
    for (int k = 0; k < nv; ++k) {
      const double xk = x(b.vars[k]);
      if (xk == 0.0) continue;
      for (int t = b.start[k]; t < b.start[k + 1]; ++t) f[b.idx[t]] += xk * b.value[t];
    }
    b.F.diagonal().array() += shift;
    b.llt.compute(b.F);
    if (b.llt.info() != Eigen::Success) return;
    const auto& L = b.llt.matrixLLT();
    double logdet = 0.0;
    for (int a = 0; a < n; ++a) {
      const double lii = L(a, a);
      if (!(lii > 0.0) || !std::isfinite(lii)) return;
      logdet += std::log(lii);
    }
    b.logdet = 2.0 * logdet;
    b.inside = true;
    if (!need_inverse) return;
    b.S.setIdentity();
    b.llt.solveInPlace(b.S);
    if (gradient) {
      const double* s = b.S.data();
      b.grad.resize(nv);
      for (int k = 0; k < nv; ++k) {
        double acc = 0.0;
        for (int t = b.start[k]; t < b.start[k + 1]; ++t) acc += b.weight[t] * s[b.idx[t]];
        b.grad(k) = acc;
      }
    }
  });
  double phi = 0.0;
  for (const BlockData& b : blocks) {
    if (!b.inside) return false;
    phi -= b.logdet;
  }
  if (gradient) {
    gradient->setZero(m);
    for (const BlockData& b : blocks) {
      if (b.diagonal) {
        for (int a = 0; a < b.dim; ++a) {
          for (const auto& [var, v] : b.rows[a]) (*gradient)(var) -= v * b.s_diag(a);
        }
      } else {
        for (size_t k = 0; k < b.vars.size(); ++k) (*gradient)(b.vars[k]) -= b.grad(k);
      }
    }
  }
  if (sink) {
    sink->Clear(m);
    std::vector<const Eigen::MatrixXd*> S(blocks.size(), nullptr);
    std::vector<const Eigen::VectorXd*> sd(blocks.size(), nullptr);
    for (size_t j = 0; j < blocks.size(); ++j) {
      if (blocks[j].diagonal) {
        sd[j] = &blocks[j].s_diag;
      } else {
        S[j] = &blocks[j].S;
      }
    }
    Assemble(S, sd, sink, threads, /*fast_routes=*/false);
  }
  *value = phi;
  return std::isfinite(phi);
}

template <class Sink>
void SdpLmiBarrier::Impl::Assemble(const std::vector<const Eigen::MatrixXd*>& Sj,
                                   const std::vector<const Eigen::VectorXd*>& sj, Sink* sink,
                                   int threads, bool fast_routes) const {
  const int slices = std::max(1, threads);
  // The pair route's GEMMs, before the slices (the same bits for any thread count).
  for (size_t j = 0; j < blocks.size(); ++j) {
    const BlockData& b = blocks[j];
    if (b.diagonal || !b.pair_route || !fast_routes) continue;
    b.SU.noalias() = *Sj[j] * b.U;
    b.SUt = b.SU.transpose();
    b.W.noalias() = b.U.transpose() * b.SU;
  }
  internal::RunTasks(slices, slices, [&](int slice) {
    const auto mine = [slice, slices](int row) { return row % slices == slice; };
    AssemblyWork w;
    for (size_t j = 0; j < blocks.size(); ++j) {
      const BlockData& b = blocks[j];
      const int n = b.dim;
      const int nv = static_cast<int>(b.vars.size());
      if (b.diagonal) {
        const Eigen::VectorXd& s_diag = *sj[j];
        for (int a = 0; a < n; ++a) {
          const double s2 = s_diag(a) * s_diag(a);
          const auto& row = b.rows[a];
          const int len = static_cast<int>(row.size());
          for (int p = 0; p < len; ++p) {
            if (!mine(row[p].first)) continue;
            const double vp = row[p].second * s2;
            for (int q = 0; q <= p; ++q) sink->AddDiagonal(b, a, p, q, vp * row[q].second);
          }
        }
        continue;
      }
      const Eigen::MatrixXd& S = *Sj[j];
      if (b.pair_route && fast_routes) {
        const int* __restrict cols = b.var_cols.data();
        const int* __restrict crow = b.col_row.data();
        const Eigen::Index C = b.W.rows();
        for (int k = 0; k < nv; ++k) {
          if (!mine(b.vars[k])) continue;
          for (int i = 0; i <= k; ++i) {
            double acc = 0.0;
            for (int q = cols[k]; q < cols[k + 1]; ++q) {
              const int rq = crow[q];
              const double* __restrict w_q = b.W.data() + q * C;        // W(·, q)
              const double* __restrict su_q = b.SU.data() + q * n;      // SU(·, q)
              const double* __restrict sut_rq = b.SUt.data() + rq * C;  // SU(r_q, ·)
              const double* __restrict s_rq = S.data() + rq * n;        // S(·, r_q)
              for (int p = cols[i]; p < cols[i + 1]; ++p) {
                const int rp = crow[p];
                acc += s_rq[rp] * w_q[p] + sut_rq[p] * su_q[rp];
              }
            }
            sink->Add(b, k, i, 2.0 * acc);
          }
        }
        continue;
      }
      const bool dot = fast_routes && b.any_dot;
      w.G.resize(n, n);
      const double* g = w.G.data();
      for (int k = 0; k < nv; ++k) {
        if (!mine(b.vars[k])) continue;
        // G = S F_k S.
        if (b.use_cover[k]) {
          const std::vector<int>& rows = b.cover_rows[k];
          const int r = static_cast<int>(rows.size());
          w.P.resize(n, r);
          for (int c = 0; c < r; ++c) w.P.col(c) = S.col(rows[c]);
          w.Q.noalias() = S * b.cover_u[k];
          w.G.noalias() = w.P * w.Q.transpose();
          if (dot) {
            // The dot route reads whole columns: G = P Qᵀ + (P Qᵀ)ᵀ, both triangles.
            for (int c = 0; c < n; ++c) {
              for (int a = c; a < n; ++a) {
                const double v = w.G(a, c) + w.G(c, a);
                w.G(a, c) = v;
                w.G(c, a) = v;
              }
            }
          } else {
            // Only the lower triangle of G is read below: G_lower += (P Qᵀ)ᵀ_lower.
            for (int c = 0; c < n; ++c) {
              for (int a = c; a < n; ++a) w.G(a, c) += w.G(c, a);
            }
          }
        } else {
          w.M.noalias() = b.sparse_f[k] * S;  // F_k S
          w.G.noalias() = S * w.M;
        }
        // H(vars[k], vars[i]) += Σ_{(a,b)∈F_i} weight·G[a,b] for i ≤ k (lower triangle).
        const int* __restrict start = b.start.data();
        const int* __restrict idx = b.idx.data();
        const double* __restrict weight = b.weight.data();
        for (int i = 0; i <= k; ++i) {
          if (dot && b.dot_first[i] >= 0) {
            double acc = 0.0;
            const int end = b.dot_first[i] + static_cast<int>(b.cover_rows[i].size());
            for (int p = b.dot_first[i]; p < end; ++p) {
              acc += Eigen::Map<const Eigen::VectorXd>(b.dot_u.data() + p * n, n)
                         .dot(Eigen::Map<const Eigen::VectorXd>(g + b.dot_row[p] * n, n));
            }
            sink->Add(b, k, i, 2.0 * acc);
            continue;
          }
          double acc0 = 0.0, acc1 = 0.0;
          int t = start[i];
          const int end = start[i + 1];
          for (; t + 1 < end; t += 2) {
            acc0 += weight[t] * g[idx[t]];
            acc1 += weight[t + 1] * g[idx[t + 1]];
          }
          if (t < end) acc0 += weight[t] * g[idx[t]];
          sink->Add(b, k, i, acc0 + acc1);
        }
      }
    }
  });
}

const Eigen::MatrixXd& SdpLmiBarrier::inverse(int j) const { return impl_->blocks[j].S; }

std::string SdpLmiBarrier::DescribeAssembly() const {
  std::string out;
  for (const BlockData& b : impl_->blocks) {
    if (!out.empty()) out += "; ";
    out += std::to_string(b.dim) + ": ";
    if (b.diagonal) {
      out += "diagonal";
    } else if (b.pair_route) {
      out += "pair (" + std::to_string(b.U.cols()) + " cover columns)";
    } else {
      int dot = 0;
      for (int first : b.dot_first) dot += first >= 0 ? 1 : 0;
      out += "products";
      if (dot > 0) {
        out += ", dot for " + std::to_string(dot) + " of " + std::to_string(b.vars.size()) +
               " variables";
      }
    }
  }
  return out;
}

void SdpLmiBarrier::Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const {
  out->setZero(num_vars());
  for (size_t j = 0; j < impl_->blocks.size(); ++j) {
    const BlockData& b = impl_->blocks[j];
    if (b.diagonal) {
      for (int a = 0; a < b.dim; ++a) {
        for (const auto& [var, v] : b.rows[a]) (*out)(var) += v * W[j](a, a);
      }
      continue;
    }
    // W symmetric: tr(F_k W) = Σ weight·W[lower entries]; symmetrise for robustness.
    const Eigen::MatrixXd w = 0.5 * (W[j] + W[j].transpose());
    for (size_t k = 0; k < b.vars.size(); ++k) {
      double acc = 0.0;
      for (int t = b.start[k]; t < b.start[k + 1]; ++t) acc += b.weight[t] * w.data()[b.idx[t]];
      (*out)(b.vars[k]) += acc;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// ShiftedLmiBarrier

ShiftedLmiBarrier::ShiftedLmiBarrier(LmiBarrier* base, Eigen::VectorXd center, double box_radius)
    : base_(base), center_(std::move(center)), radius_(box_radius) {
  assert(base != nullptr);
  assert(radius_ <= 0.0 || center_.size() == base->num_vars());
  squares_.resize(static_cast<size_t>(base->num_blocks()));
}

int ShiftedLmiBarrier::barrier_parameter() const {
  return base_->barrier_parameter() + (radius_ > 0.0 ? 2 * base_->num_vars() : 0);
}

Eigen::MatrixXd ShiftedLmiBarrier::BlockValue(int j,
                                              const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const int m = base_->num_vars();
  Eigen::MatrixXd value = base_->BlockValue(j, x.head(m));
  value.diagonal().array() += x(m);
  return value;
}

namespace {

// −Σ_i log(R² − (x_i − x0_i)²), or false outside the box (R ≤ 0: no box).
bool BoxValue(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& center,
              double radius, int m, double* value) {
  *value = 0.0;
  if (radius <= 0.0) return true;
  for (int i = 0; i < m; ++i) {
    const double dx = x(i) - center(i);
    const double slack = radius * radius - dx * dx;
    if (!(slack > 0.0)) return false;
    *value -= std::log(slack);
  }
  return true;
}

// Second derivative of −log(R² − dx²): 2/(R² − dx²) + 4dx²/(R² − dx²)².
double BoxCurvature(double dx, double radius) {
  const double slack = radius * radius - dx * dx;
  return 2.0 / slack + 4.0 * dx * dx / (slack * slack);
}

}  // namespace

void ShiftedLmiBarrier::FinishShifted(const Eigen::Ref<const Eigen::VectorXd>& x, bool need_hessian,
                                      Eigen::VectorXd* gradient) {
  const int m = base_->num_vars();
  if (gradient) {
    gradient->resize(m + 1);
    gradient->head(m) = g_;
    double trace = 0.0;
    for (int j = 0; j < base_->num_blocks(); ++j) trace += base_->inverse(j).trace();
    (*gradient)(m) = -trace;
    if (radius_ > 0.0) {
      // d/dx −log(R² − dx²) = 2dx/(R² − dx²).
      for (int i = 0; i < m; ++i) {
        const double dx = x(i) - center_(i);
        (*gradient)(i) += 2.0 * dx / (radius_ * radius_ - dx * dx);
      }
    }
  }
  if (need_hessian) {
    hss_ = 0.0;
    for (int j = 0; j < base_->num_blocks(); ++j) {
      const Eigen::MatrixXd& S = base_->inverse(j);
      squares_[j].noalias() = S * S;
      hss_ += S.squaredNorm();
    }
    base_->Adjoint(squares_, &column_);  // H(s, x_i) = tr(S² L_i)
  }
}

bool ShiftedLmiBarrier::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                 double* value, Eigen::VectorXd* gradient,
                                 Eigen::MatrixXd* hessian) {
  const int m = base_->num_vars();
  assert(x.size() == m + 1);
  double box_value = 0.0;
  if (!BoxValue(x, center_, radius_, m, &box_value)) return false;
  if (!base_->Evaluate(x.head(m), x(m) + shift, value, gradient ? &g_ : nullptr,
                       hessian ? &h_ : nullptr)) {
    return false;
  }
  *value += box_value;
  FinishShifted(x, hessian != nullptr, gradient);
  if (hessian) {
    hessian->resize(m + 1, m + 1);
    hessian->topLeftCorner(m, m).template triangularView<Eigen::Lower>() = h_;
    hessian->row(m).head(m) = column_.transpose();
    (*hessian)(m, m) = hss_;
    if (radius_ > 0.0) {
      for (int i = 0; i < m; ++i) (*hessian)(i, i) += BoxCurvature(x(i) - center_(i), radius_);
    }
  }
  return true;
}

int64_t ShiftedLmiBarrier::HessianNonzeros() {
  const int64_t base = base_->HessianNonzeros();
  return base < 0 ? -1 : base + base_->num_vars() + 1;
}

const Eigen::SparseMatrix<double>* ShiftedLmiBarrier::HessianPattern() {
  if (pattern_.rows() > 0) return &pattern_;
  const Eigen::SparseMatrix<double>* base = base_->HessianPattern();
  if (base == nullptr) return nullptr;
  // Column i < m: the base column, then row m; column m: the diagonal only. The entry at
  // position p of base column i moves to p + i.
  const int m = base_->num_vars();
  base_h_ = *base;
  pattern_.resize(m + 1, m + 1);
  pattern_.resizeNonZeros(base->nonZeros() + m + 1);
  int* outer = pattern_.outerIndexPtr();
  int* inner = pattern_.innerIndexPtr();
  const int* base_outer = base->outerIndexPtr();
  const int* base_inner = base->innerIndexPtr();
  for (int c = 0; c <= m; ++c) outer[c] = base_outer[std::min(c, m)] + c;
  outer[m + 1] = outer[m] + 1;
  for (int c = 0; c < m; ++c) {
    std::copy(base_inner + base_outer[c], base_inner + base_outer[c + 1], inner + outer[c]);
    inner[outer[c + 1] - 1] = m;
  }
  inner[outer[m]] = m;
  std::fill(pattern_.valuePtr(), pattern_.valuePtr() + pattern_.nonZeros(), 0.0);
  return &pattern_;
}

bool ShiftedLmiBarrier::EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                                       double* value, Eigen::VectorXd* gradient,
                                       Eigen::SparseMatrix<double>* hessian) {
  const int m = base_->num_vars();
  assert(x.size() == m + 1);
  double box_value = 0.0;
  if (!BoxValue(x, center_, radius_, m, &box_value)) return false;
  if (hessian) HessianPattern();
  assert(hessian == nullptr || (hessian->isCompressed() && hessian->rows() == m + 1 &&
                                hessian->nonZeros() == pattern_.nonZeros()));
  if (!base_->EvaluateSparse(x.head(m), x(m) + shift, value, gradient ? &g_ : nullptr,
                             hessian ? &base_h_ : nullptr)) {
    return false;
  }
  *value += box_value;
  FinishShifted(x, hessian != nullptr, gradient);
  if (hessian) {
    const int* outer = hessian->outerIndexPtr();
    const int* base_outer = base_h_.outerIndexPtr();
    double* values = hessian->valuePtr();
    const double* base_values = base_h_.valuePtr();
    for (int c = 0; c < m; ++c) {
      std::copy(base_values + base_outer[c], base_values + base_outer[c + 1], values + outer[c]);
      values[outer[c + 1] - 1] = column_(c);
      // The diagonal comes first in its column.
      if (radius_ > 0.0) values[outer[c]] += BoxCurvature(x(c) - center_(c), radius_);
    }
    values[outer[m]] = hss_;
  }
  return true;
}

void ShiftedLmiBarrier::Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const {
  const int m = base_->num_vars();
  Eigen::VectorXd head;
  base_->Adjoint(W, &head);
  out->resize(m + 1);
  out->head(m) = head;
  double trace = 0.0;
  for (const Eigen::MatrixXd& w : W) trace += w.trace();
  (*out)(m) = trace;
}

}  // namespace gyrosyn::solvers
