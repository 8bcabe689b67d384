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

// Outcome of one path-following run (phase I or phase II).
struct PathResult {
  enum class Status { kConverged, kStopped, kUnbounded, kFailed, kLimit, kCancelled };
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
        iterations_used_(iterations_used) {}

  // Follows the central path of t·cᵀx + φ from the strictly feasible *x.
  PathResult Run(LmiBarrier& barrier, const Eigen::VectorXd& c, Eigen::VectorXd* x,
                 const std::string& phase, const std::function<bool(const Eigen::VectorXd&)>& stop,
                 const std::function<bool(const Eigen::VectorXd&)>& stop_inside = nullptr) {
    PathResult out;
    const double nu = barrier.barrier_parameter();
    const double eps = options_.tolerance;
    double t = InitialT(barrier, c, *x, nu);
    double mu = settings_.initial_mu;
    int outer = 0;
    double t_centred = 0.0;  // t of the last successful centring, and its centre
    Eigen::VectorXd x_centred;
    bool last = false;
    int failures = 0;  // centrings that failed (each followed by a shorter step in t)
    while (true) {
      if (options_.cancel && options_.cancel->load()) {
        out.status = PathResult::Status::kCancelled;
        out.message = "cancelled";
        return out;
      }
      if (options_.time_limit > 0.0 &&
          std::chrono::duration<double>(Clock::now() - start_).count() > options_.time_limit) {
        out.status = PathResult::Status::kLimit;
        out.message = "time limit reached";
        return out;
      }
      const int budget = options_.max_iterations - *iterations_used_;
      if (budget <= 0) {
        if (t_centred > 0.0) {
          *x = x_centred;
          out.t = t_centred;
        }
        out.status = PathResult::Status::kLimit;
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
        options_.progress({phase, *iterations_used_, c.dot(*x), nu / t});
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
          // Step back to the last centre and take a shorter step in t; give up (keeping the
          // last centre, a usable if inaccurate point) when the step becomes negligible.
          if (t_centred > 0.0 && t / t_centred > 1.05 && ++failures <= 3) {
            *x = x_centred;
            mu = std::max(std::sqrt(t / t_centred), 1.02);
            t = t_centred * mu;
            last = false;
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
      t = last ? t * 2.0 : std::min(t * mu, t_final * (1.0 + 1e-3));
    }
  }

 private:
  // t minimising ‖t c + ∇φ‖ in the H⁻¹ norm (the best-centred t for x), kept positive.
  double InitialT(LmiBarrier& barrier, const Eigen::VectorXd& c, const Eigen::VectorXd& x,
                  double nu) const {
    const double fallback = nu / std::max(1.0, std::abs(c.dot(x)));
    double phi = 0.0;
    Eigen::VectorXd g;
    Eigen::MatrixXd H;
    if (!barrier.Evaluate(x, 0.0, &phi, &g, &H)) return fallback;
    Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(H);
    if (ldlt.info() != Eigen::Success) return fallback;
    const Eigen::VectorXd hc = ldlt.solve(c);
    const double denom = c.dot(hc);
    const double t = -g.dot(hc) / denom;
    if (!std::isfinite(t) || t <= 0.0) return fallback;
    return std::max(t, 1e-3 * fallback);
  }

  // d is a recession direction of the feasible set with cᵀd < 0: the linear part of every
  // block along d is positive semidefinite.
  static bool IsRecessionDirection(const LmiBarrier& barrier, const Eigen::VectorXd& c,
                                   const Eigen::VectorXd& d) {
    const double norm = d.norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) return false;
    const Eigen::VectorXd unit = d / norm;
    if (!(c.dot(unit) < 0.0)) return false;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(d.size());
    for (int j = 0; j < barrier.num_blocks(); ++j) {
      const Eigen::MatrixXd linear = barrier.BlockValue(j, unit) - barrier.BlockValue(j, zero);
      const double size = std::max(1.0, linear.norm());
      if (MinEigenvalue(linear) < -1e-7 * size) return false;
    }
    return true;
  }

  CenteringSolver& centering_;
  const SdpOptions& options_;
  const BarrierSettings& settings_;
  Clock::time_point start_;
  int* iterations_used_;
};

// Dual matrices at the (approximate) centre x for parameter t. The Newton step d of
// t·cᵀx + φ at x gives Z_j = (S_j − S_j L_j(d) S_j)/t, which satisfies tr(L_ij Z_j) = c_i up to
// linear algebra and is positive definite when the Newton decrement is below 1; if it is not
// (or the system cannot be solved), Z_j = S_j/t is used instead.
void FillCertificate(LmiBarrier& barrier, const Eigen::VectorXd& c, double t, SdpResult* result) {
  const int m = barrier.num_vars();
  const Eigen::VectorXd& x = result->x;
  result->objective = c.dot(x);
  result->duality_gap = barrier.barrier_parameter() / t;
  double phi = 0.0;
  Eigen::VectorXd g;
  Eigen::MatrixXd H;
  result->Z.clear();
  if (!barrier.Evaluate(x, 0.0, &phi, &g, &H)) {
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
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt;
  Eigen::VectorXd d;
  if (internal::SolveEquilibrated(&H, -g, &d, &llt)) {
    {
      corrected = true;
      for (int j = 0; j < nb && corrected; ++j) {
        const Eigen::MatrixXd linear = barrier.BlockValue(j, d) - offset[j];
        Eigen::MatrixXd z = (S[j] - S[j] * linear * S[j]) / t;
        z = 0.5 * (z + z.transpose());
        if (MinEigenvalue(z) < 0.0) corrected = false;
        result->Z.push_back(std::move(z));
      }
    }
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

}  // namespace

SdpResult SolveBarrier(LmiBarrier& barrier, const Eigen::VectorXd& c, CenteringSolver& centering,
                       const SdpOptions& options, const BarrierSettings& settings) {
  const Clock::time_point start = Clock::now();
  SdpResult result;
  result.backend = centering.name();
  const int m = barrier.num_vars();
  if (c.size() != m) {
    result.status = SdpStatus::kError;
    result.message =
        "objective has " + std::to_string(c.size()) + " entries, expected " + std::to_string(m);
    return result;
  }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
  if (options.warm_start != nullptr) {
    if (options.warm_start->size() != m) {
      result.status = SdpStatus::kError;
      result.message = "warm start has " + std::to_string(options.warm_start->size()) +
                       " entries, expected " + std::to_string(m);
      return result;
    }
    x = *options.warm_start;
  }
  int iterations = 0;
  PathFollower follower(centering, options, settings, start, &iterations);
  auto finish = [&](SdpStatus status, const std::string& message, const std::string& backend) {
    result.status = status;
    result.message = message;
    result.backend_status = backend;
    result.iterations = iterations;
    return result;
  };

  // Phase I: minimise s subject to F_j(x) + s·I ≻ 0, stopping at the first s < 0.
  double phi = 0.0;
  if (!barrier.Evaluate(x, 0.0, &phi, nullptr, nullptr)) {
    const double lambda = MinEigenvalueOfBlocks(barrier, x);
    if (!std::isfinite(lambda)) {
      return finish(SdpStatus::kError, "F(x0) is not finite", "");
    }
    ShiftedLmiBarrier shifted(&barrier, x,
                              settings.phase1_box * (1.0 + x.lpNorm<Eigen::Infinity>()));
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
    const PathResult p1 = phase1.Run(
        shifted, c1, &y, "phase1", [m](const Eigen::VectorXd& z) { return z(m) < 0.0; },
        [m, margin](const Eigen::VectorXd& z) { return z(m) < -margin; });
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
        return finish(SdpStatus::kInfeasible, msg.str(), p1.backend_status);
      }
      if (p1.status == PathResult::Status::kConverged ||
          p1.status == PathResult::Status::kUnbounded) {
        msg << "no strictly feasible point: phase I optimum s* ∈ [" << bound << ", " << s
            << "] is zero within tolerance (the LMIs are feasible at most on the boundary)";
        return finish(SdpStatus::kInfeasible, msg.str(), p1.backend_status);
      }
      msg << "phase I failed (s = " << s << "): " << p1.message;
      return finish(SdpStatus::kError, msg.str(), p1.backend_status);
    }
    x = y.head(m);
    if (!barrier.Evaluate(x, 0.0, &phi, nullptr, nullptr)) {
      return finish(SdpStatus::kError, "phase I point is not strictly feasible", "");
    }
  }

  // Phase II.
  const PathResult p2 = follower.Run(barrier, c, &x, "barrier", nullptr);
  result.x = x;
  if (p2.status == PathResult::Status::kUnbounded) {
    result.objective = c.dot(x);
    return finish(SdpStatus::kUnbounded, p2.message, p2.backend_status);
  }
  if (p2.t > 0.0) FillCertificate(barrier, c, p2.t, &result);
  switch (p2.status) {
    case PathResult::Status::kConverged:
      return finish(SdpStatus::kOptimal, "", p2.backend_status);
    case PathResult::Status::kCancelled:
      return finish(SdpStatus::kCancelled, p2.message, p2.backend_status);
    case PathResult::Status::kLimit:
    case PathResult::Status::kFailed: {
      // Failure late on the path (gap already small) is reduced accuracy, not an error.
      const double rel_gap = result.duality_gap / std::max(1.0, std::abs(result.objective));
      if (p2.t > 0.0 && rel_gap <= 1e-4) {
        return finish(SdpStatus::kInaccurate, p2.message, p2.backend_status);
      }
      return finish(SdpStatus::kError, p2.message, p2.backend_status);
    }
    default:
      return finish(SdpStatus::kError, p2.message, p2.backend_status);
  }
}

}  // namespace gyrosyn::solvers
