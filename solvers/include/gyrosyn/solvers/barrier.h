// Log-det barrier method for linear matrix inequalities (issue 3; backends "ipopt", "newton").
//
// An LmiBarrier describes affine matrix functions F_j(x) = F_j(0) + Σ_i x_i L_ij over x ∈ R^m
// (for an SdpProblem: L_ij = F_ij and F_j(0) = −F_0j, the SDPA convention) and the barrier
//
//   φ(x) = −Σ_j log det (F_j(x) + s·I),    domain F_j(x) + s·I ≻ 0 for every block j,
//
// where the scalar shift s is 0 except in phase I. Its barrier parameter is ν = Σ_j dim_j.
// The barrier method minimises t·cᵀx + φ(x) for increasing t, warm-starting every centring from
// the previous centre; at a centre, Z_j = (F_j(x))⁻¹ / t is dual feasible (tr(L_ij Z) = c_i) and
// the duality gap is cᵀx − tr(F0 Z) = ν / t. It stops when ν/t ≤ ε·max(1, |cᵀx|).
//
// Any LmiBarrier can be driven by SolveBarrier(): the generic SdpLmiBarrier below (sparse
// coefficient matrices, for SDPA files) and structured ones written for a particular LMI family
// (e.g. the controller-synthesis LMIs, docs/synthesis.md). Centring is delegated to a
// CenteringSolver: our own damped Newton ("newton") or an Ipopt solve of the centring NLP
// ("ipopt").
//
// Objects here are not thread-safe: an LmiBarrier keeps the workspace of its last evaluation.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "gyrosyn/solvers/sdp_problem.h"
#include "gyrosyn/solvers/sdp_solver.h"

namespace gyrosyn::solvers {

/// φ(x) = −Σ_j log det(F_j(x) + s·I) for affine symmetric F_j (see the file comment).
class LmiBarrier {
 public:
  virtual ~LmiBarrier() = default;

  virtual int num_vars() const = 0;
  virtual int num_blocks() const = 0;
  /// Dimension of block j (a diagonal/LP block of dimension d counts d).
  virtual int block_dim(int j) const = 0;
  /// ν = Σ_j dim_j (plus any extra barrier terms an implementation adds).
  virtual int barrier_parameter() const;

  /// F_j(x) as a dense (dim_j × dim_j) matrix, no shift.
  virtual Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;

  /// Evaluates φ at x with shift s. Returns false (outputs unspecified) if some F_j(x) + s·I is
  /// not positive definite. Otherwise sets *value, and if non-null the gradient (m)
  /// g_i = −Σ_j tr(S_j L_ij) and the Hessian (m × m) H_ik = Σ_j tr(S_j L_ij S_j L_kj), of which
  /// only the LOWER triangle is filled (the strict upper part is unspecified), where
  /// S_j = (F_j(x) + s·I)⁻¹. After a successful call, inverse(j) returns S_j.
  virtual bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                        Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) = 0;
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double* value,
                Eigen::VectorXd* gradient = nullptr, Eigen::MatrixXd* hessian = nullptr) {
    return Evaluate(x, 0.0, value, gradient, hessian);
  }

  /// S_j = (F_j(x) + s·I)⁻¹ (dim_j × dim_j, full symmetric) of the last successful Evaluate.
  virtual const Eigen::MatrixXd& inverse(int j) const = 0;

  /// Adjoint of the linear part: out_i = Σ_j tr(L_ij W_j) for symmetric W_j (dim_j × dim_j).
  /// The default implementation uses BlockValue (m+1 evaluations); override it when cheaper.
  virtual void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const;

  // Sparse Hessians (optional). H_ik = Σ_j tr(S_j L_ij S_j L_kj) vanishes unless variables i
  // and k share a block j (for a diagonal block: a diagonal entry). A barrier that knows this
  // structure reports it; the Newton centring then may factorise H by sparse Cholesky without
  // ever storing it densely. The defaults say "dense" (structure unknown).

  /// Number of entries of the structure of H's lower triangle (diagonal included), or −1 when
  /// the barrier does not know it. Cheap: O(m) memory, no structure is stored.
  virtual int64_t HessianNonzeros() { return -1; }
  /// Structure of H's lower triangle as a compressed column-major m × m matrix (row indices
  /// ascending within a column, every diagonal entry present, values zero), or nullptr when
  /// HessianNonzeros() < 0. Built once; the pointer stays valid for the barrier's lifetime.
  virtual const Eigen::SparseMatrix<double>* HessianPattern() { return nullptr; }
  /// Evaluate() writing the Hessian's lower triangle into *hessian, which must have exactly the
  /// structure of HessianPattern() (only its values are overwritten; entries outside the
  /// structure are zero by construction). Requires HessianPattern() != nullptr. The default
  /// evaluates the dense Hessian and gathers it (O(m²) memory): override it.
  virtual bool EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift,
                              double* value, Eigen::VectorXd* gradient,
                              Eigen::SparseMatrix<double>* hessian);

  // Primal-dual Newton matrices (optional). A primal-dual method with per-block scalings G_j
  // (e.g. Nesterov–Todd) solves with M_ik = Σ_j tr(G_j L_ij G_j L_kj): the barrier Hessian with
  // F_j(x)⁻¹ replaced by G_j, with the same structure.

  /// M (m × m, full symmetric) for symmetric G_j (dim_j × dim_j; for a diagonal block only the
  /// diagonal of G_j is read). False when not implemented, or G does not fit or is not finite.
  virtual bool ScaledHessian(const std::vector<Eigen::MatrixXd>& G, Eigen::MatrixXd* M) {
    (void)G;
    (void)M;
    return false;
  }
  /// The LOWER triangle of M into *M, which must have the structure of HessianPattern() (only
  /// its values are overwritten). False when not implemented (the default).
  virtual bool ScaledHessianSparse(const std::vector<Eigen::MatrixXd>& G,
                                   Eigen::SparseMatrix<double>* M) {
    (void)G;
    (void)M;
    return false;
  }

  /// Threads for the Hessian / Newton-matrix assembly (≥ 1). Implementations sum with a fixed
  /// order (every entry is accumulated by one thread, in block order), so that the result is
  /// bit-identical for any count; those that cannot parallelise ignore it.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }

 protected:
  int threads_ = 1;
};

/// The barrier of an SdpProblem, exploiting the sparsity and low rank of the F_ij: per block,
/// S = F⁻¹ by Cholesky; for every variable k of the block G_k = S F_k S is formed from a row
/// cover of F_k (F_k = Σ_r e_r u_rᵀ + u_r e_rᵀ over a few rows r, so G_k costs O(n²·#rows)) or
/// by a dense product when F_k is not low rank; then H_ik = Σ_{(a,b)∈F_i} F_i[a,b] G_k[a,b]
/// (a gather, the contraction Adjoint() uses). ScaledHessian (the primal-dual method's Schur
/// complement) may take two faster routes: 2 Σ_r u_rᵀ G_k(·, r) (contiguous dot products:
/// the "dot" route, for the F_i whose cover columns are mostly full), or for a block whose
/// covers are small enough the "pair" route: with U all its cover columns, SU = S U and
/// W = Uᵀ S U (two GEMMs), H_ik = 2 Σ_{p∈i, q∈k} [S(r_p, r_q) W(p, q) + SU(r_q, p) SU(r_p, q)].
/// The barrier's own Hessian keeps the gathers: its dual certificate needs H d and
/// A*(S L(d) S) to round alike. The routes are fixed at construction from an operation count
/// (DescribeAssembly()), so the bits do not depend on timing or threads. Diagonal (LP) blocks
/// cost Σ_rows nnz_row². Never forms Kronecker products. The problem must outlive the barrier.
class SdpLmiBarrier final : public LmiBarrier {
 public:
  explicit SdpLmiBarrier(const SdpProblem& problem);
  ~SdpLmiBarrier() override;

  int num_vars() const override;
  int num_blocks() const override;
  int block_dim(int j) const override;
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) override;
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override;
  void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const override;
  int64_t HessianNonzeros() override;
  const Eigen::SparseMatrix<double>* HessianPattern() override;
  bool EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                      Eigen::VectorXd* gradient, Eigen::SparseMatrix<double>* hessian) override;
  /// Assembled like the Hessian, with S_j = G_j (dense blocks: the row cover of every F_k;
  /// diagonal blocks: diag(G_j)²).
  bool ScaledHessian(const std::vector<Eigen::MatrixXd>& G, Eigen::MatrixXd* M) override;
  bool ScaledHessianSparse(const std::vector<Eigen::MatrixXd>& G,
                           Eigen::SparseMatrix<double>* M) override;
  /// The ScaledHessian route of each block, e.g. "24: pair (60 cover columns); 10: products,
  /// dot for 12 of 40 variables; 4: diagonal" (Evaluate: always products and gathers).
  std::string DescribeAssembly() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Phase I wrapper: variables (x, s) ∈ R^{m+1}, blocks F_j(x) + s·I of the wrapped barrier
/// (which must outlive it). Minimising s over its domain finds a strictly feasible x (s < 0) or
/// proves that none exists (optimal s > 0). With box_radius R > 0 the barrier also contains
/// −Σ_i log(R² − (x_i − x0_i)²) (2m extra LP terms, not blocks) so that phase I stays bounded
/// when F grows without bound along some direction; infeasibility is then proved within the box.
class ShiftedLmiBarrier final : public LmiBarrier {
 public:
  explicit ShiftedLmiBarrier(LmiBarrier* base, Eigen::VectorXd center = {},
                             double box_radius = 0.0);

  int num_vars() const override { return base_->num_vars() + 1; }
  int num_blocks() const override { return base_->num_blocks(); }
  int block_dim(int j) const override { return base_->block_dim(j); }
  int barrier_parameter() const override;
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) override;
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override { return base_->inverse(j); }
  void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const override;
  /// The base structure plus a full last row (the s variable, ordered last).
  int64_t HessianNonzeros() override;
  const Eigen::SparseMatrix<double>* HessianPattern() override;
  bool EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                      Eigen::VectorXd* gradient, Eigen::SparseMatrix<double>* hessian) override;

 private:
  // Gradient, Hessian column of s and box terms, shared by Evaluate and EvaluateSparse.
  void FinishShifted(const Eigen::Ref<const Eigen::VectorXd>& x, bool need_hessian,
                     Eigen::VectorXd* gradient);

  LmiBarrier* base_;
  Eigen::VectorXd center_;
  double radius_;
  std::vector<Eigen::MatrixXd> squares_;  // S_j², workspace
  Eigen::VectorXd column_;                // workspace for the (x, s) Hessian column
  Eigen::VectorXd g_;                     // workspace
  Eigen::MatrixXd h_;                     // workspace
  double hss_ = 0.0;                      // workspace: ∂²φ/∂s²
  Eigen::SparseMatrix<double> pattern_;   // HessianPattern(), once built
  Eigen::SparseMatrix<double> base_h_;    // workspace: the base barrier's sparse Hessian
};

/// Outcome of one centring: minimise f(x) = t·cᵀx + φ(x) starting from a strictly feasible x.
struct CenteringResult {
  enum class Status {
    kCentered,   ///< Newton decrement below the requested threshold
    kStopped,    ///< the early-stop predicate accepted an iterate (phase I: s < 0)
    kDiverging,  ///< f decreased without bound along feasible steps (unboundedness suspect)
    kFailed,     ///< no progress (line search failed, factorisation failed, iteration limit)
  };
  Status status = Status::kFailed;
  int iterations = 0;          ///< Newton/Ipopt iterations spent
  double decrement = 0.0;      ///< last Newton decrement λ = √(gᵀH⁻¹g) (NaN if unknown)
  std::string message;         ///< for failures
  std::string backend_status;  ///< inner solver's own status (e.g. Ipopt's)
};

/// How SolveBarrier centres: implemented by our Newton method and by Ipopt.
class CenteringSolver {
 public:
  virtual ~CenteringSolver() = default;
  virtual std::string name() const = 0;
  /// Minimises t·cᵀx + φ(x) from *x (strictly feasible, updated in place; always left strictly
  /// feasible) until the Newton decrement λ ≤ decrement_tolerance or max_iterations are spent.
  /// If `stop` is set and returns true for an accepted iterate, returns kStopped at once.
  virtual CenteringResult Center(LmiBarrier& barrier, const Eigen::VectorXd& c, double t,
                                 double decrement_tolerance, int max_iterations, Eigen::VectorXd* x,
                                 const std::function<bool(const Eigen::VectorXd&)>& stop) = 0;
  /// Optional, right after Center() returned kCentered: the Newton step d = −H⁻¹(t·c + ∇φ(x))
  /// at the returned x and v = H⁻¹c, from the factorisation Center() already holds, where H is
  /// ∇²φ at x or (a chord method, e.g. the Ipopt centring) at a point x0 with ‖x − x0‖_x0 < 1,
  /// whose Hessian is within a factor (1 − ‖x − x0‖_x0)^±2 of ∇²φ(x). SolveBarrier's predictor
  /// uses them; the default returns false and the driver then evaluates and factorises the
  /// Hessian itself.
  virtual bool LastNewtonSystem(const Eigen::VectorXd& c, Eigen::VectorXd* step,
                                Eigen::VectorXd* tangent) {
    (void)c;
    (void)step;
    (void)tangent;
    return false;
  }
};

/// Linear algebra of the Newton centring: how H d = −g is solved.
struct NewtonLinearSolver {
  enum class Kind {
    kAuto,    ///< sparse when the rule below holds, dense otherwise
    kDense,   ///< Eigen dense Cholesky (m × m storage)
    kSparse,  ///< CHOLMOD whenever the barrier reports a Hessian structure (else dense)
  };
  Kind kind = Kind::kAuto;
  /// kAuto picks sparse when the barrier reports a structure, m ≥ sparse_min_vars, the
  /// structure's lower triangle holds at most sparse_max_density·m(m+1)/2 entries, and the
  /// symbolic analysis predicts a factor with at most sparse_max_fill·m(m+1)/2 entries.
  int sparse_min_vars = 200;
  double sparse_max_density = 0.1;
  double sparse_max_fill = 0.3;
};
/// "auto" | "dense" | "sparse" → Kind; throws std::invalid_argument naming `what` otherwise.
NewtonLinearSolver::Kind ParseNewtonLinearSolver(const std::string& name, const std::string& what);

/// Damped Newton with backtracking (Armijo) line search. The Newton system is Jacobi-
/// equilibrated and factorised by Cholesky, with a small growing diagonal regularisation when it
/// is numerically singular, and two or more steps of iterative refinement: dense (Eigen) or, for
/// barriers with a sparse Hessian structure, sparse (CHOLMOD: symbolic analysis once per
/// barrier, numeric factorisation per iteration, no m × m storage). backend_status of its
/// centrings names the path taken: "linear solver: dense" or "linear solver: sparse (...)".
std::unique_ptr<CenteringSolver> MakeNewtonCentering();
std::unique_ptr<CenteringSolver> MakeNewtonCentering(const NewtonLinearSolver& linear_solver);
/// Ipopt solves the centrings, through its public interface only (any Ipopt ≥ 3.11): each
/// Ipopt solve starts from a point x0 whose Hessian H0 = ∇²φ(x0) the centring has evaluated and
/// factorised for its own decrement test, and runs with hessian_constant = yes on H0, so that
/// Ipopt factorises once per solve (MUMPS by default) and its iterations are chord-Newton steps
/// with its line search (eval_f returns false outside the cone). The centring stops Ipopt once
/// the self-concordance bound λ(x) ≤ λ̃/(1 − ‖x − x0‖_x0) on the Newton decrement, λ̃ measured
/// with H0, is below the threshold, and restarts it from a fresh Hessian when the chord steps
/// stall. `ipopt_options` are passed to Ipopt as name → value (numeric values are recognised as
/// such); Ipopt is quiet unless they say otherwise or `verbose`. backend_status is Ipopt's
/// return status of the last solve ("User_Requested_Stop" when the decrement test stopped it).
std::unique_ptr<CenteringSolver> MakeIpoptCentering(
    const std::map<std::string, std::string>& ipopt_options, bool verbose);
/// Whether Ipopt accepts these options (with the centring's own); false with the reason.
/// *linear_solver (if non-null) receives the linear solver Ipopt will use (e.g. "mumps").
bool CheckIpoptOptions(const std::map<std::string, std::string>& ipopt_options, std::string* error,
                       std::string* linear_solver = nullptr);

/// Tuning of the barrier method (SdpOptions carries tolerance, limits, warm start, callbacks).
struct BarrierSettings {
  double initial_mu = 20.0;          ///< first factor by which t grows per outer iteration
  double max_mu = 200.0;             ///< adaptive growth never exceeds this
  double min_mu = 2.0;               ///< ... nor goes below this
  double centering_decrement = 0.8;  ///< λ threshold of intermediate centrings
  double final_decrement = 0.8;      ///< λ threshold of the last centring (< 1: Z certified)
  double phase1_box = 1e5;  ///< phase I box radius, relative to 1 + ‖x0‖∞ (0 = no box)
  int max_newton_per_centering = 50;
  double infeasibility_tolerance = 1e-8;  ///< phase I: optimal s > tol·scale ⇒ infeasible
  double divergence_bound = 1e12;  ///< |cᵀx| or ‖x‖ beyond this (×scale) ⇒ diverging
  /// Central-path predictor: after each centring at t, step along the tangent of the path
  /// parametrised by 1/t, x(1/t⁺) ≈ x + d − (1 − t/t⁺)·t·H⁻¹c (d the remaining Newton step), by
  /// the fraction θ of the step to the boundary, and choose t⁺ from it; θ adapts to how many
  /// corrector steps the next centring needed. false = plain geometric steps t⁺ = μ·t.
  bool predictor = true;
  double predictor_fraction = 0.9;       ///< initial θ
  double max_predictor_fraction = 0.99;  ///< θ never exceeds this
  double max_predictor_mu = 1e4;         ///< t⁺/t at most this with the predictor
  /// Phase I first minimises s + w·cᵀx/‖c‖ (w this weight, 0 = off) for at most
  /// phase1_weighted_budget Newton iterations, then falls back to min s. Off by default; the
  /// SDPA backends ("newton", "ipopt") use kSdpPhase1ObjectiveWeight, which helps problems whose
  /// feasible set is unbounded in directions that raise cᵀx (SDPLIB control*).
  double phase1_objective_weight = 0.0;
  int phase1_weighted_budget = 25;
  /// Linear algebra of the Newton systems the driver solves itself (initial t, certificate,
  /// predictor fallback); the "newton" backend passes the same value to its centring.
  NewtonLinearSolver linear_solver;
  /// t of the first phase-II centring when the warm start is strictly feasible (0: estimated
  /// from the start, the t that best centres it). "fast" passes ν/⟨X,Y⟩ of its primal-dual
  /// iterate, which is nearly the centre for that t.
  double initial_t = 0.0;
};

/// Phase-I objective weight of the SDPA backends (see BarrierSettings::phase1_objective_weight).
inline constexpr double kSdpPhase1ObjectiveWeight = 0.1;

/// Runs phase I (if the start is not strictly feasible) and the barrier method on `barrier`
/// with objective c (size num_vars). Fills status, objective cᵀx, dual_objective
/// −Σ_j tr(F_j(0) Z_j) (= tr(F0 Z) for an SdpProblem), duality_gap ν/t, iterations (inner
/// iterations of all centrings), x, Z, errors, message, backend_status. `seconds` is left 0
/// (SdpSolver::Solve times the call). Never throws for numerical trouble.
SdpResult SolveBarrier(LmiBarrier& barrier, const Eigen::VectorXd& c, CenteringSolver& centering,
                       const SdpOptions& options, const BarrierSettings& settings = {});

}  // namespace gyrosyn::solvers
