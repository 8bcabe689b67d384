// Gain-scheduled LMIs (docs/synthesis.md#the-lmis): sizes, SDPA export solved by CSDP, LMI
// certificates, gains, bad input.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "synthesis/lmi_test_plants.h"

namespace gyrosyn::synthesis {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct BlockCounts {
  int lmi1 = 0, lmi2 = 0, other = 0;
};

BlockCounts CountBlocks(const solvers::SdpProblem& sdp, int lmi1_dim, int lmi2_dim) {
  BlockCounts counts;
  for (const auto& block : sdp.blocks) {
    EXPECT_FALSE(block.diagonal);
    if (block.dim == lmi1_dim) {
      ++counts.lmi1;
    } else if (block.dim == lmi2_dim) {
      ++counts.lmi2;
    } else {
      ++counts.other;
    }
  }
  return counts;
}

// The default problem's sizes (docs/solvers.md#the-structured-fast-path-fast-fast-barrier): 3 modes
// per plane, 2 bearings → n = 12, nu = 4, nq = 8, 21 grid points: 262 variables, 42 blocks of 24
// and 21 of 16.
TEST(LmiTest, VariableAndBlockCountsOfTheDefaultSizedProblem) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(3, 2);
  SynthesisOptions opts;  // defaults: 21 points, affine, physical
  const GainScheduledLmi lmi = BuildGainScheduledLmi(plant, opts);
  EXPECT_EQ(lmi.n, 12);
  EXPECT_EQ(lmi.nu, 4);
  EXPECT_EQ(lmi.nw, 4);
  EXPECT_EQ(lmi.sdp.num_vars(), 262);
  const BlockCounts counts = CountBlocks(lmi.sdp, 24, 16);
  EXPECT_EQ(counts.lmi1, 42);
  EXPECT_EQ(counts.lmi2, 21);
  EXPECT_EQ(counts.other, 0);
  ASSERT_EQ(lmi.speeds.size(), 21u);
  EXPECT_DOUBLE_EQ(lmi.speeds.front(), 0.0);
  EXPECT_DOUBLE_EQ(lmi.speeds.back(), plant.pmax);
  std::string why;
  EXPECT_TRUE(lmi.sdp.IsValid(&why)) << why;
  // Objective trace(Z) = Σ Dz_i² Z̃_ii: positive weights on the 4 diagonal unknowns of Z only
  // (the last 10 unknowns, upper triangle column by column: diagonal at 0, 2, 5, 9).
  EXPECT_EQ((lmi.sdp.c.array() != 0.0).count(), 4);
  for (int i : {0, 2, 5, 9}) EXPECT_GT(lmi.sdp.c(262 - 10 + i), 0.0);

  opts.lyapunov = LyapunovStructure::kConstant;  // no XP, no rate terms: one LMI1 per point
  const GainScheduledLmi constant = BuildGainScheduledLmi(plant, opts);
  EXPECT_EQ(constant.sdp.num_vars(), 262 - 78);
  EXPECT_EQ(CountBlocks(constant.sdp, 24, 16).lmi1, 21);
  EXPECT_EQ(CountBlocks(constant.sdp, 24, 16).lmi2, 21);

  opts.lyapunov = LyapunovStructure::kPaper;  // XP11 is 3×3 symmetric
  const GainScheduledLmi paper = BuildGainScheduledLmi(plant, opts);
  EXPECT_EQ(paper.sdp.num_vars(), 262 - 78 + 6);
  EXPECT_EQ(CountBlocks(paper.sdp, 24, 16).lmi1, 42);

  opts.lyapunov = LyapunovStructure::kAffine;
  opts.gamma_mode = GammaMode::kPaper;  // B_w = I: Z is 12×12, LMI2 is 24×24
  const GainScheduledLmi gpaper = BuildGainScheduledLmi(plant, opts);
  EXPECT_EQ(gpaper.nw, 12);
  EXPECT_EQ(gpaper.sdp.num_vars(), 262 - 10 + 78);
  EXPECT_EQ(CountBlocks(gpaper.sdp, 24, 24).lmi1, 63);

  opts.gamma_mode = GammaMode::kPhysical;
  opts.rate = 0.0;  // both rate vertices coincide
  EXPECT_EQ(CountBlocks(BuildGainScheduledLmi(plant, opts).sdp, 24, 16).lmi1, 21);
  opts.rate = 26.1;
  opts.extra_speeds = {100.0, plant.pmax};  // pmax already on the grid
  EXPECT_EQ(BuildGainScheduledLmi(plant, opts).speeds.size(), 22u);
}

// The SDPA text round-trips and its block values are those of the built problem.
TEST(LmiTest, SdpaExportRoundTrips) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(1, 1);
  SynthesisOptions opts;
  opts.grid_points = 3;
  const GainScheduledLmi lmi = BuildGainScheduledLmi(plant, opts);
  const solvers::SdpProblem back = solvers::ParseSdpa(solvers::WriteSdpaString(lmi.sdp), "export");
  ASSERT_EQ(back.num_vars(), lmi.sdp.num_vars());
  ASSERT_EQ(back.num_blocks(), lmi.sdp.num_blocks());
  EXPECT_EQ(back.c, lmi.sdp.c);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  VectorXd x(lmi.sdp.num_vars());
  for (int i = 0; i < x.size(); ++i) x(i) = normal(rng);
  for (int j = 0; j < lmi.sdp.num_blocks(); ++j) {
    const MatrixXd a = lmi.sdp.BlockValue(j, x), b = back.BlockValue(j, x);
    EXPECT_LE((a - b).norm(), 1e-12 * a.norm());
  }
}

// LMI certificates at the grid points and the gain formula K(p_k) X(θ_k) = Y(θ_k).
void ExpectCertified(const model::LpvPlant& plant, const SynthesisOptions& opts,
                     const SynthesisResult& result) {
  ASSERT_TRUE(result.ok()) << result.status.message() << " / " << result.solver.BriefReport();
  EXPECT_NEAR(result.gamma, result.solution.Z.trace(), 1e-12 * result.gamma);
  EXPECT_NEAR(result.gamma, result.solver.objective, 1e-8 * result.gamma);
  ASSERT_EQ(result.K.size(), result.speeds.size());
  for (size_t k = 0; k < result.speeds.size(); ++k) {
    const double p = result.speeds[k];
    const LmiCheck check = CheckLmis(plant, opts, result.solution, p);
    EXPECT_GE(check.lmi1_min_eig, -1e-9) << "p = " << p;
    EXPECT_GE(check.lmi2_min_eig, -1e-9) << "p = " << p;
    const double theta = p / plant.pmax;
    const MatrixXd X = result.solution.X0 + theta * result.solution.XP;
    const MatrixXd Y = result.solution.Y0 + theta * result.solution.YP;
    EXPECT_LE((result.K[k] * X - Y).norm(), 1e-9 * Y.norm());
    EXPECT_LE((result.solution.Gain(p, plant.pmax) - result.K[k]).norm(),
              1e-12 * result.K[k].norm());
  }
}

struct Config {
  int modes_per_plane;
  int grid_points;
  LyapunovStructure lyapunov;
  GammaMode gamma_mode;
};

class LmiCsdpTest : public ::testing::TestWithParam<Config> {};

// Our γ (fast path) equals CSDP's optimal value on the exported SDPA problem
// (docs/synthesis.md#the-lmis, issue 4).
TEST_P(LmiCsdpTest, FastGammaEqualsCsdpOnExportedProblem) {
  const Config config = GetParam();
  const model::LpvPlant plant = testing::MakeModalTestPlant(config.modes_per_plane, 2);
  SynthesisOptions opts;
  opts.grid_points = config.grid_points;
  opts.lyapunov = config.lyapunov;
  opts.gamma_mode = config.gamma_mode;
  opts.solver = "fast";
  const SynthesisResult fast = SynthesiseGainScheduled(plant, opts);
  ExpectCertified(plant, opts, fast);

  const auto csdp = solvers::MakeSdpSolver("csdp");
  std::string why;
  if (!csdp->available(&why)) GTEST_SKIP() << "csdp not available: " << why;
  // Through the SDPA text, as `--export-sdpa` writes it.
  const GainScheduledLmi lmi = BuildGainScheduledLmi(plant, opts);
  const solvers::SdpProblem exported =
      solvers::ParseSdpa(solvers::WriteSdpaString(lmi.sdp), "exported");
  const solvers::SdpResult reference = csdp->Solve(exported);
  ASSERT_EQ(reference.status, solvers::SdpStatus::kOptimal) << reference.BriefReport();
  EXPECT_NEAR(fast.gamma, reference.objective, 1e-6 * std::abs(reference.objective));
}

INSTANTIATE_TEST_SUITE_P(
    Configurations, LmiCsdpTest,
    ::testing::Values(Config{1, 5, LyapunovStructure::kAffine, GammaMode::kPhysical},
                      Config{2, 3, LyapunovStructure::kAffine, GammaMode::kPhysical},
                      Config{2, 3, LyapunovStructure::kConstant, GammaMode::kPhysical},
                      Config{1, 4, LyapunovStructure::kPaper, GammaMode::kPaper}));

// The default generic backends reach the fast path's γ.
TEST(LmiTest, GenericBackendsReachTheSameGamma) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(1, 2);
  SynthesisOptions opts;
  opts.grid_points = 4;
  opts.solver = "fast";
  const SynthesisResult fast = SynthesiseGainScheduled(plant, opts);
  ASSERT_TRUE(fast.ok()) << fast.status.message();
  for (const std::string name : {"ipopt", "newton"}) {
    opts.solver = name;
    const SynthesisResult generic = SynthesiseGainScheduled(plant, opts);
    ExpectCertified(plant, opts, generic);
    EXPECT_NEAR(generic.gamma, fast.gamma, 1e-6 * fast.gamma) << name;
  }
}

TEST(LmiTest, InfeasibleProblemIsReportedNotThrown) {
  // No actuation at all: the unstable mode cannot be stabilised, the LMIs are infeasible.
  model::LpvPlant plant = testing::MakeModalTestPlant(1, 1);
  plant.B.setZero();
  plant.ki = 25.0;
  SynthesisOptions opts;
  opts.grid_points = 2;
  opts.solver = "fast";
  const SynthesisResult result = SynthesiseGainScheduled(plant, opts);
  EXPECT_FALSE(result.ok());
  EXPECT_NE(result.status.message().find("infeasible"), std::string::npos)
      << result.status.message();
}

TEST(LmiTest, BadInputIsRejectedWithTheRuleNamed) {
  const model::LpvPlant plant = testing::MakeModalTestPlant(1, 1);
  auto expect_rejected = [&](const SynthesisOptions& opts, const std::string& needle,
                             const model::LpvPlant& p) {
    try {
      BuildGainScheduledLmi(p, opts);
      ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  SynthesisOptions opts;
  opts.grid_points = 1;
  expect_rejected(opts, "grid_points", plant);
  opts = {};
  opts.rate = -1.0;
  expect_rejected(opts, "rate", plant);
  opts.rate = std::nan("");
  expect_rejected(opts, "rate", plant);
  opts = {};
  opts.weights.current_ref = 0.0;
  expect_rejected(opts, "weights.current_ref", plant);
  opts = {};
  opts.solver = "mosek";
  expect_rejected(opts, "solver", plant);
  opts = {};
  opts.extra_speeds = {2.0 * plant.pmax};
  expect_rejected(opts, "extra_speeds", plant);
  opts = {};
  opts.lyapunov = LyapunovStructure::kPaper;
  model::LpvPlant no_positions = plant;
  no_positions.position_states.clear();
  expect_rejected(opts, "position_states", no_positions);
  opts = {};
  model::LpvPlant no_ki = plant;
  no_ki.ki = 0.0;
  expect_rejected(opts, "ki", no_ki);
  model::LpvPlant bad_a1 = plant;
  bad_a1.A1 = MatrixXd::Zero(2, 2);
  expect_rejected(opts, "A1", bad_a1);
  model::LpvPlant no_pmax = plant;
  no_pmax.pmax = 0.0;
  expect_rejected(opts, "pmax", no_pmax);

  EXPECT_THROW(ParseLyapunovStructure("quadratic"), std::invalid_argument);
  EXPECT_THROW(ParseGammaMode("h2"), std::invalid_argument);
  for (auto s :
       {LyapunovStructure::kAffine, LyapunovStructure::kConstant, LyapunovStructure::kPaper}) {
    EXPECT_EQ(ParseLyapunovStructure(ToString(s)), s);
  }
  for (auto m : {GammaMode::kPhysical, GammaMode::kPaper})
    EXPECT_EQ(ParseGammaMode(ToString(m)), m);
  EXPECT_THROW(CheckLmis(plant, SynthesisOptions{}, LyapunovSolution{}, 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::synthesis
