// Weight tuning (tuning.h) on a small default-rotor problem (r = 3, grid 5, the fast barrier
// solver, 7 response speeds): tuned-bound resolution, the objective and constraints against an
// independent computation, "tuned ≤ start", constraint bookkeeping of every evaluation,
// determinism of the warm-start chain, an impossible constraint, and the γ objective's bound.
#include "gyrosyn/tuning/tuning.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/simulation/run_up.h"
#include "gyrosyn/simulation/unbalance_response.h"

namespace gyrosyn::synthesis {
namespace {

using ::testing::HasSubstr;

JobSpec SmallJob() {
  JobSpec job;
  job.design.reduction.modes_per_plane = 3;
  job.design.synthesis.grid_points = 5;
  job.design.synthesis.solver = "fast";
  job.tuning.response_points = 7;
  job.tuning.max_evals = 8;
  job.tuning.bounds.displacement_ref = WeightBounds{2e-5, 5e-4};
  job.tuning.bounds.current_ref = WeightBounds{0.1, 2.0};
  return job;
}

nlohmann::json WithoutSeconds(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [k, v] : j.items()) v = WithoutSeconds(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = WithoutSeconds(v);
  }
  return j;
}

TEST(TunedWeightsTest, AllFourOverADecadeWhenTheJobGivesNoBounds) {
  const JobSpec job;
  const std::vector<TunedWeight> tuned = TunedWeights(job);
  ASSERT_EQ(tuned.size(), 4u);
  EXPECT_EQ(tuned[0].name, "displacement_ref");
  EXPECT_EQ(tuned[3].name, "sensor_noise");
  for (const auto& t : tuned) {
    EXPECT_DOUBLE_EQ(t.lower * 10.0, t.start) << t.name;
    EXPECT_DOUBLE_EQ(t.upper / 10.0, t.start) << t.name;
  }
}

TEST(TunedWeightsTest, OnlyBoundedWeightsWhenAnyAreGivenAndTheStartMustBeInside) {
  JobSpec job;
  job.tuning.bounds.sensor_noise = WeightBounds{1e-5, 1e-3};
  const std::vector<TunedWeight> tuned = TunedWeights(job);
  ASSERT_EQ(tuned.size(), 1u);
  EXPECT_EQ(tuned[0].name, "sensor_noise");
  EXPECT_EQ(tuned[0].start, job.design.synthesis.weights.sensor_noise);
  job.design.synthesis.weights.sensor_noise = 2e-3;
  try {
    TunedWeights(job);
    FAIL() << "start outside the bounds accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("tuning.sensor_noise"));
  }
}

TEST(TuningNamesTest, RoundTripAndRejectUnknown) {
  for (const char* n : {"bobyqa", "cobyla", "sbplx", "neldermead"}) {
    EXPECT_EQ(ToString(ParseTuningAlgorithm(n)), n);
  }
  EXPECT_EQ(ToString(ParseTuningObjective("gamma")), "gamma");
  EXPECT_THROW(ParseTuningAlgorithm("cmaes"), std::invalid_argument);
  EXPECT_THROW(ParseTuningObjective("h2"), std::invalid_argument);
}

// The objective and constraints of one evaluation against an independent serial computation
// from the pipeline's own outcome (FrozenUnbalanceResponse, VerificationReport).
TEST(EvaluateWeightsTest, MatchesTheSerialResponseAndVerificationOfTheSameJob) {
  const JobSpec job = SmallJob();
  const double margin = 1.0, limit = 0.5;
  const TuningEvaluation e = EvaluateWeights(
      job, job.design.synthesis.weights, TuningObjective::kResponse, margin, limit, /*threads=*/2);
  ASSERT_TRUE(e.ok) << e.message;

  const SynthesisJobOutcome out = RunSynthesisJob(job);
  ASSERT_TRUE(out.ok()) << out.status.message();
  EXPECT_EQ(e.gamma, out.table.gamma);  // same cold solve, same numbers
  const Unbalance unbalance = RotorUnbalance(model::AssembleRotor(out.rotor_spec));
  ASSERT_GT(unbalance.magnitude, 0.0);
  const UnbalanceResponse fr =
      FrozenUnbalanceResponse(out.full, unbalance, GainScheduledController(out.table),
                              UniformSpeeds(0.0, out.full.pmax, job.tuning.response_points));
  double peak = 0.0, max_real = out.verification.full_max_real;
  for (const auto& pt : fr.points) {
    max_real = std::max(max_real, pt.max_real);
    if (pt.stable) peak = std::max(peak, pt.y_amplitude.maxCoeff());
  }
  EXPECT_GT(peak, 0.0);
  EXPECT_DOUBLE_EQ(e.objective, peak);
  EXPECT_DOUBLE_EQ(e.peak_current, fr.peak_current);
  EXPECT_DOUBLE_EQ(e.max_real, max_real);
  EXPECT_DOUBLE_EQ(e.stability_constraint, max_real + margin);
  EXPECT_DOUBLE_EQ(e.current_constraint, fr.peak_current - limit);
  EXPECT_EQ(e.feasible, max_real + margin <= 0.0 && fr.peak_current <= limit);
  EXPECT_DOUBLE_EQ(e.gamma_ratio, out.table.gamma / out.table.gamma_lower_bound);
}

// BOBYQA on two weights: the best is the smallest feasible objective of the history (so never
// worse than a feasible start), every evaluation obeys the bounds and its constraint flags, and a
// second run from the same start reproduces every number (warm-start chain and cache included).
TEST(TuneWeightsTest, BobyqaImprovesOnTheStartAndIsDeterministic) {
  const JobSpec job = SmallJob();
  const TuningResult r = TuneWeights(job);
  ASSERT_FALSE(r.history.empty());
  const TuningEvaluation& start = r.start();
  EXPECT_EQ(start.weights.displacement_ref, job.design.synthesis.weights.displacement_ref);
  EXPECT_EQ(start.weights.current_ref, job.design.synthesis.weights.current_ref);
  ASSERT_TRUE(start.ok) << start.message;
  ASSERT_TRUE(start.feasible) << "start g_stab " << start.stability_constraint << ", g_cur "
                              << start.current_constraint;
  ASSERT_TRUE(r.found_feasible());
  const TuningEvaluation& best = r.history[r.best];
  EXPECT_LE(best.objective, start.objective);
  EXPECT_LE(static_cast<int>(r.history.size()), job.tuning.max_evals);
  EXPECT_GE(r.nlopt_calls, static_cast<int>(r.history.size()) - 1);
  for (const auto& e : r.history) {
    EXPECT_GE(e.weights.displacement_ref, 2e-5);
    EXPECT_LE(e.weights.displacement_ref, 5e-4);
    EXPECT_GE(e.weights.current_ref, 0.1);
    EXPECT_LE(e.weights.current_ref, 2.0);
    // fixed weights stay at their start
    EXPECT_EQ(e.weights.velocity_ref, job.design.synthesis.weights.velocity_ref);
    EXPECT_EQ(e.weights.sensor_noise, job.design.synthesis.weights.sensor_noise);
    if (!e.ok) {
      EXPECT_FALSE(e.feasible);
      continue;
    }
    EXPECT_EQ(e.feasible, e.stability_constraint <= 0.0 && e.current_constraint <= 0.0) << e.index;
    if (e.feasible) {
      EXPECT_GE(e.objective, best.objective) << e.index;
    }
  }
  EXPECT_EQ(r.tuned_job.design.synthesis.weights.displacement_ref, best.weights.displacement_ref);
  ASSERT_TRUE(r.has_confirmation);
  EXPECT_NEAR(r.confirmation.gamma, best.gamma, 1e-5 * best.gamma);  // cold vs warm start

  const TuningResult again = TuneWeights(job);
  EXPECT_EQ(WithoutSeconds(again.ToJson()), WithoutSeconds(r.ToJson()));
}

TEST(TuneWeightsTest, AnImpossibleCurrentLimitFindsNoFeasibleWeights) {
  JobSpec job = SmallJob();
  job.tuning.current_limit = 1e-9;
  job.tuning.max_evals = 3;
  job.tuning.algorithm = TuningAlgorithm::kCobyla;
  const TuningResult r = TuneWeights(job);
  EXPECT_FALSE(r.found_feasible());
  EXPECT_FALSE(r.has_confirmation);
  ASSERT_FALSE(r.history.empty());
  for (const auto& e : r.history) {
    EXPECT_FALSE(e.feasible);
    if (e.ok) {
      EXPECT_GT(e.current_constraint, 0.0);
    }
  }
  EXPECT_TRUE(r.ToJson()["best"].is_null());
  // COBYLA asks for both constraints at every point it evaluates: the cache answers them (and
  // NLopt's first call at the already evaluated start).
  EXPECT_GE(r.cache_hits, 2 * static_cast<int>(r.history.size()));
  EXPECT_EQ(static_cast<int>(r.history.size()), r.nlopt_calls);
}

// γ / bound ≥ 1 (docs/synthesis.md#the-lmis: the pointwise LQR bound is a lower bound) at every
// evaluation, and Nelder–Mead (penalty) keeps the best no worse than the start.
TEST(TuneWeightsTest, GammaObjectiveIsAtLeastOneAndNeverWorseThanTheStart) {
  JobSpec job = SmallJob();
  job.tuning.objective = TuningObjective::kGamma;
  job.tuning.algorithm = TuningAlgorithm::kNelderMead;
  job.tuning.max_evals = 5;
  const TuningResult r = TuneWeights(job);
  ASSERT_TRUE(r.found_feasible());
  for (const auto& e : r.history) {
    if (e.ok) {
      EXPECT_GE(e.objective, 1.0 - 1e-6) << e.index;
    }
  }
  EXPECT_LE(r.history[r.best].objective, r.start().objective);
  EXPECT_EQ(r.ToJson()["objective"], "gamma");
  EXPECT_EQ(r.ToJson()["algorithm"], "neldermead");
}

}  // namespace
}  // namespace gyrosyn::synthesis
