// Damped Newton centring for the barrier method: minimise t·cᵀx + φ(x).
//
// The Newton system H d = −(t·c + ∇φ) is solved densely (Eigen LLT) or, when the barrier reports
// a sparse Hessian structure and NewtonLinearSolver says so, by CHOLMOD: the structure is
// analysed (fill-reducing ordering, symbolic factor) once per barrier and only the numeric
// factorisation is repeated per Newton iteration; H is then never stored densely.
#include <cmath>
#include <limits>
#include <stdexcept>

#include "barrier_internal.h"
#include "gyrosyn/solvers/barrier.h"

namespace gyrosyn::solvers {
namespace {

class NewtonCentering final : public CenteringSolver {
 public:
  explicit NewtonCentering(const NewtonLinearSolver& linear_solver) : system_(linear_solver) {}

  std::string name() const override { return "newton"; }

  CenteringResult Center(LmiBarrier& barrier, const Eigen::VectorXd& c, double t,
                         double decrement_tolerance, int max_iterations, Eigen::VectorXd* x,
                         const std::function<bool(const Eigen::VectorXd&)>& stop) override {
    CenteringResult result;
    const double x0_norm = x->lpNorm<Eigen::Infinity>();
    double phi = 0.0;
    system_valid_ = false;
    for (int it = 0; it < max_iterations; ++it) {
      const bool inside = system_.Evaluate(barrier, *x, &phi, &g_);
      result.backend_status = system_.status();
      if (!inside) {
        result.status = CenteringResult::Status::kFailed;
        result.message = "centring started outside the cone";
        return result;
      }
      g_.noalias() += t * c;
      if (!system_.FactorizeAndSolve(-g_, &d_)) {
        result.status = CenteringResult::Status::kFailed;
        result.message = "Newton system could not be factorised";
        return result;
      }
      const double slope = g_.dot(d_);  // = −λ²
      const double decrement = std::sqrt(std::abs(slope));
      result.decrement = decrement;
      if (!std::isfinite(decrement)) {
        result.status = CenteringResult::Status::kFailed;
        result.message = "Newton decrement is not finite";
        return result;
      }
      // Numerical stagnation (late on the path the Hessian is ill-conditioned and the computed
      // decrement stops falling): after kStagnationSteps steps, a point with λ < 0.9 is
      // accepted (λ < 1 still makes the corrected dual Z feasible; the driver checks it).
      const bool stagnated = it >= kStagnationSteps && decrement < 0.9;
      if (decrement <= decrement_tolerance || stagnated) {
        result.status = CenteringResult::Status::kCentered;
        system_valid_ = true;  // system_'s factorisation and d_ belong to the returned *x
        return result;
      }
      // Backtracking (Armijo) on f(x + αd) − f(x) = α t cᵀd + φ(x + αd) − φ(x), computed as a
      // difference of small numbers (t·cᵀx itself is huge at the end of the path).
      const double cd = t * c.dot(d_);
      double alpha = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < 60; ++ls, alpha *= 0.5) {
        trial_ = *x + alpha * d_;
        double phi_trial = 0.0;
        if (!barrier.Evaluate(trial_, 0.0, &phi_trial, nullptr, nullptr)) continue;
        const double change = alpha * cd + (phi_trial - phi);
        // In the quadratic region accept any feasible step: the change is below rounding.
        if (change <= 0.25 * alpha * slope ||
            (decrement < 1e-3 && change <= 1e-12 * std::abs(phi))) {
          accepted = true;
          break;
        }
      }
      ++result.iterations;
      if (!accepted) {
        result.status = CenteringResult::Status::kFailed;
        result.message = "line search failed";
        return result;
      }
      x->swap(trial_);
      if (stop && stop(*x)) {
        result.status = CenteringResult::Status::kStopped;
        return result;
      }
      if (x->lpNorm<Eigen::Infinity>() > 1e12 * (1.0 + x0_norm)) {
        result.status = CenteringResult::Status::kDiverging;
        result.message = "iterates diverge (|x| grew by 1e12)";
        return result;
      }
    }
    result.status = CenteringResult::Status::kFailed;
    result.message = "centring iteration limit reached";
    return result;
  }

  bool LastNewtonSystem(const Eigen::VectorXd& c, Eigen::VectorXd* step,
                        Eigen::VectorXd* tangent) override {
    if (!system_valid_ || c.size() != d_.size()) return false;
    *step = d_;
    return system_.Solve(c, tangent);
  }

 private:
  static constexpr int kStagnationSteps = 6;
  bool system_valid_ = false;
  internal::HessianFactorization system_;
  Eigen::VectorXd g_, d_, trial_;
};

}  // namespace

NewtonLinearSolver::Kind ParseNewtonLinearSolver(const std::string& name, const std::string& what) {
  if (name == "auto") return NewtonLinearSolver::Kind::kAuto;
  if (name == "dense") return NewtonLinearSolver::Kind::kDense;
  if (name == "sparse") return NewtonLinearSolver::Kind::kSparse;
  throw std::invalid_argument(what + ": '" + name + "' is not one of auto, dense, sparse");
}

std::unique_ptr<CenteringSolver> MakeNewtonCentering() {
  return std::make_unique<NewtonCentering>(NewtonLinearSolver{});
}

std::unique_ptr<CenteringSolver> MakeNewtonCentering(const NewtonLinearSolver& linear_solver) {
  return std::make_unique<NewtonCentering>(linear_solver);
}

}  // namespace gyrosyn::solvers
