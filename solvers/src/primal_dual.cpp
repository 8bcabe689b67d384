// Infeasible-start primal-dual path following with the NT direction (see primal_dual.h).
//
// Per block, with X = L Lᵀ and Lᵀ Y L = Q Λ² Qᵀ (Λ diagonal, positive) and W = L⁻ᵀ Q:
//   T = Λ^½ Wᵀ scales X to T X Tᵀ = Λ and Y to T⁻ᵀ Y T⁻¹ = Λ, and G = Tᵀ T = W Λ Wᵀ is the NT
//   scaling (G X G = Y). Scaled directions: D_X = T ΔX Tᵀ, D_Y = T⁻ᵀ ΔY T⁻¹.
// The linearised, symmetrised complementarity Λ D + D Λ = 2σμ I − 2Λ² − (D_Xa D_Ya + D_Ya D_Xa),
// D = D_X + D_Y (the last term is Mehrotra's second-order correction from the predictor), is
// solved entrywise: D_ab = rhs_ab / (λ_a + λ_b). It is carried as Dp = D + Λ, in which the
// −2λ_a² of the diagonal cancels exactly. In the original coordinates this reads
//   ΔY + G ΔX G = Tᵀ Dp T − Y,   Tᵀ Dp T = W Λ^½ Dp Λ^½ Wᵀ,
// and with ΔX = L(Δx) + R (R = F(x) − X) and A*(Y + ΔY) = c:
//   M Δx = A*(Tᵀ Dp T) − A*(G R G) − c,   M_ik = Σ_j tr(L_ij G_j L_kj G_j).
// The step to the boundary of X + αΔX ⪰ 0 is −1/λ_min(Sx), Sx = Wᵀ ΔX W = Λ^-½ D_X Λ^-½, that of
// Y + αΔY ⪰ 0 is −1/λ_min(Sy), Sy = Λ^-½ D_Y Λ^-½ = Λ^-½ Dp Λ^-½ − I − Sx: ΔY itself is formed
// only for the update, ΔY = Tᵀ D_Y T = W Λ Sy Λ Wᵀ. (Forming ΔY = Tᵀ Dp T − Y − G ΔX G
// explicitly, or refining Δx against Δx ↦ A*(G L(Δx) G) instead of M, was tried against the
// stall of this method near the optimum of SDPLIB control2–7, where the Schur matrix becomes
// singular to working precision: neither helps, and both cost control1 its convergence.)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <sstream>

#include "gyrosyn/solvers/primal_dual.h"

#include "barrier_internal.h"
#include "dense_cholesky.h"
#include "parallel_internal.h"

namespace gyrosyn::solvers {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double MinEigenvalue(const MatrixXd& a) {
  if (a.rows() == 0) return std::numeric_limits<double>::infinity();
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(a, Eigen::EigenvaluesOnly);
  return eig.eigenvalues()(0);
}

MatrixXd Symmetrised(const MatrixXd& a) { return 0.5 * (a + a.transpose()); }

// Whether I + (α/τ) S ≻ 0 for symmetric S (Cholesky): the step α keeps τ of the way to the
// boundary of the block.
bool StepFits(const MatrixXd& s, double tau, double alpha) {
  MatrixXd trial = (alpha / tau) * s;
  trial.diagonal().array() += 1.0;
  return Eigen::LLT<MatrixXd>(trial).info() == Eigen::Success;
}

// min(α, τ·sup{β ≥ 0 : I + β S ⪰ 0}) from the eigenvalues of S.
double EigenStepLimit(const MatrixXd& s, double tau, double alpha) {
  const double lambda = MinEigenvalue(s);
  return lambda < 0.0 ? std::min(alpha, -tau / lambda) : alpha;
}

// The same, with the eigenvalues computed only when the step α allowed so far does not fit.
double StepLength(const MatrixXd& s, double tau, double alpha) {
  return StepFits(s, tau, alpha) ? alpha : EigenStepLimit(s, tau, alpha);
}

// NT scaling data of one block at (X, Y).
struct Scaling {
  VectorXd lambda;  // Λ (diagonal), λ_a > 0
  MatrixXd W;       // L⁻ᵀ Q
  MatrixXd G;       // W Λ Wᵀ
};

// With X = L Lᵀ (Cholesky) and Lᵀ Y L = Q Λ² Qᵀ (eigendecomposition). (Todd, Toh and Tütüncü's
// SVD of Rᵀ L, Y = R Rᵀ, keeps more relative accuracy in the small λ_a; measured here it gives
// the same iterates on the synthesis problems at 25% more cost, so the eigendecomposition stays.)
bool ComputeScaling(const MatrixXd& X, const MatrixXd& Y, Scaling* s) {
  Eigen::LLT<MatrixXd> llt(X);
  if (llt.info() != Eigen::Success) return false;
  const MatrixXd L = llt.matrixL();
  const MatrixXd LtYL = Symmetrised(L.transpose() * Y * L);
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(LtYL);
  if (eig.info() != Eigen::Success) return false;
  const VectorXd squares = eig.eigenvalues();
  if (!(squares.minCoeff() > 0.0) || !squares.allFinite()) return false;
  s->lambda = squares.cwiseSqrt();
  s->W = llt.matrixU().solve(eig.eigenvectors());  // Lᵀ W = Q
  s->G.noalias() = s->W * s->lambda.asDiagonal() * s->W.transpose();
  s->G = Symmetrised(s->G);
  return s->W.allFinite() && s->G.allFinite();
}

// The Schur-complement system M Δx = rhs. Jacobi-equilibrated (D M D, D = diag(M)^−½), then
// Cholesky (internal::DenseCholesky: tiled on the threads for large M); when that breaks down (late
// on the path M is singular to working precision) a pivoted LDLᵀ of the same matrix, without any
// diagonal shift: what matters is a small residual ‖M Δx − rhs‖ (it is the dual infeasibility of
// the next iterate), which a backward-stable factorisation gives even where Δx itself is
// ill-determined, and a shifted Cholesky does not. Only when the LDLᵀ direction makes both steps
// collapse is the iteration redone from a shifted Cholesky (RefactoriseShifted): its Δx trades
// a larger residual for a usable step (SDPLIB control5–7). Iterative refinement against M
// follows every factorisation.
class SchurSolver {
 public:
  // Takes M (full symmetric; overwritten by D M D).
  bool Factorise(MatrixXd* M, int threads) {
    M_ = M;
    const Eigen::Index m = M->rows();
    scale_.resize(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      const double h = (*M)(i, i);
      scale_(i) = h > 0.0 && std::isfinite(h) ? 1.0 / std::sqrt(h) : 1.0;
    }
    *M = scale_.asDiagonal() * (*M) * scale_.asDiagonal();
    shifted_ = false;
    pivoted_ = !cholesky_.Compute(*M, threads);
    if (!pivoted_) return true;
    ldlt_.compute(*M);
    return ldlt_.info() == Eigen::Success;
  }
  bool pivoted() const { return pivoted_; }
  bool shifted() const { return shifted_; }

  // After a pivoted factorisation: Cholesky of M + δI instead (δ = 1e-14, 1e-13, … on the
  // equilibrated M, whose diagonal is 1), still refined against M. It damps the direction's
  // component in M's numerical null space, which the backward-stable LDLᵀ leaves huge.
  bool RefactoriseShifted(int threads) {
    if (!pivoted_) return false;
    MatrixXd S = *M_;
    for (double delta = 1e-14; delta < 1e-6; delta *= 10.0) {
      S.diagonal() = M_->diagonal().array() + delta;
      if (cholesky_.Compute(S, threads)) {
        pivoted_ = false;
        shifted_ = true;
        return true;
      }
    }
    return false;
  }

  bool Solve(const VectorXd& rhs, VectorXd* x) const {
    const VectorXd b = rhs.cwiseProduct(scale_);
    VectorXd y = Apply(b);
    double last = std::numeric_limits<double>::infinity();
    for (int refine = 0; refine < 5; ++refine) {
      const VectorXd r = b - M_->selfadjointView<Eigen::Lower>() * y;
      const double norm = r.norm();
      if (!(norm < 0.5 * last) || norm <= 1e-16 * b.norm()) break;
      last = norm;
      y += Apply(r);
    }
    *x = y.cwiseProduct(scale_);
    return x->allFinite();
  }

 private:
  VectorXd Apply(const VectorXd& b) const {
    if (pivoted_) return ldlt_.solve(b);
    return cholesky_.Solve(b);
  }

  const MatrixXd* M_ = nullptr;
  VectorXd scale_;
  internal::DenseCholesky cholesky_;
  Eigen::LDLT<MatrixXd, Eigen::Lower> ldlt_;
  bool pivoted_ = false;
  bool shifted_ = false;
};

// The Newton matrix M(G) of one iteration, assembled and factorised once, solved twice: densely
// (a ScaledNewtonMatrix, then SchurSolver) or, when the barrier has a sparse Hessian structure
// and NewtonLinearSolver picks it, into that structure and by CHOLMOD (HessianFactorization).
class SchurComplement {
 public:
  // Dense only.
  explicit SchurComplement(ScaledNewtonMatrix dense) : dense_(std::move(dense)) {}
  // Dense through lmi->ScaledHessian or sparse through lmi->ScaledHessianSparse.
  SchurComplement(LmiBarrier* lmi, const NewtonLinearSolver& linear_solver)
      : lmi_(lmi), sparse_system_(linear_solver) {
    sparse_ = sparse_system_.UsesSparse(*lmi);
    dense_ = [lmi](const std::vector<MatrixXd>& G, MatrixXd* M) {
      return lmi->ScaledHessian(G, M);
    };
  }

  bool sparse() const { return sparse_; }
  std::string Describe() const {
    if (sparse_) return sparse_system_.status();
    if (dense_solver_.shifted()) return "dense (shifted Cholesky)";
    return dense_solver_.pivoted() ? "dense (pivoted LDLT)" : "dense";
  }
  // Dense and pivoted: refactorises M shifted (SchurSolver::RefactoriseShifted).
  bool RetryShifted(int threads) { return !sparse_ && dense_solver_.RefactoriseShifted(threads); }

  // M(G); false if it cannot be assembled.
  bool Assemble(const std::vector<MatrixXd>& G) {
    if (sparse_) return sparse_system_.AssembleScaled(*lmi_, G);
    return dense_(G, &M_) && M_.allFinite();
  }
  // Diagonal of the matrix just assembled (before Factorise).
  VectorXd Diagonal() const { return sparse_ ? sparse_system_.Diagonal() : M_.diagonal(); }
  int rows() const {
    return static_cast<int>(sparse_ ? sparse_system_.Diagonal().size() : M_.rows());
  }
  // Factorises M and solves M x = rhs.
  bool FactoriseAndSolve(const VectorXd& rhs, VectorXd* x, int threads) {
    if (sparse_) return sparse_system_.FactorizeAndSolve(rhs, x);
    return dense_solver_.Factorise(&M_, threads) && dense_solver_.Solve(rhs, x);
  }
  bool Solve(const VectorXd& rhs, VectorXd* x) {
    if (sparse_) return sparse_system_.Solve(rhs, x);
    return dense_solver_.Solve(rhs, x);
  }

 private:
  LmiBarrier* lmi_ = nullptr;
  ScaledNewtonMatrix dense_;
  bool sparse_ = false;
  MatrixXd M_;
  SchurSolver dense_solver_;
  internal::HessianFactorization sparse_system_;
};

SdpResult SolvePrimalDualWith(const LmiBarrier& lmi, const Eigen::VectorXd& c,
                              SchurComplement& schur, const SdpOptions& options,
                              const PrimalDualSettings& settings);

}  // namespace

SdpResult SolvePrimalDual(const LmiBarrier& lmi, const Eigen::VectorXd& c,
                          const ScaledNewtonMatrix& newton_matrix, const SdpOptions& options,
                          const PrimalDualSettings& settings) {
  SchurComplement schur(newton_matrix);
  return SolvePrimalDualWith(lmi, c, schur, options, settings);
}

SdpResult SolvePrimalDual(LmiBarrier& lmi, const Eigen::VectorXd& c, const SdpOptions& options,
                          const PrimalDualSettings& settings) {
  SchurComplement schur(&lmi, settings.linear_solver);
  return SolvePrimalDualWith(lmi, c, schur, options, settings);
}

namespace {

SdpResult SolvePrimalDualWith(const LmiBarrier& lmi, const Eigen::VectorXd& c,
                              SchurComplement& schur, const SdpOptions& options,
                              const PrimalDualSettings& settings) {
  const Clock::time_point start = Clock::now();
  SdpResult result;
  result.backend = "primal-dual";
  result.details["method"] = "primal-dual";
  result.details["linear_solver"] = schur.Describe();
  const int m = lmi.num_vars();
  const int nb = lmi.num_blocks();
  // Whether F_j(x) ≻ 0 for every block (Cholesky).
  auto strictly_feasible = [&](const VectorXd& point) {
    for (int j = 0; j < lmi.num_blocks(); ++j) {
      if (Eigen::LLT<MatrixXd>(lmi.BlockValue(j, point)).info() != Eigen::Success) return false;
    }
    return true;
  };
  // The primal-feasible iterate with the lowest merit ⟨X,Y⟩/scale + residuals so far, if any
  // (near the central path, where the barrier fallback of "fast" starts: with its ⟨X,Y⟩,
  // t = ν/⟨X,Y⟩ makes it almost a barrier centre).
  VectorXd best_x;
  std::vector<MatrixXd> best_Y;  // the dual iterate that came with best_x
  double best_xy = 0.0, best_x_merit = std::numeric_limits<double>::infinity();
  // Objective, dual objective, gap and DIMACS errors of (x, Y) into result (x strictly feasible
  // or not: the errors say it).
  VectorXd adjoint;
  double c_norm = 0.0, f0_norm = 0.0;
  std::vector<MatrixXd> F0;
  double f_min = 0.0;  // min λ(F(x)) of the last certify
  auto certify = [&](const VectorXd& x, const std::vector<MatrixXd>& Y) {
    result.x = x;
    result.objective = c.dot(x);
    result.Z = Y;
    double dual = 0.0, z_min = std::numeric_limits<double>::infinity();
    f_min = std::numeric_limits<double>::infinity();
    for (int j = 0; j < nb; ++j) {
      dual -= F0[j].cwiseProduct(Y[j]).sum();
      z_min = std::min(z_min, MinEigenvalue(Y[j]));
      f_min = std::min(f_min, MinEigenvalue(Symmetrised(lmi.BlockValue(j, x))));
    }
    result.dual_objective = dual;
    result.duality_gap = result.objective - dual;
    lmi.Adjoint(Y, &adjoint);
    result.errors.primal_infeasibility = (adjoint - c).norm() / (1.0 + c_norm);
    result.errors.primal_cone = std::max(0.0, -z_min) / (1.0 + c_norm);
    result.errors.dual_infeasibility = std::max(0.0, -f_min) / (1.0 + f0_norm);
    result.errors.gap =
        std::abs(result.objective - dual) / (1.0 + std::abs(result.objective) + std::abs(dual));
    return f_min > 0.0;
  };
  auto fail = [&](SdpStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    result.Z.clear();
    if (best_x.size() == c.size() && strictly_feasible(best_x)) {
      // With its dual iterate: the certificate of the best point reached (the caller may
      // prefer it to a fallback that ends farther from the optimum).
      certify(best_x, best_Y);
      result.duality_gap = best_xy;
      result.message += " (x = the best strictly feasible iterate)";
    } else {
      result.x.resize(0);
    }
    return result;
  };
  if (c.size() != m) {
    return fail(SdpStatus::kInvalidProblem, "objective has " + std::to_string(c.size()) +
                                                " entries, expected " + std::to_string(m));
  }
  double nu = 0.0;
  for (int j = 0; j < nb; ++j) nu += lmi.block_dim(j);
  if (nb == 0 || nu == 0.0) return fail(SdpStatus::kInvalidProblem, "no LMI blocks");

  const VectorXd zero = VectorXd::Zero(m);
  F0.resize(static_cast<size_t>(nb));
  double f0_norm2 = 0.0;
  for (int j = 0; j < nb; ++j) {
    F0[j] = lmi.BlockValue(j, zero);
    f0_norm2 += F0[j].squaredNorm();
  }
  f0_norm = std::sqrt(f0_norm2);
  c_norm = c.norm();
  // Linear part of every block along d: L_j(d) = F_j(d) − F_j(0).
  // Per-block work runs on lmi.threads() threads; every output is one block's, and every sum
  // over blocks is formed afterwards in block order, so the iterates do not depend on the count.
  const int threads = lmi.threads();
  auto for_blocks = [&](const std::function<void(int)>& task) {
    internal::RunTasks(threads, nb, task);
  };
  auto linear = [&](const VectorXd& d, std::vector<MatrixXd>* out) {
    out->resize(static_cast<size_t>(nb));
    for_blocks([&](int j) { (*out)[j] = lmi.BlockValue(j, d) - F0[j]; });
  };

  // Starting point (SDPT3's rule, with the per-variable coefficient norms aggregated over the
  // blocks through the Newton matrix at G = I: M_ii = Σ_j ‖L_ij‖²).
  std::vector<MatrixXd> identities(static_cast<size_t>(nb));
  int max_dim = 1;
  for (int j = 0; j < nb; ++j) {
    identities[j] = MatrixXd::Identity(lmi.block_dim(j), lmi.block_dim(j));
    max_dim = std::max(max_dim, lmi.block_dim(j));
  }
  if (!schur.Assemble(identities) || schur.rows() != m) {
    return fail(SdpStatus::kNumericalError, "Newton matrix could not be assembled");
  }
  const VectorXd coefficient_norms2 = schur.Diagonal();
  double max_coefficient = 0.0, y_scale = 0.0;
  for (int i = 0; i < m; ++i) {
    const double norm_i = std::sqrt(std::max(0.0, coefficient_norms2(i)) / nb);
    max_coefficient = std::max(max_coefficient, norm_i);
    y_scale = std::max(y_scale, (1.0 + std::abs(c(i))) / (1.0 + norm_i));
  }
  double f0_block_max = 0.0;
  for (int j = 0; j < nb; ++j) f0_block_max = std::max(f0_block_max, F0[j].norm());
  const double sqrt_dim = std::sqrt(static_cast<double>(max_dim));
  const double x_init = std::max({10.0, sqrt_dim, max_coefficient, f0_block_max});
  const double y_init = std::max({10.0, sqrt_dim, max_dim * y_scale});

  VectorXd x = VectorXd::Zero(m);
  std::vector<MatrixXd> X(static_cast<size_t>(nb)), Y(static_cast<size_t>(nb));
  bool warm = false;
  if (options.warm_start != nullptr && options.warm_start->size() == m &&
      options.warm_start->allFinite()) {
    warm = true;
    for (int j = 0; j < nb && warm; ++j) {
      X[j] = Symmetrised(lmi.BlockValue(j, *options.warm_start));
      warm = Eigen::LLT<MatrixXd>(X[j]).info() == Eigen::Success;
    }
    if (warm) x = *options.warm_start;
  }
  for (int j = 0; j < nb; ++j) {
    if (!warm) X[j] = x_init * identities[j];
    Y[j] = y_init * identities[j];
  }

  std::vector<Scaling> scaling(static_cast<size_t>(nb));
  std::vector<MatrixXd> R(static_cast<size_t>(nb)), G(static_cast<size_t>(nb));
  std::vector<MatrixXd> work(static_cast<size_t>(nb)), dX(static_cast<size_t>(nb)),
      Sx(static_cast<size_t>(nb)), Sy(static_cast<size_t>(nb)), DXa(static_cast<size_t>(nb)),
      DYa(static_cast<size_t>(nb));
  VectorXd rhs, dx;
  const double tau = settings.step_fraction;
  const int max_iterations = std::min(settings.max_iterations, options.max_iterations);
  double best_merit = std::numeric_limits<double>::infinity();
  int stalled = 0;
  int blocked = 0;  // consecutive iterations with both steps below 1e-3

  // Step lengths of (ΔX, ΔY), each at most 1 and τ of the way to the boundary, from the scaled
  // directions Sx_j = Wᵀ ΔX W and Sy_j = Λ^-½ D_Y Λ^-½ (X + αΔX ⪰ 0 ⟺ I + α Sx ⪰ 0, and
  // likewise for Y).
  // On the threads, with as few eigenvalue computations as the block-by-block rule: every block
  // is tried at α = 1 (Cholesky); the first that fails (in block order) gives α₀ from its
  // eigenvalues; every other failing block is tried at α₀, and only those that fail again
  // compute theirs. The result is the minimum of those limits, which no thread count changes.
  std::vector<char> fits(static_cast<size_t>(nb));
  std::vector<double> limit(static_cast<size_t>(nb));
  auto step_length = [&](const std::vector<MatrixXd>& S) {
    for_blocks([&](int j) { fits[j] = StepFits(S[j], tau, 1.0); });
    const int first = static_cast<int>(std::find(fits.begin(), fits.end(), 0) - fits.begin());
    if (first == nb) return 1.0;
    const double alpha0 = EigenStepLimit(S[first], tau, 1.0);
    for_blocks(
        [&](int j) { limit[j] = fits[j] || j == first ? 1.0 : StepLength(S[j], tau, alpha0); });
    return std::min(alpha0, *std::min_element(limit.begin(), limit.end()));
  };
  auto step_lengths = [&](double* alpha_p, double* alpha_d) {
    *alpha_p = step_length(Sx);
    *alpha_d = step_length(Sy);
  };
  // Directions for the scaled complementarity target D_X + D_Y = Dp − Λ (see the file
  // comment; Dp is formed without the cancellation of −Λ against Λ): solves
  // M Δx = A*(W Λ^½ Dp Λ^½ Wᵀ) − A*(G R G) − c (factorising M first if `first`), then
  // ΔX = L(Δx) + R, Sx = Wᵀ ΔX W and Sy = Λ^-½ Dp Λ^-½ − I − Sx.
  VectorXd grg_adjoint;  // A*(G R G) of the current iterate
  auto directions = [&](const std::vector<MatrixXd>& Dp, bool first) -> bool {
    for_blocks([&](int j) {
      const Scaling& s = scaling[j];
      const MatrixXd WL = s.W * s.lambda.cwiseSqrt().asDiagonal();
      work[j].noalias() = WL * Dp[j] * WL.transpose();
    });
    lmi.Adjoint(work, &adjoint);
    rhs = adjoint - grg_adjoint - c;
    if (first ? !schur.FactoriseAndSolve(rhs, &dx, threads) : !schur.Solve(rhs, &dx)) return false;
    linear(dx, &dX);
    for_blocks([&](int j) {
      const Scaling& s = scaling[j];
      dX[j] = Symmetrised(dX[j] + R[j]);
      Sx[j] = Symmetrised(s.W.transpose() * dX[j] * s.W);
      const VectorXd inv_root = s.lambda.cwiseSqrt().cwiseInverse();
      Sy[j] = inv_root.asDiagonal() * Dp[j] * inv_root.asDiagonal();
      Sy[j] -= Sx[j];
      Sy[j].diagonal().array() -= 1.0;
    });
    return true;
  };

  int iteration = 0;
  for (;; ++iteration) {
    if (options.cancel && options.cancel->load()) {
      return fail(SdpStatus::kCancelled, "cancelled");
    }
    if (options.time_limit > 0.0 &&
        std::chrono::duration<double>(Clock::now() - start).count() > options.time_limit) {
      result.iterations = iteration;
      return fail(SdpStatus::kTimeLimit, "primal-dual: time limit reached");
    }
    // Residuals, gap and scaling at the current point.
    double xy = 0.0, r_norm2 = 0.0, dual = 0.0;
    std::vector<char> scaled(static_cast<size_t>(nb));
    for_blocks([&](int j) {
      // R = F(x) − X. A step of length α_p scales it by 1 − α_p in exact arithmetic, but it is
      // recomputed: late on the path the rounding drift between X and F(x) is comparable to
      // the smallest eigenvalues of X, and feeding it back keeps the iterates consistent.
      R[j] = Symmetrised(lmi.BlockValue(j, x)) - X[j];
      scaled[j] = ComputeScaling(X[j], Y[j], &scaling[j]);
    });
    for (int j = 0; j < nb; ++j) {
      r_norm2 += R[j].squaredNorm();
      dual -= F0[j].cwiseProduct(Y[j]).sum();
      if (!scaled[j]) {
        result.iterations = iteration;
        return fail(SdpStatus::kNumericalError,
                    "primal-dual: iterate left the cone (block " + std::to_string(j) + ")");
      }
      G[j] = scaling[j].G;
      xy += scaling[j].lambda.squaredNorm();  // tr(X Y) = tr(Λ²)
    }
    lmi.Adjoint(Y, &adjoint);
    const double primal = c.dot(x);
    const double p_inf = std::sqrt(r_norm2) / (1.0 + f0_norm);
    const double d_inf = (c - adjoint).norm() / (1.0 + c_norm);
    // Relative measures as DIMACS and CSDP define them: gap / (1 + |primal| + |dual|).
    const double scale = 1.0 + std::abs(primal) + std::abs(dual);
    const double mu = xy / nu;
    if (options.verbose) {
      std::fprintf(stderr,
                   "[primal-dual] it %3d  c'x % .10e  dual % .10e  <X,Y> %9.2e  p_inf %8.1e  "
                   "d_inf %8.1e\n",
                   iteration, primal, dual, xy, p_inf, d_inf);
    }
    if (options.progress) {
      options.progress({options.solve_index, "primal-dual", iteration, primal, xy});
    }
    // Candidate warm start for a fallback (its strict feasibility is checked when it is used).
    const double merit = xy / scale + p_inf + d_inf;
    if (p_inf <= settings.feasibility_tolerance && merit < best_x_merit) {
      best_x = x;
      best_Y = Y;
      best_xy = xy;
      best_x_merit = merit;
      if (settings.stop_at_strictly_feasible && strictly_feasible(x)) {
        result.iterations = iteration;
        return fail(SdpStatus::kIterationLimit, "stopped at the first strictly feasible iterate");
      }
    }
    if (xy <= options.tolerance * scale && std::abs(primal - dual) <= options.tolerance * scale &&
        p_inf <= settings.feasibility_tolerance && d_inf <= settings.feasibility_tolerance) {
      break;
    }
    if (iteration >= max_iterations) {
      result.iterations = iteration;
      return fail(
          SdpStatus::kIterationLimit,
          "primal-dual: iteration limit reached (relative gap " + std::to_string(xy / scale) + ")");
    }
    if (!x.allFinite() || x.lpNorm<Eigen::Infinity>() > 1e12 * (1.0 + x_init) ||
        dual > 1e12 * (1.0 + std::abs(primal)) || xy > 1e20) {
      result.iterations = iteration;
      return fail(SdpStatus::kNumericalError,
                  "primal-dual: iterates diverge (infeasible or unbounded problem suspect)");
    }
    // Stagnation: no progress in the merit ⟨X,Y⟩ + residuals over several iterations.
    if (merit < 0.9 * best_merit) {
      best_merit = merit;
      stalled = 0;
    } else if (++stalled >= settings.stall_iterations || blocked >= settings.blocked_iterations) {
      result.iterations = iteration;
      return fail(SdpStatus::kNumericalError,
                  "primal-dual: no progress (infeasible or ill-posed suspect)");
    }

    // Newton matrix and its factorisation (shared by predictor and corrector).
    if (!schur.Assemble(G)) {
      result.iterations = iteration;
      return fail(SdpStatus::kNumericalError, "primal-dual: Newton matrix could not be assembled");
    }
    for_blocks([&](int j) { work[j].noalias() = G[j] * R[j] * G[j]; });
    lmi.Adjoint(work, &grg_adjoint);
    // Predictor (σ = 0, no correction): Dp = 0, then Mehrotra's corrector, from one
    // factorisation of M (made by the predictor when `factorise`). Null on success, else why.
    std::vector<MatrixXd> Dp(static_cast<size_t>(nb));
    double alpha_p = 0.0, alpha_d = 0.0, sigma = 0.0;
    auto predict_and_correct = [&](bool factorise) -> const char* {
      for (int j = 0; j < nb; ++j) Dp[j].setZero(lmi.block_dim(j), lmi.block_dim(j));
      if (!directions(Dp, factorise)) return "primal-dual: Newton matrix is not positive definite";
      step_lengths(&alpha_p, &alpha_d);
      // Predicted complementarity and Mehrotra's centring parameter; D_X = Λ^½ Sx Λ^½ and
      // D_Y = Λ^½ Sy Λ^½ are the scaled predictor directions.
      double xy_affine = 0.0;
      for_blocks([&](int j) {
        const VectorXd root = scaling[j].lambda.cwiseSqrt();
        DXa[j] = root.asDiagonal() * Sx[j] * root.asDiagonal();
        DYa[j] = root.asDiagonal() * Sy[j] * root.asDiagonal();
      });
      for (int j = 0; j < nb; ++j) {
        // tr((Λ + α_p D_X)(Λ + α_d D_Y))
        const VectorXd& lambda = scaling[j].lambda;
        xy_affine += lambda.squaredNorm() + alpha_p * lambda.dot(DXa[j].diagonal()) +
                     alpha_d * lambda.dot(DYa[j].diagonal()) +
                     alpha_p * alpha_d * DXa[j].cwiseProduct(DYa[j]).sum();
      }
      const double ratio = std::clamp(xy_affine / xy, 0.0, 1.0);
      const double shortest = std::min(alpha_p, alpha_d);
      sigma = std::min(1.0, std::pow(ratio, std::max(1.0, 3.0 * shortest * shortest)));

      // Corrector: Dp = (2σμ I − (D_X D_Y + D_Y D_X)) ./ (λ_a + λ_b) (Λ D + D Λ = rhs, + Λ).
      for_blocks([&](int j) {
        const VectorXd& lambda = scaling[j].lambda;
        const int dim = static_cast<int>(lambda.size());
        MatrixXd& D = Dp[j];
        if (settings.second_order) {
          D.noalias() = -DXa[j] * DYa[j];
          D = (D + D.transpose()).eval();
        }
        D.diagonal().array() += 2.0 * sigma * mu;
        for (int b = 0; b < dim; ++b) {
          for (int a = 0; a < dim; ++a) D(a, b) /= lambda(a) + lambda(b);
        }
      });
      if (!directions(Dp, false)) return "primal-dual: corrector solve failed";
      step_lengths(&alpha_p, &alpha_d);
      return nullptr;
    };
    const char* why = predict_and_correct(true);
    // Late on the path M is singular to working precision: its Cholesky factorisation breaks
    // down and the pivoted LDLᵀ's direction is huge in M's numerical null space, so both steps
    // collapse. Such an iteration is redone from a Cholesky factorisation of M + δI.
    if (why == nullptr && std::max(alpha_p, alpha_d) < settings.shifted_retry_step &&
        schur.RetryShifted(threads)) {
      why = predict_and_correct(false);
    }
    if (why != nullptr) {
      result.iterations = iteration;
      return fail(SdpStatus::kNumericalError, why);
    }
    if (options.verbose) {
      std::fprintf(stderr, "[primal-dual]        steps %.3g %.3g  σ %.3g  Newton matrix %s\n",
                   alpha_p, alpha_d, sigma, schur.Describe().c_str());
    }
    // ΔY = Tᵀ D_Y T = W Λ Sy Λ Wᵀ. The steps keep τ of the way to the boundary in exact
    // arithmetic; an ill-conditioned X or Y may still lose definiteness to rounding, so the new
    // blocks are checked by Cholesky and the step shortened until they pass.
    for_blocks([&](int j) {
      const Scaling& sc = scaling[j];
      const MatrixXd WL = sc.W * sc.lambda.asDiagonal();
      DYa[j] = WL * Sy[j] * WL.transpose();  // DYa is free again: it holds ΔY now
    });
    std::vector<MatrixXd> X_new(static_cast<size_t>(nb)), Y_new(static_cast<size_t>(nb));
    std::vector<char> block_inside(static_cast<size_t>(nb));
    bool inside = false;
    for (int cut = 0; cut < 12 && !inside; ++cut) {
      for_blocks([&](int j) {
        X_new[j] = Symmetrised(X[j] + alpha_p * dX[j]);
        Y_new[j] = Symmetrised(Y[j] + alpha_d * DYa[j]);
        block_inside[j] = Eigen::LLT<MatrixXd>(X_new[j]).info() == Eigen::Success &&
                          Eigen::LLT<MatrixXd>(Y_new[j]).info() == Eigen::Success;
      });
      inside = std::all_of(block_inside.begin(), block_inside.end(), [](char b) { return b; });
      if (!inside) {
        alpha_p *= 0.5;
        alpha_d *= 0.5;
      }
    }
    if (!inside) {
      result.iterations = iteration;
      return fail(SdpStatus::kNumericalError,
                  "primal-dual: no step keeps the iterate inside the cone");
    }
    blocked = std::max(alpha_p, alpha_d) < 1e-3 ? blocked + 1 : 0;
    x += alpha_p * dx;
    X.swap(X_new);
    Y.swap(Y_new);
  }

  // Converged: x must be strictly feasible (F(x) = X + R with R negligible).
  result.iterations = iteration;
  if (!certify(x, Y) || !strictly_feasible(x)) {
    std::ostringstream msg;
    msg << "primal-dual: converged but F(x) is not strictly positive definite (λ_min = " << f_min
        << ")";
    return fail(SdpStatus::kNumericalError, msg.str());
  }
  result.status = SdpStatus::kOptimal;
  return result;
}

}  // namespace

}  // namespace gyrosyn::solvers
