// Structured LMIs over matrix variables, and a fast log-det barrier for them (docs/solvers.md).
//
// A structured LMI problem has matrix decision variables V_v (general r×c, or symmetric k×k)
// and blocks of the form
//
//   F_j(V) = C_j + Σ_t He(P_t U_t R_tᵀ) ⪰ 0,   U_t = Σ_{(v, c) ∈ t} c · V_v,   He(M) = M + Mᵀ,
//
// with small dense "tall" matrices P_t (dim×rows) and R_t (dim×cols). A term may combine
// several variables of the same shape (e.g. X(θ) = X0 + θ XP): the barrier's Newton kernel of a
// term pair is then computed once and scattered with the coefficient products.
//
// Flat variable vector x (the SdpProblem variable order of ToSdp()): variables in the order they
// were added; a general r×c variable contributes vec(V) (column-major, V_ij at i + r·j); a
// symmetric k×k variable contributes its upper triangle column by column (V_ij, i ≤ j, at
// j(j+1)/2 + i) and the off-diagonal unknown V_ij multiplies the basis matrix E_ij + E_ji.
//
// The barrier φ(x) = −Σ_j log det F_j(x) has (with S = F⁻¹ per block)
//   ∇_V φ = −2 Σ_t c_v P_tᵀ S R_t                                  (then symmetrised),
//   ∇²φ[dV, dW] = tr(S dF S dG) = 2 Σ_{t,u} [tr(M1 dV M2 dW) + tr(N1 dV N2 dWᵀ)],
//   M1 = R_uᵀ S P_t, M2 = R_tᵀ S P_u, N1 = P_uᵀ S P_t, N2 = R_tᵀ S R_u,
// and tr(M1 E_ij M2 E_kl) = M1[l,i]·M2[j,k]: each Hessian entry is a product of two entries of
// small per-block matrices (no dim×dim products per variable).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_problem.h"

namespace gyrosyn::solvers {

/// A matrix decision variable.
struct MatrixVariable {
  std::string name;
  int rows = 0, cols = 0;
  bool symmetric = false;  ///< rows == cols; parameterised by its upper triangle
  int offset = 0;          ///< index of its first unknown in the flat x
  /// Number of scalar unknowns: rows·cols, or k(k+1)/2 when symmetric.
  int size() const { return symmetric ? rows * (rows + 1) / 2 : rows * cols; }
};

/// One term He(P U Rᵀ), U = Σ coefficient · V_variable (all variables of the same shape).
struct StructuredTerm {
  std::vector<std::pair<int, double>> vars;  ///< (variable index, coefficient)
  Eigen::MatrixXd P;                         ///< (dim×rows)
  Eigen::MatrixXd R;                         ///< (dim×cols)
  /// β when P = β R (e.g. the rate term ½θ̇ E0 XP E0ᵀ), else NaN; set by AddTerm, used for a
  /// cheaper Newton kernel.
  double p_over_r = 0.0;
  /// When R is a selection of identity columns (R = [e_r0, e_r1, …]): those rows; else empty.
  std::vector<int> r_rows;
};

/// F(V) = constant + Σ_t He(P_t U_t R_tᵀ) ⪰ 0. (In SDPA terms F_0 = −constant.)
struct StructuredBlock {
  Eigen::MatrixXd constant;  ///< (dim×dim), symmetric
  std::vector<StructuredTerm> terms;
  int dim() const { return static_cast<int>(constant.rows()); }
};

/// minimise Σ_v ⟨W_v, V_v⟩ subject to F_j(V) ⪰ 0 for all blocks.
class StructuredLmiProblem {
 public:
  /// Adds a variable and returns its index (its unknowns follow those added before).
  int AddVariable(const std::string& name, int rows, int cols, bool symmetric);
  /// Adds a block with the given symmetric constant term and returns its index.
  int AddBlock(const Eigen::MatrixXd& constant);
  /// Adds He(P (Σ c_v V_v) Rᵀ) to block `block`. Sizes are checked (programming errors:
  /// std::invalid_argument naming the block and the expected size).
  void AddTerm(int block, const Eigen::MatrixXd& P, const Eigen::MatrixXd& R,
               const std::vector<std::pair<int, double>>& vars);
  /// Adds ⟨W, V_var⟩ = Σ W_ij (V_var)_ij to the objective.
  void AddObjective(int var, const Eigen::MatrixXd& W);

  int num_vars() const { return num_unknowns_; }
  const std::vector<MatrixVariable>& variables() const { return variables_; }
  const std::vector<StructuredBlock>& blocks() const { return blocks_; }
  const Eigen::VectorXd& c() const { return c_; }

  /// V_var read from the flat x (symmetric variables are returned full).
  Eigen::MatrixXd Value(int var, const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Writes V (symmetric variables: its upper triangle is used) into the flat x.
  void SetValue(int var, const Eigen::MatrixXd& value, Eigen::VectorXd* x) const;
  /// Block j at x, dense.
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// The same problem in SDPA form (min cᵀx, Σ x_i F_i − F_0 ⪰ 0) with the flat variable order.
  SdpProblem ToSdp(const std::string& name = "") const;

  /// Checks what AddTerm cannot: at least one variable and one block, finite c, constants, P
  /// and R. Returns false and sets *error (naming the block or variable) otherwise.
  bool IsValid(std::string* error) const;

 private:
  std::vector<MatrixVariable> variables_;
  std::vector<StructuredBlock> blocks_;
  Eigen::VectorXd c_;
  int num_unknowns_ = 0;
};

/// The log-det barrier of a StructuredLmiProblem, as an LmiBarrier for SolveBarrier (both the
/// `newton` and the `ipopt` centring) and SolvePrimalDual. Same value, gradient and Hessian as
/// SdpLmiBarrier on problem.ToSdp(), assembled from the per-block products of the file comment:
/// O(m²) per block (m = flat unknowns), no dim×dim product per unknown. Keeps a copy of the
/// problem and the workspace of the last evaluation (not thread-safe, like every LmiBarrier).
///
/// Threads (set_threads): the per-block factorisations and products run in parallel over
/// blocks; the Hessian is accumulated in parallel over its columns, each column by one thread
/// and in block order, so that the result does not depend on the thread count (bit for bit).
class StructuredLmiBarrier final : public LmiBarrier {
 public:
  explicit StructuredLmiBarrier(StructuredLmiProblem problem);

  const StructuredLmiProblem& problem() const { return problem_; }

  int num_vars() const override { return problem_.num_vars(); }
  int num_blocks() const override { return static_cast<int>(problem_.blocks().size()); }
  int block_dim(int j) const override { return problem_.blocks()[j].dim(); }
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) override;
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override;
  void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const override;

  /// The Newton (Schur-complement) matrix of a primal-dual method with per-block scaling S_j:
  /// H_ik = Σ_j tr(S_j L_ij S_j L_kj) for symmetric S_j (dim_j × dim_j), full symmetric m × m,
  /// assembled like the barrier Hessian (which is the case S_j = F_j(x)⁻¹). False if the sizes
  /// do not match or some S_j is not finite.
  bool ScaledHessian(const std::vector<Eigen::MatrixXd>& S, Eigen::MatrixXd* hessian) override;

 private:
  struct Products {  // per block: S·P_t and S·R_t for every term
    std::vector<Eigen::MatrixXd> SP, SR;
  };
  // S·R_t and S·P_t for every term of the block.
  void ScaledProducts(const StructuredBlock& block, const Eigen::MatrixXd& S,
                      Products* products) const;
  // The Hessian from products_ (every block): H = A + Aᵀ, A accumulated column-parallel.
  void AssembleHessian(Eigen::MatrixXd* hessian);
  // Per variable v, bounds b: slice τ of `slices` owns v's local columns [b[τ], b[τ + 1]),
  // cut so that the slices have equal work (cached for the last slice count).
  const std::vector<std::vector<int>>& SliceBounds(int slices);

  StructuredLmiProblem problem_;
  std::vector<Eigen::LLT<Eigen::MatrixXd>> factors_;  // Cholesky of F_j + sI, last Evaluate
  mutable std::vector<Eigen::MatrixXd> inverses_;     // S_j, formed on demand
  mutable std::vector<char> inverse_ready_;
  std::vector<Products> products_;              // per block, of the last Evaluate/ScaledHessian
  Eigen::MatrixXd accumulator_;                 // Hessian workspace (m × m)
  int bounds_slices_ = 0;                       // the slice count slice_bounds_ is for
  std::vector<std::vector<int>> slice_bounds_;  // per variable (SliceBounds)
};

}  // namespace gyrosyn::solvers
