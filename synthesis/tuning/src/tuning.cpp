#include "gyrosyn/tuning/tuning.h"
#include "gyrosyn/model/blas_threads.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>
#include <thread>

#include <nlopt.hpp>

#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/simulation/run_up.h"
#include "gyrosyn/simulation/unbalance_response.h"

namespace gyrosyn::synthesis {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kFailedValue = 1e6;     // NLopt's value (and ĝ) for a failed evaluation
constexpr double kPenaltyWeight = 10.0;  // exact-penalty factor for the unconstrained algorithms
constexpr double kXtolAbs = 1e-3;        // stop when ln(weights) move less than this
constexpr double kDefaultSpan = 10.0;    // no bounds at all: [start/10, start·10]

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

double* WeightField(Weights* w, const std::string& name) {
  if (name == "displacement_ref") return &w->displacement_ref;
  if (name == "velocity_ref") return &w->velocity_ref;
  if (name == "current_ref") return &w->current_ref;
  assert(name == "sensor_noise");
  return &w->sensor_noise;
}

json NumberOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json WeightsToJson(const Weights& w) {
  return {{"displacement_ref", w.displacement_ref},
          {"velocity_ref", w.velocity_ref},
          {"current_ref", w.current_ref},
          {"sensor_noise", w.sensor_noise}};
}

std::string NloptResultName(nlopt::result r) {
  switch (r) {
    case nlopt::FAILURE:
      return "failure";
    case nlopt::INVALID_ARGS:
      return "invalid_args";
    case nlopt::OUT_OF_MEMORY:
      return "out_of_memory";
    case nlopt::ROUNDOFF_LIMITED:
      return "roundoff_limited";
    case nlopt::FORCED_STOP:
      return "forced_stop";
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval_reached";
    case nlopt::FTOL_REACHED:
      return "ftol_reached";
    case nlopt::XTOL_REACHED:
      return "xtol_reached";
    case nlopt::MAXEVAL_REACHED:
      return "maxeval_reached";
    case nlopt::MAXTIME_REACHED:
      return "maxtime_reached";
    default:
      return "unknown (" + std::to_string(static_cast<int>(r)) + ")";
  }
}

nlopt::algorithm NloptAlgorithm(TuningAlgorithm a) {
  switch (a) {
    case TuningAlgorithm::kBobyqa:
      return nlopt::LN_BOBYQA;
    case TuningAlgorithm::kCobyla:
      return nlopt::LN_COBYLA;
    case TuningAlgorithm::kSbplx:
      return nlopt::LN_SBPLX;
    case TuningAlgorithm::kNelderMead:
      return nlopt::LN_NELDERMEAD;
  }
  return nlopt::LN_BOBYQA;
}

// The frozen-speed responses at `speeds`, computed on up to `threads` threads; point i always
// lands in slot i, so the result does not depend on the thread count.
std::vector<UnbalanceResponsePoint> ResponseInParallel(const model::LpvPlant& full,
                                                       const Unbalance& unbalance,
                                                       const ObserverController& controller,
                                                       const std::vector<double>& speeds,
                                                       int threads) {
  std::vector<UnbalanceResponsePoint> points(speeds.size());
  const int n = static_cast<int>(speeds.size());
  const int workers = std::max(1, std::min(threads, n));
  auto work = [&](int first) {
    for (int i = first; i < n; i += workers) {
      points[i] = FrozenUnbalanceResponseAt(full, unbalance, controller, speeds[i]);
    }
  };
  if (workers == 1) {
    work(0);
    return points;
  }
  model::UseSingleThreadedBlas();
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
  return points;
}

int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace

std::vector<TunedWeight> TunedWeights(const JobSpec& job) {
  const bool defaults = !job.tuning.bounds.any();
  std::vector<TunedWeight> tuned;
  for (const TunableWeight& item : TunableWeights(job)) {
    if (defaults) {
      tuned.push_back(
          {item.name, item.start, item.start / kDefaultSpan, item.start * kDefaultSpan});
      continue;
    }
    if (!item.bounds) continue;
    const std::string key = std::string("tuning.") + item.name;
    if (!(item.bounds->lower > 0.0 && item.bounds->lower < item.bounds->upper)) {
      throw std::invalid_argument(job.Origin(key) + ": bounds must satisfy 0 < lower < upper");
    }
    if (item.start < item.bounds->lower || item.start > item.bounds->upper) {
      throw std::invalid_argument(job.Origin(key) + ": the start value weights." + item.name +
                                  " must lie inside the bounds");
    }
    tuned.push_back({item.name, item.start, item.bounds->lower, item.bounds->upper});
  }
  return tuned;
}

json TuningEvaluation::ToJson() const {
  return {{"index", index},
          {"weights", WeightsToJson(weights)},
          {"ok", ok},
          {"message", message},
          {"objective", NumberOrNull(objective)},
          {"gamma", NumberOrNull(gamma)},
          {"gamma_lower_bound", NumberOrNull(gamma_lower_bound)},
          {"gamma_ratio", NumberOrNull(gamma_ratio)},
          {"peak_displacement", NumberOrNull(peak_displacement)},
          {"peak_displacement_speed", NumberOrNull(peak_displacement_speed)},
          {"peak_current", NumberOrNull(peak_current)},
          {"max_real", NumberOrNull(max_real)},
          {"constraints",
           {{"stability", NumberOrNull(stability_constraint)},
            {"current", NumberOrNull(current_constraint)},
            {"sensitivity", NumberOrNull(sensitivity_constraint)}}},
          {"peak_sensitivity", NumberOrNull(peak_sensitivity)},
          {"feasible", feasible},
          {"value", NumberOrNull(value)},
          {"seconds", seconds}};
}

json TuningResult::ToJson() const {
  json tuned_json = json::array();
  for (const auto& t : tuned) {
    tuned_json.push_back(
        {{"name", t.name}, {"start", t.start}, {"lower", t.lower}, {"upper", t.upper}});
  }
  json hist = json::array();
  for (const auto& e : history) hist.push_back(e.ToJson());
  json j = {
      {"algorithm", synthesis::ToString(algorithm)},
      {"objective", synthesis::ToString(objective)},
      {"max_evals", max_evals},
      {"stability_margin", stability_margin},
      {"current_limit", current_limit},
      {"response_points", response_points},
      {"tuned", tuned_json},
      {"stop_reason", stop_reason},
      {"nlopt_result", nlopt_result},
      {"nlopt_calls", nlopt_calls},
      {"cache_hits", cache_hits},
      {"evaluations", static_cast<int>(history.size())},
      {"feasible", found_feasible()},
      {"start", history.empty() ? json(nullptr) : history.front().ToJson()},
      {"best", found_feasible() ? history[best].ToJson() : json(nullptr)},
      {"best_weights", found_feasible() ? WeightsToJson(history[best].weights) : json(nullptr)},
      {"confirmation", has_confirmation ? confirmation.ToJson() : json(nullptr)},
      {"history", hist},
      {"seconds", seconds}};
  return j;
}

TuningEvaluation EvaluateWeights(const JobSpec& job, const Weights& weights,
                                 TuningObjective objective, double stability_margin,
                                 double current_limit, int threads,
                                 const LyapunovSolution* warm_start, LyapunovSolution* solution_out,
                                 const std::atomic<bool>* cancel) {
  const auto t0 = Clock::now();
  TuningEvaluation e;
  e.weights = weights;
  JobSpec j = job;
  j.design.synthesis.weights = weights;
  SynthesisJobOptions options;
  options.warm_start = warm_start;
  options.cancel = cancel;
  SynthesisJobOutcome out;
  try {
    out = RunSynthesisJob(j, options);
  } catch (const std::invalid_argument&) {
    throw;  // bad input is the caller's problem, not an infeasible point
  } catch (const std::exception& ex) {
    out.status = Status::Failure(StatusCode::kNumericalError, ex.what());
  }
  if (!out.ok()) {
    e.message = out.status.message().empty() ? "synthesis failed" : out.status.message();
    e.seconds = Seconds(t0);
    return e;
  }
  if (solution_out != nullptr) *solution_out = out.synthesis.solution;
  e.gamma = out.table.gamma;
  e.gamma_lower_bound = out.table.gamma_lower_bound;
  e.gamma_ratio = e.gamma / e.gamma_lower_bound;

  double max_real = -std::numeric_limits<double>::infinity();
  for (const auto& pt : out.verification.points) max_real = std::max(max_real, pt.full_max_real);

  const ObserverController controller = GainScheduledController(out.table);
  const model::RotorModel rotor = model::AssembleRotor(out.rotor_spec);
  const Unbalance unbalance = RotorUnbalance(rotor);
  const std::vector<double> speeds = UniformSpeeds(0.0, out.full.pmax, job.tuning.response_points);
  const std::vector<UnbalanceResponsePoint> points =
      ResponseInParallel(out.full, unbalance, controller, speeds, threads);
  double peak_y = 0.0, peak_y_speed = 0.0, peak_u = 0.0;
  bool any_stable = false;
  for (const auto& pt : points) {
    max_real = std::max(max_real, pt.max_real);
    if (!pt.stable) continue;
    any_stable = true;
    const double y = pt.y_amplitude.size() ? pt.y_amplitude.maxCoeff() : 0.0;
    if (y > peak_y) {
      peak_y = y;
      peak_y_speed = pt.p;
    }
    if (pt.u_amplitude.size()) peak_u = std::max(peak_u, pt.u_amplitude.maxCoeff());
  }
  e.ok = true;
  e.max_real = max_real;
  e.stability_constraint = max_real + stability_margin;
  if (any_stable) {
    e.peak_displacement = peak_y;
    e.peak_displacement_speed = peak_y_speed;
    e.peak_current = peak_u;
    e.current_constraint = peak_u - current_limit;
  } else {
    e.message = "the frozen loop is unstable at every response speed";
  }
  e.objective = objective == TuningObjective::kGamma ? e.gamma_ratio : e.peak_displacement;
  if (out.table.iso_gs.checked) e.peak_sensitivity = out.table.iso_gs.peak;
  const double s_max = job.tuning.max_sensitivity;
  if (s_max > 0.0) {
    // An unstable loop (peak ∞) is as infeasible as it gets, but NLopt needs a finite number.
    e.sensitivity_constraint =
        std::isfinite(e.peak_sensitivity) ? e.peak_sensitivity - s_max : 1e3 * s_max;
  }
  e.feasible = any_stable && std::isfinite(e.objective) && e.stability_constraint <= 0.0 &&
               e.current_constraint <= 0.0 && (s_max == 0.0 || e.sensitivity_constraint <= 0.0);
  e.seconds = Seconds(t0);
  return e;
}

namespace {

// Per-call state of one tuning run: NLopt calls Objective/Constraint with a point x (log
// weights); every distinct x is evaluated once, in call order, warm-started from the previous.
class Tuner {
 public:
  Tuner(const JobSpec& job, const TuningOptions& options, TuningResult* result)
      : job_(job), options_(options), result_(result), threads_(ResolveThreads(options.threads)) {
    for (const auto& t : result->tuned) x0_.push_back(std::log(t.start));
  }

  // The weights at x: exp(x) clamped into the bounds, and exactly the start where x == x0.
  Weights WeightsAt(const std::vector<double>& x) const {
    Weights w = job_.design.synthesis.weights;
    for (size_t i = 0; i < x.size(); ++i) {
      const TunedWeight& t = result_->tuned[i];
      *WeightField(&w, t.name) =
          x[i] == x0_[i] ? t.start : std::clamp(std::exp(x[i]), t.lower, t.upper);
    }
    return w;
  }

  const TuningEvaluation& At(const std::vector<double>& x) {
    auto it = cache_.find(x);
    if (it != cache_.end()) {
      ++result_->cache_hits;
      return result_->history[it->second];
    }
    const bool first = result_->history.empty();
    const bool use_warm = has_warm_ && options_.warm_start;
    LyapunovSolution next;
    TuningEvaluation e = EvaluateWeights(
        job_, WeightsAt(x), result_->objective, result_->stability_margin, result_->current_limit,
        threads_, use_warm ? &warm_ : nullptr, &next, options_.cancel);
    if (!e.ok && use_warm && !Cancelled()) {
      // A warm start the solver could not use (e.g. centring failed from it) says nothing about
      // these weights: retry cold, deterministically, and keep the first message for the record.
      const std::string warm_message = e.message;
      const double warm_seconds = e.seconds;
      e = EvaluateWeights(job_, WeightsAt(x), result_->objective, result_->stability_margin,
                          result_->current_limit, threads_, nullptr, &next, options_.cancel);
      e.seconds += warm_seconds;
      const std::string note = "warm-started solve failed (" + warm_message + "), re-solved cold";
      e.message = e.message.empty() ? note : note + ": " + e.message;
    }
    if (e.ok) {
      warm_ = std::move(next);
      has_warm_ = true;
    }
    e.index = static_cast<int>(result_->history.size());
    if (first) f0_ = e.ok && std::isfinite(e.objective) && e.objective > 0.0 ? e.objective : 1.0;
    e.value = Value(e, /*penalised=*/result_->algorithm != TuningAlgorithm::kCobyla);
    if (e.feasible &&
        (result_->best < 0 || e.objective < result_->history[result_->best].objective)) {
      result_->best = e.index;
    }
    result_->history.push_back(std::move(e));
    cache_[x] = result_->history.size() - 1;
    const TuningEvaluation& stored = result_->history.back();
    if (options_.on_evaluation) {
      options_.on_evaluation(stored,
                             result_->best >= 0 ? &result_->history[result_->best] : nullptr);
    }
    return stored;
  }

  // Dimensionless constraints ĝ (≤ 0 feasible); kFailedValue when not computed.
  double StabilityScaled(const TuningEvaluation& e) const {
    if (!e.ok || !std::isfinite(e.stability_constraint)) return kFailedValue;
    return e.stability_constraint / std::max(result_->stability_margin, 1.0);
  }
  double CurrentScaled(const TuningEvaluation& e) const {
    if (!e.ok || !std::isfinite(e.current_constraint)) return kFailedValue;
    return e.current_constraint / result_->current_limit;
  }

  // Scaled by the limit; 0 (never binding) when there is no limit.
  double SensitivityScaled(const TuningEvaluation& e) const {
    if (job_.tuning.max_sensitivity == 0.0) return 0.0;
    if (!e.ok || !std::isfinite(e.sensitivity_constraint)) return kFailedValue;
    return e.sensitivity_constraint / job_.tuning.max_sensitivity;
  }

  double Value(const TuningEvaluation& e, bool penalised) const {
    if (!e.ok || !std::isfinite(e.objective)) return kFailedValue;
    double v = e.objective / f0_;
    if (penalised) {
      v += kPenaltyWeight * (std::max(0.0, StabilityScaled(e)) + std::max(0.0, CurrentScaled(e)) +
                             std::max(0.0, SensitivityScaled(e)));
    }
    return v;
  }

  bool Cancelled() const { return options_.cancel != nullptr && options_.cancel->load(); }

  const std::vector<double>& x0() const { return x0_; }
  std::string error;  ///< an exception caught inside an NLopt callback

 private:
  const JobSpec& job_;
  const TuningOptions& options_;
  TuningResult* result_;
  int threads_;
  std::vector<double> x0_;
  double f0_ = 1.0;
  std::map<std::vector<double>, size_t> cache_;
  LyapunovSolution warm_;
  bool has_warm_ = false;
};

struct CallbackData {
  Tuner* tuner;
  nlopt::opt* opt;
  int which;  // 0 objective, 1 stability, 2 current, 3 sensitivity
};

// NLopt callback: catches everything (an exception must not cross the C library).
double Callback(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  (void)grad;  // derivative-free algorithms only
  try {
    if (d->tuner->Cancelled()) {
      d->opt->force_stop();
      return kFailedValue;
    }
    const TuningEvaluation& e = d->tuner->At(x);
    switch (d->which) {
      case 0:
        return e.value;
      case 1:
        return d->tuner->StabilityScaled(e);
      case 3:
        return d->tuner->SensitivityScaled(e);
      default:
        return d->tuner->CurrentScaled(e);
    }
  } catch (const std::exception& ex) {
    d->tuner->error = ex.what();
  } catch (...) {
    d->tuner->error = "unknown exception";
  }
  d->opt->force_stop();
  return kFailedValue;
}

}  // namespace

TuningResult TuneWeights(const JobSpec& job, const TuningOptions& options) {
  const auto t0 = Clock::now();
  TuningResult result;
  job.Validate();
  const TuningSettings& settings = job.tuning;
  result.algorithm = settings.algorithm;
  result.objective = settings.objective;
  result.max_evals = settings.max_evals;
  result.stability_margin = settings.stability_margin;
  result.response_points = settings.response_points;
  result.tuned = TunedWeights(job);
  result.current_limit = settings.current_limit;
  if (result.current_limit == 0.0) {
    result.current_limit = model::LoadRotorSpecOrDefault(job.rotor).bias_current;
  }

  Tuner tuner(job, options, &result);
  // The start first, cold: the reference f0 and the first link of the warm-start chain.
  tuner.At(tuner.x0());

  const int n = static_cast<int>(result.tuned.size());
  if (settings.max_evals > 1 && n > 0 && !tuner.Cancelled()) {
    nlopt::opt opt(NloptAlgorithm(result.algorithm), static_cast<unsigned>(n));
    std::vector<double> lb(n), ub(n), step(n);
    for (int i = 0; i < n; ++i) {
      lb[i] = std::log(result.tuned[i].lower);
      ub[i] = std::log(result.tuned[i].upper);
      // Initial step: a quarter of the log range (NLopt keeps the steps inside the bounds).
      step[i] = 0.25 * (ub[i] - lb[i]);
    }
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_initial_step(step);
    opt.set_maxeval(settings.max_evals);
    opt.set_xtol_abs(kXtolAbs);
    CallbackData objective{&tuner, &opt, 0}, stability{&tuner, &opt, 1}, current{&tuner, &opt, 2},
        sensitivity{&tuner, &opt, 3};
    opt.set_min_objective(Callback, &objective);
    if (result.algorithm == TuningAlgorithm::kCobyla) {
      opt.add_inequality_constraint(Callback, &stability, 0.0);
      opt.add_inequality_constraint(Callback, &current, 0.0);
      if (settings.max_sensitivity > 0.0) {
        opt.add_inequality_constraint(Callback, &sensitivity, 0.0);
      }
    }
    // NLopt counts every objective call; count them ourselves as well (cache hits included).
    std::vector<double> x = tuner.x0();
    double fx = 0.0;
    nlopt::result r = nlopt::FAILURE;
    try {
      r = opt.optimize(x, fx);
    } catch (const std::exception&) {
      // NLopt's C++ API throws for negative results (roundoff_limited, forced_stop, …); the code
      // is still available below.
    }
    r = opt.last_optimize_result();
    result.nlopt_result = static_cast<int>(r);
    result.nlopt_calls = opt.get_numevals();
    result.stop_reason = NloptResultName(r);
    if (tuner.Cancelled()) result.stop_reason = "cancelled";
    if (!tuner.error.empty()) result.stop_reason = "error: " + tuner.error;
  } else {
    result.nlopt_calls = 0;
    result.stop_reason = tuner.Cancelled() ? "cancelled"
                         : n == 0          ? "no weights to tune"
                                           : "maxeval_reached";
  }

  result.tuned_job = job;
  if (result.found_feasible()) {
    result.tuned_job.design.synthesis.weights = result.history[result.best].weights;
    if (options.confirm && !tuner.Cancelled()) {
      result.confirmation = EvaluateWeights(
          job, result.tuned_job.design.synthesis.weights, result.objective, result.stability_margin,
          result.current_limit, ResolveThreads(options.threads), nullptr, nullptr, options.cancel);
      result.confirmation.index = -1;
      result.has_confirmation = true;
    }
  }
  result.seconds = Seconds(t0);
  return result;
}

}  // namespace gyrosyn::synthesis
