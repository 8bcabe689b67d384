// Verification (docs/synthesis.md#verification): the dense grid, the closed-loop construction
// (separation principle), stability of the reduced closed loop at every dense speed, loud spillover
// reporting, the LMI scan, and --certify refinement.
#include "gyrosyn/synthesis/verification.h"
#include "gyrosyn/formats/verification_files.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"
#include "gyrosyn/synthesis/lq.h"

namespace gyrosyn::synthesis {
namespace {

using ::testing::HasSubstr;

const model::RotorModel& Rotor() {
  static const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  return rotor;
}
const model::LpvPlant& Reduced() {
  static const model::LpvPlant plant =
      model::ReduceRotor(Rotor(), model::ReductionMethod::kModal, 2);
  return plant;
}
const model::LpvPlant& Full() {
  static const model::LpvPlant full = model::FullModel(Rotor());
  return full;
}

SynthesisOptions SmallOptions() {
  SynthesisOptions opts;
  opts.grid_points = 3;
  return opts;
}

// A complete table for the small default configuration (solved once).
const GainTable& SmallTable() {
  static const GainTable table = [] {
    const model::LpvPlant& plant = Reduced();
    const SynthesisOptions opts = SmallOptions();
    const SynthesisResult result = SynthesiseGainScheduled(plant, opts);
    GainTable t;
    if (!result.ok()) return t;
    const ObserverSchedule obs = DesignObserverSchedule(plant, opts.weights, result.speeds);
    const ConventionalLq lq = DesignConventionalLq(plant, opts.weights);
    t.speeds = result.speeds;
    t.grid = result.speeds;
    t.K = result.K;
    t.L = obs.L;
    t.gamma = result.gamma;
    t.options = opts;
    t.plant = plant;
    t.solution = result.solution;
    t.lq.p = lq.p;
    t.lq.K = lq.K;
    t.lq.L = lq.L;
    return t;
  }();
  return table;
}

Eigen::VectorXd SortedRealParts(const Eigen::MatrixXd& a) {
  const Eigen::VectorXcd ev = a.eigenvalues();
  Eigen::VectorXd re = ev.real();
  std::sort(re.data(), re.data() + re.size());
  return re;
}

TEST(VerificationTest, DenseGridIsTenTimesFinerAndContainsTheGrid) {
  const std::vector<double> dense = DenseVerificationSpeeds(1571.0, 21);
  ASSERT_EQ(dense.size(), 201u);
  EXPECT_EQ(dense.front(), 0.0);
  EXPECT_EQ(dense.back(), 1571.0);
  for (size_t k = 1; k < dense.size(); ++k) EXPECT_GT(dense[k], dense[k - 1]);
  for (int g = 0; g < 21; ++g) EXPECT_NEAR(dense[10 * g], 1571.0 * g / 20.0, 1e-9);
  EXPECT_EQ(DenseVerificationSpeeds(100.0, 2).size(), 11u);
  EXPECT_EQ(DenseVerificationSpeeds(100.0, 3, 4).size(), 9u);
}

// With truth = design the observer-based loop has the eigenvalues of A + BK and A − LC.
TEST(VerificationTest, ClosedLoopObeysTheSeparationPrinciple) {
  const model::LpvPlant& plant = Reduced();
  const double p = 700.0;
  const LqrDesign lqr = DesignLqr(plant, Weights{}, p);
  const ObserverDesign obs = DesignObserver(plant, Weights{}, p);
  ASSERT_TRUE(lqr.ok() && obs.ok());
  const Eigen::MatrixXd acl = ObserverClosedLoop(plant, p, plant, p, lqr.K, obs.L);
  ASSERT_EQ(acl.rows(), 2 * plant.states());
  const int n = plant.states();
  Eigen::MatrixXd blocks = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  blocks.topLeftCorner(n, n) = plant.A(p) + plant.B * lqr.K;
  blocks.bottomRightCorner(n, n) = plant.A(p) - obs.L * plant.C;
  const Eigen::VectorXd a = SortedRealParts(acl), b = SortedRealParts(blocks);
  EXPECT_LT((a - b).norm(), 1e-6 * b.norm());
  // The full model with a reduced controller has 8n + 4r states.
  EXPECT_EQ(ObserverClosedLoop(Full(), p, plant, p, lqr.K, obs.L).rows(),
            Full().states() + plant.states());
}

TEST(VerificationTest, ReducedClosedLoopIsStableAtEveryDenseSpeed) {
  const GainTable& table = SmallTable();
  ASSERT_FALSE(table.speeds.empty()) << "synthesis failed";
  const VerificationReport rep = VerifyGainTable(table, &Full());
  ASSERT_EQ(rep.points.size(), 21u);
  EXPECT_TRUE(rep.reduced_stable) << rep.Report();
  EXPECT_LT(rep.reduced_max_real, 0.0);
  for (const auto& pt : rep.points) EXPECT_LT(pt.reduced_max_real, 0.0) << "p = " << pt.p;
  // The reported maxima are the maxima of the per-speed values, and the flags agree.
  double full_max = -1e300;
  for (const auto& pt : rep.points) full_max = std::max(full_max, pt.full_max_real);
  EXPECT_EQ(rep.full_max_real, full_max);
  EXPECT_TRUE(rep.full_checked);
  EXPECT_EQ(rep.full_stable, rep.full_unstable_speeds.empty());
  EXPECT_EQ(rep.full_stable, rep.full_max_real < 0.0);
  EXPECT_EQ(rep.lq_full_stable, rep.lq_full_max_real < 0.0);
  const VerificationSummary s = rep.Summary();
  EXPECT_EQ(s.dense_points, 21);
  EXPECT_EQ(s.full_stable, rep.full_stable);
  EXPECT_THAT(rep.Report(), HasSubstr("verification on 21 speeds"));
}

TEST(VerificationTest, LmisHoldAtTheSynthesisGridPoints) {
  const GainTable& table = SmallTable();
  ASSERT_FALSE(table.speeds.empty()) << "synthesis failed";
  const LmiScan scan =
      ScanLmis(table.plant, table.options, table.solution, table.grid, VerificationOptions{});
  EXPECT_TRUE(scan.ok()) << "min eig " << scan.min_eig;
  // The constant structure has no θ-dependence beyond A(θ), affine in θ: grid points certify
  // the interval, so the dense scan passes too.
  SynthesisOptions opts = SmallOptions();
  opts.lyapunov = LyapunovStructure::kConstant;
  const SynthesisResult constant = SynthesiseGainScheduled(table.plant, opts);
  ASSERT_TRUE(constant.ok()) << constant.status.message();
  const LmiScan dense = ScanLmis(table.plant, opts, constant.solution,
                                 DenseVerificationSpeeds(table.plant.pmax, 3), {});
  EXPECT_TRUE(dense.ok()) << "min eig " << dense.min_eig;
}

TEST(VerificationTest, ABrokenSolutionIsReportedAsViolated) {
  const GainTable& table = SmallTable();
  ASSERT_FALSE(table.speeds.empty()) << "synthesis failed";
  LyapunovSolution broken = table.solution;
  broken.X0 = -broken.X0;
  broken.XP = -broken.XP;
  const std::vector<double> dense = DenseVerificationSpeeds(table.plant.pmax, 3);
  const LmiScan scan = ScanLmis(table.plant, table.options, broken, dense, {});
  EXPECT_FALSE(scan.ok());
  EXPECT_EQ(scan.violation_speeds.size(), dense.size());
  EXPECT_EQ(scan.violation_minima.size(), 1u);  // one stretch: the whole interval
  EXPECT_LT(scan.min_eig, 0.0);
}

// An open-loop "controller" on the open-loop-unstable AMB rotor must be reported, loudly.
TEST(VerificationTest, InstabilityOfTheFullModelIsReportedLoudly) {
  GainTable table = SmallTable();
  ASSERT_FALSE(table.speeds.empty()) << "synthesis failed";
  for (auto& k : table.K) k.setZero();
  for (auto& l : table.L) l.setZero();
  const VerificationReport rep = VerifyGainTable(table, &Full());
  EXPECT_FALSE(rep.reduced_stable);
  EXPECT_FALSE(rep.full_stable);
  EXPECT_EQ(rep.full_unstable_speeds.size(), rep.points.size());
  EXPECT_GT(rep.full_max_real,
            200.0);  // the 211 s⁻¹ rigid-body pole (docs/model.md#shipped-rotors)
  EXPECT_FALSE(rep.passed());
  EXPECT_THAT(rep.Report(), HasSubstr("WARNING: SPILLOVER"));
  EXPECT_THAT(rep.Report(), HasSubstr("verdict: FAILED"));
  EXPECT_FALSE(rep.Summary().full_stable);
  EXPECT_FALSE(VerificationToJson(rep)["full_stable"].get<bool>());
  // Without a full model, (3) is skipped and says so.
  const VerificationReport reduced_only = VerifyGainTable(SmallTable(), nullptr);
  EXPECT_FALSE(reduced_only.full_checked);
  EXPECT_THAT(reduced_only.Report(), HasSubstr("not checked"));
}

TEST(VerificationTest, CertifyEndsCertifiedOrAtTheLimitAndSaysWhich) {
  const model::LpvPlant& plant = Reduced();
  const SynthesisOptions opts = SmallOptions();
  const CertifiedSynthesis cert = SynthesiseCertified(plant, opts, 2);
  ASSERT_TRUE(cert.result.ok()) << cert.message;
  EXPECT_LE(cert.rounds, 2);
  const LmiScan scan = ScanLmis(plant, cert.options, cert.result.solution,
                                DenseVerificationSpeeds(plant.pmax, opts.grid_points), {});
  EXPECT_EQ(scan.ok(), cert.certified);
  if (cert.certified) {
    EXPECT_THAT(cert.message, HasSubstr("certified"));
  } else {
    EXPECT_THAT(cert.message, HasSubstr("limit reached"));
  }
  // Added speeds were really synthesised.
  EXPECT_EQ(cert.options.extra_speeds.size(), cert.added_speeds.size());
  for (double p : cert.added_speeds) {
    EXPECT_NE(std::find(cert.result.speeds.begin(), cert.result.speeds.end(), p),
              cert.result.speeds.end());
  }
  EXPECT_EQ(cert.rounds == 0, cert.added_speeds.empty());
}

// The three verdicts: stability decides failed; LMI violations between grid points with every
// loop stable are "not certified", not a failure.
TEST(VerificationTest, VerdictSeparatesInstabilityFromLmiViolationsBetweenGridPoints) {
  VerificationReport rep;
  rep.lmi_ok = true;
  rep.reduced_stable = true;
  rep.full_checked = true;
  rep.full_stable = true;
  EXPECT_EQ(rep.verdict(), "passed");
  EXPECT_THAT(rep.Report(), HasSubstr("verdict: PASSED"));
  rep.lmi_ok = false;
  rep.lmi_min_eig = -4.8e-6;
  rep.lmi_violation_speeds = {557.7};
  EXPECT_FALSE(rep.passed());
  EXPECT_TRUE(rep.stable());
  EXPECT_EQ(rep.verdict(), "not_certified");
  EXPECT_THAT(rep.Report(), HasSubstr("NOT CERTIFIED"));
  EXPECT_THAT(rep.Report(), HasSubstr("--certify"));
  EXPECT_EQ(VerificationToJson(rep)["verdict"], "not_certified");
  rep.full_stable = false;
  EXPECT_EQ(rep.verdict(), "failed");
  rep.full_stable = true;
  rep.reduced_stable = false;
  EXPECT_EQ(rep.verdict(), "failed");
  EXPECT_THAT(rep.Report(), HasSubstr("verdict: FAILED"));
}

}  // namespace
}  // namespace gyrosyn::synthesis
