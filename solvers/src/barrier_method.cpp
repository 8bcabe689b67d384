// The barrier-method driver shared by the "ipopt" and "newton" backends (and by structured LMI
// barriers): phase I, path following in t, unboundedness test, certificates.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "barrier_internal.h"
#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers {
namespace {

using Clock = std::chrono::steady_clock;

double MinEigenvalue(const Eigen::MatrixXd& a) {
  if (a.rows() == 0) return std::numeric_limits<double>::infinity();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a, Eigen::EigenvaluesOnly);
  return eig.eigenvalues()(0);
}

double MinEigenvalueOfBlocks(const LmiBarrier& barrier, const Eigen::VectorXd& x) {
  double lambda = std::numeric_limits<double>::infinity();
  for (int j = 0; j < barrier.num_blocks(); ++j) {
    lambda = std::min(lambda, MinEigenvalue(barrier.BlockValue(j, x)));
  }
  return lambda;
}

// d is a recession direction of the feasible set with cᵀd < 0: the linear part of every
// block along d is positive semidefinite.
bool IsRecessionDirection(const LmiBarrier& barrier, const Eigen::VectorXd& c,
                          const Eigen::VectorXd& d) {
  const double norm = d.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  const Eigen::VectorXd unit = d / norm;
  // cᵀd must be clearly negative, not a rounding-level slope along a direction in which the
  // feasible set is merely unbounded (hinf*: ‖x‖ grows, cᵀx does not).
  if (!(c.dot(unit) < -1e-6 * c.norm())) return false;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(d.size());
  for (int j = 0; j < barrier.num_blocks(); ++j) {
    const Eigen::MatrixXd linear = barrier.BlockValue(j, unit) - barrier.BlockValue(j, zero);
    const double size = std::max(1.0, linear.norm());
    if (MinEigenvalue(linear) < -1e-7 * size) return false;
  }
  return true;
}

// A direction d of the lineality space of the LMIs (L_j(d) = 0 for every block) along which
// cᵀd < 0, or an empty vector. The null space of the barrier Hessian at any strictly feasible x
// is exactly that space (dᵀ∇²φ d = Σ_j ‖S_j^½ L_j(d) S_j^½‖², S_j ≻ 0): it is read from the
// eigenvectors of the Jacobi-equilibrated Hessian with tiny eigenvalues, each candidate checked
// by IsRecessionDirection. With a strictly feasible x, such a d proves unboundedness. Dense
// (m ≤ 1000), for the failure paths only.
Eigen::VectorXd LinealityDirection(LmiBarrier& barrier, const Eigen::VectorXd& c,
                                   const Eigen::VectorXd& x) {
  const int m = barrier.num_vars();
  if (m == 0 || m > 1000 || c.norm() == 0.0) return {};
  double phi = 0.0;
  Eigen::VectorXd g;
  Eigen::MatrixXd H;
  if (!barrier.Evaluate(x, 0.0, &phi, &g, &H)) return {};
  Eigen::MatrixXd full = H.selfadjointView<Eigen::Lower>();
  Eigen::VectorXd scale(m);
  for (int i = 0; i < m; ++i) {
    scale(i) = full(i, i) > 0.0 && std::isfinite(full(i, i)) ? 1.0 / std::sqrt(full(i, i)) : 1.0;
  }
  full = scale.asDiagonal() * full * scale.asDiagonal();
  if (!full.allFinite()) return {};
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(full);
  if (eig.info() != Eigen::Success) return {};
  const double largest = std::max(eig.eigenvalues().cwiseAbs().maxCoeff(), 1e-300);
  for (int k = 0; k < m && eig.eigenvalues()(k) <= 1e-10 * largest; ++k) {
    Eigen::VectorXd d = scale.asDiagonal() * eig.eigenvectors().col(k);
    if (c.dot(d) > 0.0) d = -d;
    if (c.dot(d) < -1e-8 * c.norm() * d.norm() && IsRecessionDirection(barrier, c, d)) return d;
  }
  return {};
}

// Outcome of one path-following run (phase I or phase II).
struct PathResult {
  enum class Status {
    kConverged,
    kStopped,
    kUnbounded,
    kFailed,
    kIterationLimit,
    kTimeLimit,
    kCancelled
  };
  Status status = Status::kFailed;
  double t = 0.0;
  int iterations = 0;
  std::string message;
  std::string backend_status;
};

class PathFollower {
 public:
  PathFollower(CenteringSolver& centering, const SdpOptions& options,
               const BarrierSettings& settings, Clock::time_point start, int* iterations_used)
      : centering_(centering),
        options_(options),
        settings_(settings),
        start_(start),
        iterations_used_(iterations_used),
        system_(settings.linear_solver) {}

  // Follows the central path of t·cᵀx + φ from the strictly feasible *x.
  PathResult Run(LmiBarrier& barrier, const Eigen::VectorXd& c, Eigen::VectorXd* x,
                 const std::string& phase, const std::function<bool(const Eigen::VectorXd&)>& stop,
                 const std::function<bool(const Eigen::VectorXd&)>& stop_inside = nullptr,
                 double initial_t = 0.0) {
    PathResult out;
    const double nu = barrier.barrier_parameter();
    const double eps = options_.tolerance;
    double t =
        initial_t > 0.0 && std::isfinite(initial_t) ? initial_t : InitialT(barrier, c, *x, nu);
    double mu = settings_.initial_mu;
    int outer = 0;
    double t_centred = 0.0;  // t of the last successful centring, and its centre
    Eigen::VectorXd x_centred;
    bool last = false;
    int failures = 0;  // centrings that failed (each followed by a shorter step in t)
    double theta = settings_.predictor_fraction;
    bool predicted = false;  // *x and t come from the predictor
    while (true) {
      if (options_.cancel && options_.cancel->load()) {
        out.status = PathResult::Status::kCancelled;
        out.message = "cancelled";
        return out;
      }
      if (options_.time_limit > 0.0 &&
          std::chrono::duration<double>(Clock::now() - start_).count() > options_.time_limit) {
        if (t_centred > 0.0) {
          *x = x_centred;
          out.t = t_centred;
        }
        out.status = PathResult::Status::kTimeLimit;
        out.message = "time limit reached";
        return out;
      }
      const int budget = options_.max_iterations - *iterations_used_;
      if (budget <= 0) {
        if (t_centred > 0.0) {
          *x = x_centred;
          out.t = t_centred;
        }
        out.status = PathResult::Status::kIterationLimit;
        out.message = "iteration limit reached";
        return out;
      }
      last = nu / t <= eps * std::max(1.0, std::abs(c.dot(*x)));
      const Eigen::VectorXd x_before = *x;
      const CenteringResult centred = centering_.Center(
          barrier, c, t, last ? settings_.final_decrement : settings_.centering_decrement,
          std::min(budget, t_centred > 0.0 ? settings_.max_newton_per_centering
                                           : 4 * settings_.max_newton_per_centering),
          x, stop_inside);
      *iterations_used_ += centred.iterations;
      out.iterations += centred.iterations;
      out.backend_status = centred.backend_status;
      out.t = t;
      ++outer;
      if (options_.verbose) {
        std::fprintf(stderr,
                     "[%s] %-6s outer %3d  t %10.3e  c'x % .10e  gap %9.2e  it %3d  λ %8.1e\n",
                     centering_.name().c_str(), phase.c_str(), outer, t, c.dot(*x), nu / t,
                     centred.iterations, centred.decrement);
      }
      if (options_.progress) {
        options_.progress({options_.solve_index, phase, *iterations_used_, c.dot(*x), nu / t});
      }
      switch (centred.status) {
        case CenteringResult::Status::kStopped:
          out.status = PathResult::Status::kStopped;
          return out;
        case CenteringResult::Status::kDiverging:
          if (IsRecessionDirection(barrier, c, *x - x_before)) {
            out.status = PathResult::Status::kUnbounded;
            out.message = "unbounded: found a direction d with cᵀd < 0 and Σ d_i F_i ⪰ 0 (" +
                          centred.message + ")";
          } else {
            out.status = PathResult::Status::kFailed;
            out.message =
                "iterates diverge without a recession certificate (" + centred.message + ")";
          }
          return out;
        case CenteringResult::Status::kFailed:
          if (*iterations_used_ >= options_.max_iterations) {
            // The centring spent the last of the iteration budget: a limit, not a failure.
            if (t_centred > 0.0) {
              *x = x_centred;
              out.t = t_centred;
            }
            out.status = PathResult::Status::kIterationLimit;
            out.message = "iteration limit reached";
            return out;
          }
          // Step back to the last centre and take a shorter step in t; give up (keeping the
          // last centre, a usable if inaccurate point) when the step becomes negligible.
          if (t_centred > 0.0 && t / t_centred > 1.05 && ++failures <= 3) {
            *x = x_centred;
            mu = std::max(std::sqrt(t / t_centred), 1.02);
            t = t_centred * mu;
            last = false;
            predicted = false;
            theta = std::max(0.5 * theta, 0.25);
            continue;
          }
          if (t_centred > 0.0) {
            *x = x_centred;
            out.t = t_centred;
          }
          out.status = PathResult::Status::kFailed;
          out.message = "centring failed at t = " + std::to_string(t) + ": " + centred.message;
          return out;
        case CenteringResult::Status::kCentered:
          break;
      }
      if (c.dot(*x) < -settings_.divergence_bound * (1.0 + std::abs(c.dot(x_before))) &&
          IsRecessionDirection(barrier, c, *x - x_before)) {
        out.status = PathResult::Status::kUnbounded;
        out.message = "unbounded: cᵀx → −∞ along a recession direction";
        return out;
      }
      t_centred = t;
      x_centred = *x;
      // Phase I stops at a centred point with s < 0: well inside the feasible set, so the
      // first centring of phase II is cheap (stopping at the first s < 0 is not).
      if (stop && stop(*x)) {
        out.status = PathResult::Status::kStopped;
        return out;
      }
      if (last && nu / t <= eps * std::max(1.0, std::abs(c.dot(*x)))) {
        out.status = PathResult::Status::kConverged;
        return out;
      }
      // Adaptive long steps: cheap centrings → grow faster.
      if (centred.iterations <= 3) {
        mu = std::min(mu * 2.0, settings_.max_mu);
      } else if (centred.iterations > 10) {
        mu = std::max(mu * 0.5, settings_.min_mu);
      }
      const double t_final = nu / (eps * std::max(1.0, std::abs(c.dot(*x))));
      if (last) {
        t *= 2.0;
        continue;
      }
      const double t_cap = t_final * (1.0 + 1e-3);
      if (settings_.predictor) {
        // θ adapts to the corrector work the last prediction caused.
        if (predicted) {
          if (centred.iterations <= 1) {
            theta = std::min(1.0 - 0.5 * (1.0 - theta), settings_.max_predictor_fraction);
          } else if (centred.iterations >= 4) {
            theta = std::max(theta - 0.5 * (theta - 0.5), 0.5);
          }
        }
        double t_next = 0.0;
        predicted = Predict(barrier, c, t, std::min(t_cap, t * settings_.max_predictor_mu), theta,
                            x, &t_next);
        if (predicted) {
          t = t_next;
          if (stop_inside && stop_inside(*x)) {
            out.status = PathResult::Status::kStopped;
            return out;
          }
          continue;
        }
      }
      t = std::min(t * mu, t_cap);
    }
  }

 private:
  // Predictor along the central path x(μ), μ = 1/t, from the (approximate) centre *x for t:
  // x(μ⁺) ≈ y − (1 − μ⁺/μ)·t·v with y = x + d (d the Newton step for t, v = H⁻¹c). The step
  // β = 1 − t/t⁺ is θ times the step to the boundary (and at most 1 − t/t_max). On success *x
  // is the (strictly feasible) predicted point and *t_next = t⁺ > t; false leaves *x unchanged.
  bool Predict(LmiBarrier& barrier, const Eigen::VectorXd& c, double t, double t_max, double theta,
               Eigen::VectorXd* x, double* t_next) {
    if (!(t_max > t)) return false;
    Eigen::VectorXd d, v;
    if (!centering_.LastNewtonSystem(c, &d, &v)) {
      double phi = 0.0;
      if (!system_.Evaluate(barrier, *x, &phi, &g_)) return false;
      g_.noalias() += t * c;
      if (!system_.FactorizeAndSolve(-g_, &d)) return false;
      if (!system_.Solve(c, &v)) return false;
    }
    double phi = 0.0;
    Eigen::VectorXd y = *x + d;
    if (!barrier.Evaluate(y, 0.0, &phi, nullptr, nullptr)) y = *x;
    const Eigen::VectorXd direction = -t * v;
    double beta = theta * std::min(MaxStep(barrier, y, direction), 1.0);
    beta = std::min(beta, 1.0 - t / t_max);
    for (int k = 0; k < 30 && beta > 1e-3; ++k, beta *= 0.5) {
      Eigen::VectorXd trial = y + beta * direction;
      if (barrier.Evaluate(trial, 0.0, &phi, nullptr, nullptr)) {
        *x = std::move(trial);
        *t_next = t / (1.0 - beta);
        return true;
      }
    }
    return false;
  }

  // sup{β ≥ 0 : F_j(y + β·dir) ≻ 0 for all j} from the eigenvalues of L⁻¹ D_j L⁻ᵀ, where
  // F_j(y) = L Lᵀ and D_j is the linear part of F_j along dir (+∞ if dir is a recession
  // direction of every block; 0 if some F_j(y) is not positive definite).
  static double MaxStep(const LmiBarrier& barrier, const Eigen::VectorXd& y,
                        const Eigen::VectorXd& dir) {
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(y.size());
    double step = std::numeric_limits<double>::infinity();
    for (int j = 0; j < barrier.num_blocks(); ++j) {
      const Eigen::MatrixXd f = barrier.BlockValue(j, y);
      Eigen::LLT<Eigen::MatrixXd> llt(f);
      if (llt.info() != Eigen::Success) return 0.0;
      Eigen::MatrixXd m = barrier.BlockValue(j, dir) - barrier.BlockValue(j, zero);
      llt.matrixL().solveInPlace(m);
      llt.matrixL().solveInPlace(m.transpose());
      m = 0.5 * (m + m.transpose()).eval();
      const double lambda = MinEigenvalue(m);
      if (lambda < 0.0) step = std::min(step, -1.0 / lambda);
    }
    return step;
  }

  // t minimising ‖t c + ∇φ‖ in the H⁻¹ norm (the best-centred t for x), kept positive.
  double InitialT(LmiBarrier& barrier, const Eigen::VectorXd& c, const Eigen::VectorXd& x,
                  double nu) const {
    const double fallback = nu / std::max(1.0, std::abs(c.dot(x)));
    double phi = 0.0;
    Eigen::VectorXd g, hc;
    internal::HessianFactorization system(settings_.linear_solver);  // freed on return
    if (system.UsesSparse(barrier)) {
      if (!system.Evaluate(barrier, x, &phi, &g)) return fallback;
      if (!system.FactorizeAndSolve(c, &hc)) return fallback;
    } else {
      Eigen::MatrixXd H;
      if (!barrier.Evaluate(x, 0.0, &phi, &g, &H)) return fallback;
      Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(H);
      if (ldlt.info() != Eigen::Success) return fallback;
      hc = ldlt.solve(c);
    }
    const double denom = c.dot(hc);
    const double t = -g.dot(hc) / denom;
    if (!std::isfinite(t) || t <= 0.0) return fallback;
    return std::max(t, 1e-3 * fallback);
  }

  CenteringSolver& centering_;
  const SdpOptions& options_;
  const BarrierSettings& settings_;
  Clock::time_point start_;
  int* iterations_used_;
  Eigen::VectorXd g_;  // predictor workspace
  // Predictor fallback when the centring cannot give its Newton system: dense or CHOLMOD.
  internal::HessianFactorization system_;
};

// Dual matrices at the (approximate) centre x for parameter t. The Newton step d of
// t·cᵀx + φ at x gives Z_j = (S_j − S_j L_j(d) S_j)/t, which satisfies tr(L_ij Z_j) = c_i up to
// linear algebra and is positive definite when the Newton decrement is below 1; if it is not
// (or the system cannot be solved), Z_j = S_j/t is used instead.
void FillCertificate(LmiBarrier& barrier, const Eigen::VectorXd& c, double t,
                     const NewtonLinearSolver& linear_solver, SdpResult* result) {
  const int m = barrier.num_vars();
  const Eigen::VectorXd& x = result->x;
  result->objective = c.dot(x);
  result->duality_gap = barrier.barrier_parameter() / t;
  double phi = 0.0;
  Eigen::VectorXd g;
  internal::HessianFactorization system(linear_solver);
  result->Z.clear();
  if (!system.Evaluate(barrier, x, &phi, &g)) {
    result->dual_objective = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const int nb = barrier.num_blocks();
  std::vector<Eigen::MatrixXd> S(static_cast<size_t>(nb));
  for (int j = 0; j < nb; ++j) S[j] = barrier.inverse(j);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m);
  std::vector<Eigen::MatrixXd> offset(static_cast<size_t>(nb));
  for (int j = 0; j < nb; ++j) offset[j] = barrier.BlockValue(j, zero);

  bool corrected = false;
  g.noalias() += t * c;
  Eigen::VectorXd d;
  if (system.FactorizeAndSolve(-g, &d)) {
    {
      corrected = true;
      for (int j = 0; j < nb && corrected; ++j) {
        const Eigen::MatrixXd linear = barrier.BlockValue(j, d) - offset[j];
        Eigen::MatrixXd z = (S[j] - S[j] * linear * S[j]) / t;
        z = 0.5 * (z + z.transpose());
        // Negative beyond rounding (control6: −6e-15 with ‖Z‖ = 0.8 is rounding).
        if (MinEigenvalue(z) < -1e-12 * z.norm()) corrected = false;
        result->Z.push_back(std::move(z));
      }
    }
  }
  if (corrected) {
    // Late on the path the Newton system is ill-conditioned and d may be inaccurate: keep the
    // corrected Z only if it satisfies tr(L_i Z) = c_i better than S/t does.
    std::vector<Eigen::MatrixXd> plain(static_cast<size_t>(nb));
    for (int j = 0; j < nb; ++j) plain[j] = S[j] / t;
    Eigen::VectorXd r_corrected, r_plain;
    barrier.Adjoint(result->Z, &r_corrected);
    barrier.Adjoint(plain, &r_plain);
    if ((r_corrected - c).norm() > (r_plain - c).norm()) corrected = false;
  }
  if (!corrected) {
    result->Z.clear();
    for (int j = 0; j < nb; ++j) result->Z.push_back(S[j] / t);
  }
  double dual = 0.0, f0_norm2 = 0.0, z_min = std::numeric_limits<double>::infinity();
  double f_min = std::numeric_limits<double>::infinity();
  for (int j = 0; j < nb; ++j) {
    dual -= offset[j].cwiseProduct(result->Z[j]).sum();
    f0_norm2 += offset[j].squaredNorm();
    z_min = std::min(z_min, MinEigenvalue(result->Z[j]));
    f_min = std::min(f_min, MinEigenvalue(barrier.BlockValue(j, x)));
  }
  result->dual_objective = dual;
  if (corrected) result->duality_gap = result->objective - dual;
  Eigen::VectorXd residual;
  barrier.Adjoint(result->Z, &residual);
  residual -= c;
  const double c_norm = c.norm();
  result->errors.primal_infeasibility = residual.norm() / (1.0 + c_norm);
  result->errors.primal_cone = std::max(0.0, -z_min) / (1.0 + c_norm);
  result->errors.dual_infeasibility = std::max(0.0, -f_min) / (1.0 + std::sqrt(f0_norm2));
  result->errors.gap =
      std::abs(result->objective - dual) / (1.0 + std::abs(result->objective) + std::abs(dual));
}

// The LMIs relaxed by a constant ε: F_j(x) + ε·I. Used when the LMIs have no strictly feasible
// point (phase I optimum s* = 0 within tolerance): the barrier method then solves the relaxed
// problem, whose solution violates F(x) ⪰ 0 by at most ε.
class RelaxedLmiBarrier final : public LmiBarrier {
 public:
  RelaxedLmiBarrier(LmiBarrier* base, double epsilon) : base_(base), epsilon_(epsilon) {
    set_threads(base->threads());
  }
  int num_vars() const override { return base_->num_vars(); }
  int num_blocks() const override { return base_->num_blocks(); }
  int block_dim(int j) const override { return base_->block_dim(j); }
  int barrier_parameter() const override { return base_->barrier_parameter(); }
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    Eigen::MatrixXd value = base_->BlockValue(j, x);
    value.diagonal().array() += epsilon_;
    return value;
  }
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) override {
    return base_->Evaluate(x, shift + epsilon_, value, gradient, hessian);
  }
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override { return base_->inverse(j); }
  void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const override {
    base_->Adjoint(W, out);
  }
  int64_t HessianNonzeros() override { return base_->HessianNonzeros(); }
  const Eigen::SparseMatrix<double>* HessianPattern() override { return base_->HessianPattern(); }
  bool EvaluateSparse(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                      Eigen::VectorXd* gradient, Eigen::SparseMatrix<double>* hessian) override {
    return base_->EvaluateSparse(x, shift + epsilon_, value, gradient, hessian);
  }

 private:
  LmiBarrier* base_;
  double epsilon_;
};

// The objective ran off: cᵀx fell by 1e6·(1 + |cᵀx0|) below the start of phase II (growth of ‖x‖
// alone is no evidence: the feasible sets of hinf* are unbounded in directions with cᵀd = 0).
bool RanOff(const Eigen::VectorXd& c, const Eigen::VectorXd& start, const Eigen::VectorXd& x) {
  return c.dot(x) < c.dot(start) - 1e6 * (1.0 + std::abs(c.dot(start)));
}

}  // namespace

SdpResult SolveBarrier(LmiBarrier& barrier, const Eigen::VectorXd& c, CenteringSolver& centering,
                       const SdpOptions& options, const BarrierSettings& settings) {
  const Clock::time_point start = Clock::now();
  SdpResult result;
  result.backend = centering.name();
  result.details["method"] = "barrier";
  result.details["centring"] = centering.name();
  const int m = barrier.num_vars();
  if (c.size() != m) {
    result.status = SdpStatus::kInvalidProblem;
    result.message =
        "objective has " + std::to_string(c.size()) + " entries, expected " + std::to_string(m);
    return result;
  }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
  if (options.warm_start != nullptr) {
    if (options.warm_start->size() != m) {
      result.status = SdpStatus::kInvalidProblem;
      result.message = "warm start has " + std::to_string(options.warm_start->size()) +
                       " entries, expected " + std::to_string(m);
      return result;
    }
    x = *options.warm_start;
  }
  int iterations = 0;
  auto finish = [&](SdpStatus status, const std::string& message, const std::string& backend) {
    result.status = status;
    result.message = message;
    result.backend_status = backend;
    result.iterations = iterations;
    return result;
  };
  const auto limit_status = [](PathResult::Status status) {
    return status == PathResult::Status::kTimeLimit ? SdpStatus::kTimeLimit
                                                    : SdpStatus::kIterationLimit;
  };

  // Phase I: minimise s subject to F_j(x) + s·I ≻ 0, stopping at the first s < 0.
  double phi = 0.0;
  double relaxation = 0.0;  // ε > 0 when the LMIs have no strictly feasible point
  std::string relaxation_note;
  const bool phase1_ran = !barrier.Evaluate(x, 0.0, &phi, nullptr, nullptr);
  if (phase1_ran) {
    const double lambda = MinEigenvalueOfBlocks(barrier, x);
    if (!std::isfinite(lambda)) {
      return finish(SdpStatus::kInvalidProblem, "F(x0) is not finite", "");
    }
    ShiftedLmiBarrier shifted(&barrier, x,
                              settings.phase1_box * (1.0 + x.lpNorm<Eigen::Infinity>()));
    shifted.set_threads(barrier.threads());
    Eigen::VectorXd y(m + 1);
    y.head(m) = x;
    y(m) = -lambda + 1.0 + 0.1 * std::abs(lambda);
    Eigen::VectorXd c1 = Eigen::VectorXd::Zero(m + 1);
    c1(m) = 1.0;
    SdpOptions phase1_options = options;
    phase1_options.tolerance = settings.infeasibility_tolerance;
    PathFollower phase1(centering, phase1_options, settings, start, &iterations);
    // Stop at a centred point with s < 0, or inside a centring once s < −margin (phase I can
    // be unbounded below; either way the point is well inside the feasible set).
    const double margin = 0.1 * (1.0 + std::abs(y(m)));
    const auto stop = [m](const Eigen::VectorXd& z) { return z(m) < 0.0; };
    const auto stop_inside = [m, margin](const Eigen::VectorXd& z) { return z(m) < -margin; };
    PathResult p1;
    const double w = settings.phase1_objective_weight;
    if (w > 0.0 && c.norm() > 0.0) {
      // First try min s + w·cᵀx/‖c‖ on a small budget: its central path stays near the
      // objective's instead of running off towards the (box-limited) analytic centre, so
      // phase II starts close to its own central path. If it does not reach s < 0 (the
      // weighted optimum may have s > 0), phase I proper continues from where it ended (a
      // strictly feasible point of the phase-I barrier), or from the start if it failed.
      Eigen::VectorXd c1w = c1;
      c1w.head(m) = (w / c.norm()) * c;
      const Eigen::VectorXd y0 = y;
      SdpOptions weighted_options = phase1_options;
      weighted_options.max_iterations =
          std::min(options.max_iterations, iterations + settings.phase1_weighted_budget);
      PathFollower weighted(centering, weighted_options, settings, start, &iterations);
      p1 = weighted.Run(shifted, c1w, &y, "phase1", stop, stop_inside);
      if (p1.status != PathResult::Status::kStopped &&
          p1.status != PathResult::Status::kCancelled &&
          p1.status != PathResult::Status::kTimeLimit) {
        double phi1 = 0.0;
        if (p1.status == PathResult::Status::kUnbounded ||
            !shifted.Evaluate(y, 0.0, &phi1, nullptr, nullptr)) {
          y = y0;
        }
        p1 = phase1.Run(shifted, c1, &y, "phase1", stop, stop_inside);
      }
    } else {
      p1 = phase1.Run(shifted, c1, &y, "phase1", stop, stop_inside);
    }
    result.details["phase1_iterations"] = std::to_string(iterations);
    if (p1.status == PathResult::Status::kCancelled) {
      return finish(SdpStatus::kCancelled, p1.message, p1.backend_status);
    }
    if (p1.status != PathResult::Status::kStopped) {
      // Lower bound on the phase-I optimum: s − ν/t (a dual certificate at the centre).
      const double s = y(m);
      const double bound = s - shifted.barrier_parameter() / std::max(p1.t, 1e-300);
      result.x = y.head(m);
      std::ostringstream msg;
      msg.precision(6);
      if (p1.status == PathResult::Status::kConverged && bound > 0.0) {
        msg << "infeasible: phase I proves min s subject to F(x) + s·I ⪰ 0 is ≥ " << bound
            << " > 0";
        result.x.resize(0);
        result.objective = std::numeric_limits<double>::infinity();
        return finish(SdpStatus::kInfeasible, msg.str(), p1.backend_status);
      }
      if (p1.status == PathResult::Status::kConverged ||
          p1.status == PathResult::Status::kUnbounded) {
        // min s = 0 within tolerance: the LMIs are feasible at most on the boundary (no
        // interior), or infeasible by less than the tolerance. The barrier method cannot reach
        // such points; it solves the problem relaxed by ε > s instead, and says so.
        relaxation = 2.0 * std::max(s, settings.infeasibility_tolerance);
        msg << "the LMIs have no strictly feasible point (phase I: min s subject to "
               "F(x) + s·I ⪰ 0 lies in ["
            << bound << ", " << s
            << "]); solved the relaxation F(x) + ε·I ⪰ 0 with ε = " << relaxation
            << ": x may violate F(x) ⪰ 0 by up to ε";
        relaxation_note = msg.str();
      } else if (p1.status == PathResult::Status::kIterationLimit ||
                 p1.status == PathResult::Status::kTimeLimit) {
        msg << "phase I stopped (s = " << s << "): " << p1.message;
        result.x.resize(0);
        return finish(limit_status(p1.status), msg.str(), p1.backend_status);
      } else {
        msg << "phase I failed (s = " << s << "): " << p1.message;
        result.x.resize(0);
        return finish(SdpStatus::kNumericalError, msg.str(), p1.backend_status);
      }
    }
    x = y.head(m);
    if (relaxation == 0.0 && !barrier.Evaluate(x, 0.0, &phi, nullptr, nullptr)) {
      return finish(SdpStatus::kNumericalError, "phase I point is not strictly feasible", "");
    }
  }

  // Phase II (on the relaxed LMIs if they have no interior).
  RelaxedLmiBarrier relaxed(&barrier, relaxation);
  LmiBarrier& lmi = relaxation > 0.0 ? static_cast<LmiBarrier&>(relaxed) : barrier;
  if (relaxation > 0.0 && !lmi.Evaluate(x, 0.0, &phi, nullptr, nullptr)) {
    return finish(SdpStatus::kNumericalError,
                  relaxation_note + "; the phase I point is not strictly feasible for it", "");
  }
  const Eigen::VectorXd x_start = x;
  PathFollower follower(centering, options, settings, start, &iterations);
  const PathResult p2 =
      follower.Run(lmi, c, &x, "barrier", nullptr, nullptr, phase1_ran ? 0.0 : settings.initial_t);
  result.x = x;
  const auto note = [&relaxation_note](const std::string& message) {
    if (relaxation_note.empty()) return message;
    return message.empty() ? relaxation_note : relaxation_note + "; " + message;
  };
  if (p2.status == PathResult::Status::kUnbounded) {
    result.objective = c.dot(x);
    return finish(SdpStatus::kUnbounded, p2.message, p2.backend_status);
  }
  if (p2.status == PathResult::Status::kCancelled) {
    return finish(SdpStatus::kCancelled, p2.message, p2.backend_status);
  }
  if (p2.t > 0.0) FillCertificate(lmi, c, p2.t, settings.linear_solver, &result);
  if (relaxation > 0.0 && x.size() == m) {
    // DIMACS measures of the original LMIs, which x may violate by up to ε.
    double f0_norm2 = 0.0;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m);
    for (int j = 0; j < barrier.num_blocks(); ++j) {
      f0_norm2 += barrier.BlockValue(j, zero).squaredNorm();
    }
    result.errors.dual_infeasibility =
        std::max(0.0, -MinEigenvalueOfBlocks(barrier, x)) / (1.0 + std::sqrt(f0_norm2));
    result.details["relaxation"] = std::to_string(relaxation);
  }
  const bool certified = result.errors.primal_infeasibility <= 1e-3;
  if (p2.status == PathResult::Status::kConverged && certified) {
    return relaxation > 0.0 ? finish(SdpStatus::kInaccurate, relaxation_note, p2.backend_status)
                            : finish(SdpStatus::kOptimal, "", p2.backend_status);
  }
  // Not converged, or converged without a dual certificate (tr(L_i Z) = c_i fails). A
  // direction of the lineality space with cᵀd < 0 proves unboundedness (x is strictly
  // feasible), so do iterates that ran off along a recession direction (the stopping rule is
  // relative to |cᵀx|, which then grows without bound: a "converged" run is no evidence).
  if (const Eigen::VectorXd d = LinealityDirection(lmi, c, x); d.size() == m) {
    result.objective = c.dot(x);
    std::ostringstream msg;
    msg.precision(3);
    msg << "unbounded: the LMIs do not change along a direction d with cᵀd = " << c.dot(d)
        << " < 0 (Σ d_i F_i = 0), and x is strictly feasible";
    return finish(SdpStatus::kUnbounded, msg.str(), p2.backend_status);
  }
  if (RanOff(c, x_start, x)) {
    if (IsRecessionDirection(lmi, c, x - x_start)) {
      result.objective = c.dot(x);
      return finish(SdpStatus::kUnbounded,
                    "unbounded: the iterates ran off along a direction d with cᵀd < 0 and "
                    "Σ d_i F_i ⪰ 0",
                    p2.backend_status);
    }
    return finish(
        p2.status == PathResult::Status::kConverged ? SdpStatus::kNumericalError
        : p2.status == PathResult::Status::kFailed  ? SdpStatus::kNumericalError
                                                    : limit_status(p2.status),
        note("the iterates ran off (cᵀx = " + std::to_string(c.dot(x)) +
             ") without a recession certificate" + (p2.message.empty() ? "" : ": " + p2.message)),
        p2.backend_status);
  }
  if (p2.status == PathResult::Status::kConverged) {
    return finish(SdpStatus::kInaccurate,
                  note("gap target reached but the dual certificate is inaccurate "
                       "(ill-conditioned Newton system): ‖A*(Z) − c‖/(1+‖c‖) = " +
                       std::to_string(result.errors.primal_infeasibility)),
                  p2.backend_status);
  }
  // Failure late on the path (gap already small) is reduced accuracy, not an error.
  const double rel_gap = result.duality_gap / std::max(1.0, std::abs(result.objective));
  if (p2.t > 0.0 && rel_gap <= 1e-4) {
    return finish(SdpStatus::kInaccurate, note(p2.message), p2.backend_status);
  }
  const SdpStatus failed = p2.status == PathResult::Status::kFailed ? SdpStatus::kNumericalError
                                                                    : limit_status(p2.status);
  return finish(failed, note(p2.message), p2.backend_status);
}

}  // namespace gyrosyn::solvers
