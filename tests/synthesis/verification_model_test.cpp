// The verification model of the deployment checks (docs/synthesis.md#verification-model): which
// model verification.model_modes picks, that check 3 keeps the full model's poles exactly while
// the ISO margins and the box run on the modal truncation, that the reported error is the
// truncation's real error (zero when every mode is kept), and the key through the job file, the
// CLI of synth and verify, and gains.json.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/deployment.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using cli_test::RunGyrosyn;
using cli_test::ScopedTempDir;
using ::testing::HasSubstr;
using ::testing::Not;

// One design on the default rotor (3 nodes: 2n = 6 modes per plane, 24 full-model states),
// r = 3, 5 grid points.
class VerificationModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScopedTempDir("vmodel");
    const auto r = RunGyrosyn("vmodel", "synth --grid 5 --solver fast --out '" + dir_->path() + "'",
                              "OMP_NUM_THREADS=1");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Dir() { return fs::path(dir_->path()); }
  static ScopedTempDir* dir_;
};
ScopedTempDir* VerificationModelTest::dir_ = nullptr;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(VerificationModes, AutoKeepsSmallModelsFullAndTruncatesFineMeshes) {
  const model::RotorModel small = model::AssembleRotor(model::DefaultRotorSpec());
  ASSERT_EQ(small.dofs_per_plane, 6);
  EXPECT_EQ(VerificationModes(kVerificationModesAuto, small, 3), 0);
  EXPECT_EQ(VerificationModes(kVerificationModesFull, small, 3), 0);
  EXPECT_EQ(VerificationModes(4, small, 3), 4);
  EXPECT_EQ(VerificationModes(6, small, 3), 6);
  EXPECT_THAT(ErrorOf([&] { VerificationModes(2, small, 3); }),
              HasSubstr("verification.model_modes: must be an integer in [r, 2n] = [3, 6]"));
  EXPECT_THAT(ErrorOf([&] { VerificationModes(7, small, 3); }), HasSubstr("got 7"));

  // 40 nodes: 320 full-model states, beyond kAutoFullModelStates.
  const model::RotorModel fine = model::AssembleRotor(
      model::LoadRotorSpec(std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml"));
  ASSERT_EQ(4 * fine.dofs_per_plane, 320);
  EXPECT_EQ(VerificationModes(kVerificationModesAuto, fine, 10), 20);  // 2r
  EXPECT_EQ(VerificationModes(kVerificationModesAuto, fine, 3), 12);   // at least 12
  EXPECT_EQ(VerificationModes(kVerificationModesAuto, fine, 40), 0);   // 2r = 2n: the full model
  EXPECT_EQ(VerificationModes(kVerificationModesFull, fine, 10), 0);
  EXPECT_EQ(VerificationPlant(fine, 20).states(), 80);
  EXPECT_EQ(VerificationPlant(small, 0).states(), 24);
}

// With a verification model, check 3's poles are still the full model's at every dense speed
// (to rounding: eigenvalues-only DGEEV against the ISO check's balanced Hessenberg QR), the
// margins are the verification model's, and the reported errors are what a separate full-model
// check finds.
TEST_F(VerificationModelTest, ReducedNominalLoopsKeepTheFullPolesAndMeasureTheirError) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  const model::LpvPlant full = model::FullModel(rotor);
  const model::LpvPlant truncated = VerificationPlant(rotor, 4);
  ASSERT_EQ(truncated.states(), 16);

  const NominalLoops exact = CheckNominalLoops(table, full);
  const NominalLoops reduced = CheckNominalLoops(table, full, nullptr, 1, &truncated);
  ASSERT_TRUE(exact.checked);
  ASSERT_TRUE(reduced.checked);
  EXPECT_FALSE(exact.model.reduced);
  EXPECT_EQ(exact.model.states, 24);
  const VerificationModelReport& m = reduced.model;
  EXPECT_TRUE(m.reduced);
  EXPECT_EQ(m.modes_per_plane, 4);
  EXPECT_EQ(m.states, 16);
  EXPECT_EQ(m.full_states, 24);

  const FullModelPoles p_exact = exact.poles(), p_reduced = reduced.poles();
  ASSERT_EQ(p_reduced.speeds, p_exact.speeds);
  ASSERT_EQ(p_reduced.gs_max_real.size(), p_exact.gs_max_real.size());
  ASSERT_EQ(p_reduced.lq_max_real.size(), p_exact.lq_max_real.size());
  for (size_t k = 0; k < p_exact.speeds.size(); ++k) {
    EXPECT_NEAR(p_reduced.gs_max_real[k], p_exact.gs_max_real[k], 1e-7) << k;
    EXPECT_NEAR(p_reduced.lq_max_real[k], p_exact.lq_max_real[k], 1e-7) << k;
  }

  // The margins are the verification model's own.
  const ContinuousCheck gs =
      CheckContinuousLoop(table, truncated, ControllerKind::kGainScheduled, reduced.speeds);
  EXPECT_EQ(reduced.gs.iso.peak, gs.iso.peak);
  EXPECT_EQ(reduced.gs.max_real, gs.max_real);

  // The errors against the separate full-model check: max Re over every speed, the peak at the
  // reported speeds (0, p_max and the worst speeds).
  double re_error = 0.0, lq_re_error = 0.0;
  for (size_t k = 0; k < exact.speeds.size(); ++k) {
    re_error = std::max(
        re_error, std::abs(reduced.gs.per_speed_max_real[k] - exact.gs.per_speed_max_real[k]));
    lq_re_error = std::max(
        lq_re_error, std::abs(reduced.lq.per_speed_max_real[k] - exact.lq.per_speed_max_real[k]));
  }
  EXPECT_GT(re_error, 1e-6);  // two modes per plane dropped: a real, measurable change
  EXPECT_NEAR(m.gs_max_real_error, re_error, 1e-7);
  EXPECT_NEAR(m.lq_max_real_error, lq_re_error, 1e-7);
  ASSERT_GE(m.peak_speeds.size(), 2u);
  EXPECT_EQ(m.peak_speeds.front(), 0.0);
  EXPECT_EQ(m.peak_speeds.back(), table.plant.pmax);
  EXPECT_NE(std::find(m.peak_speeds.begin(), m.peak_speeds.end(), reduced.gs.iso.worst_speed),
            m.peak_speeds.end());
  double peak_error = 0.0;
  for (double p : m.peak_speeds) {
    const size_t k = static_cast<size_t>(std::find(exact.speeds.begin(), exact.speeds.end(), p) -
                                         exact.speeds.begin());
    ASSERT_LT(k, exact.speeds.size()) << p;
    peak_error = std::max(
        peak_error, std::abs(reduced.gs.iso.per_speed[k].peak - exact.gs.iso.per_speed[k].peak));
  }
  EXPECT_NEAR(m.gs_peak_error, peak_error, 1e-9);

  // Every mode kept (2n per plane): the same model in modal coordinates, no error.
  const model::LpvPlant all = VerificationPlant(rotor, 6);
  const NominalLoops whole = CheckNominalLoops(table, full, nullptr, 1, &all);
  ASSERT_TRUE(whole.checked);
  EXPECT_LT(whole.model.gs_max_real_error, 1e-6);
  EXPECT_LT(whole.model.lq_max_real_error, 1e-6);
  EXPECT_LT(whole.model.gs_peak_error, 1e-6);
  EXPECT_LT(whole.model.lq_peak_error, 1e-6);
  EXPECT_GT(m.gs_max_real_error, 100.0 * whole.model.gs_max_real_error);
}

// The nominal loops of `table` on `rotor` with a verification model of `modes` per plane, check
// 3's full-model poles at every dense speed (first) and by the grid rule (second).
std::pair<NominalLoops, NominalLoops> NominalLoopsAllAndGrid(const GainTable& table,
                                                             const model::RotorModel& rotor,
                                                             int modes) {
  const model::LpvPlant full = model::FullModel(rotor);
  const model::LpvPlant truncated = VerificationPlant(rotor, modes);
  return {CheckNominalLoops(table, full, nullptr, 1, &truncated, FullPoles::kAll),
          CheckNominalLoops(table, full, nullptr, 1, &truncated, FullPoles::kGrid)};
}

TEST(FullPoles, TheFirstPassTakesEveryStrideThSpeedTheEndsAndTheWorst) {
  EXPECT_EQ(FullPoleSpeeds(41, 10, {}), (std::vector<size_t>{0, 10, 20, 30, 40}));
  EXPECT_EQ(FullPoleSpeeds(45, 10, {7, 99, 10}), (std::vector<size_t>{0, 7, 10, 20, 30, 40, 44}));
  EXPECT_EQ(FullPoleSpeeds(1, 10, {0}), (std::vector<size_t>{0}));
  EXPECT_TRUE(FullPoleSpeeds(0, 10, {3}).empty());
}

TEST(FullPoles, UndecidedSpeedsLieNearZeroNearTheWorstOrAreUnknown) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> v = {-5.0, -0.05, nan, -1.02, -3.0, 0.5};
  std::vector<bool> exact = {true, false, false, false, false, false};
  // error 0.01, worst exact value −1: undecided at or above −1 − 10·0.01 = −1.1.
  EXPECT_EQ(UndecidedPoleSpeeds(v, exact, 0.01, -1.0), (std::vector<size_t>{1, 2, 3, 5}));
  // A worst value above zero: the band around zero alone (−0.1).
  EXPECT_EQ(UndecidedPoleSpeeds(v, exact, 0.01, 2.0), (std::vector<size_t>{1, 2, 5}));
  // No error: only what is at or above the worst (or zero), or unknown.
  EXPECT_EQ(UndecidedPoleSpeeds(v, exact, 0.0, -1.0), (std::vector<size_t>{1, 2, 5}));
  // A speed already exact is never returned.
  exact[1] = exact[2] = true;
  EXPECT_EQ(UndecidedPoleSpeeds(v, exact, 0.01, -1.0), (std::vector<size_t>{3, 5}));
  EXPECT_EQ(ParseFullPoles("grid"), FullPoles::kGrid);
  EXPECT_EQ(ToString(ParseFullPoles("all")), "all");
  EXPECT_THAT(ErrorOf([] { ParseFullPoles("some"); }),
              HasSubstr("verification.full_poles: must be \"grid\" or \"all\", got 'some'"));
}

// full_poles = grid on the 40-node compressor (r = 3, 5 grid points: 41 dense speeds, a 12-mode
// verification model): the full model at the first-pass speeds and wherever the verification
// model does not decide, the same bits there as with every speed, the verification model's
// values elsewhere (each far enough below zero and the worst), the same worst value and verdict.
TEST(FullPolesGrid, ComputesTheFullModelOnlyWhereTheVerificationModelCannotDecide) {
  const ScopedTempDir out("fullpoles");
  const std::string rotor_path =
      std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml";
  const auto r = RunGyrosyn("fullpoles",
                            "synth --rotor '" + rotor_path +
                                "' --modes-per-plane 3 --grid 5 --solver fast --perturb-ki 0 "
                                "--perturb-kx 0 --out '" +
                                out.path() + "'",
                            "OMP_NUM_THREADS=1");
  ASSERT_EQ(r.code, 0) << r.output;
  const GainTable table = ReadGainTable(out.path() + "/gains.json");
  const model::RotorModel rotor = model::AssembleRotor(model::LoadRotorSpec(rotor_path));
  const model::LpvPlant full = model::FullModel(rotor);
  const auto [all, grid] = NominalLoopsAllAndGrid(table, rotor, 12);
  ASSERT_TRUE(all.checked);
  ASSERT_TRUE(grid.checked);
  const size_t n = all.speeds.size();
  ASSERT_EQ(n, 41u);
  EXPECT_EQ(all.model.full_poles, "all");
  EXPECT_EQ(all.model.exact_pole_speeds, 41);
  EXPECT_EQ(grid.model.full_poles, "grid");
  EXPECT_EQ(grid.model.dense_speeds, 41);
  ASSERT_EQ(grid.exact.size(), n);
  for (size_t k : {0, 10, 20, 30, 40}) EXPECT_TRUE(grid.exact[k]) << k;
  EXPECT_LT(grid.model.exact_pole_speeds, 20) << "grid saved little: the case tests less";

  const double error = std::max(grid.model.gs_max_real_error, grid.model.lq_max_real_error);
  EXPECT_GT(error, 1e-6);  // a real truncation error
  EXPECT_LE(grid.model.gs_max_real_error, all.model.gs_max_real_error);
  EXPECT_LE(grid.model.lq_max_real_error, all.model.lq_max_real_error);
  auto worst = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  double gs_worst = -1e300, lq_worst = -1e300;
  for (size_t k = 0; k < n; ++k) {
    if (!grid.exact[k]) continue;
    gs_worst = std::max(gs_worst, grid.full_gs_max_real[k]);
    lq_worst = std::max(lq_worst, grid.full_lq_max_real[k]);
  }
  int computed = 0;
  for (size_t k = 0; k < n; ++k) {
    if (grid.exact[k]) {
      ++computed;
      EXPECT_EQ(grid.full_gs_max_real[k], all.full_gs_max_real[k]) << k;
      EXPECT_EQ(grid.full_lq_max_real[k], all.full_lq_max_real[k]) << k;
    } else {
      EXPECT_EQ(grid.full_gs_max_real[k], grid.gs.per_speed_max_real[k]) << k;
      EXPECT_EQ(grid.full_lq_max_real[k], grid.lq.per_speed_max_real[k]) << k;
      EXPECT_LT(grid.full_gs_max_real[k], std::min(0.0, gs_worst) - 10.0 * error) << k;
      EXPECT_LT(grid.full_lq_max_real[k], std::min(0.0, lq_worst) - 10.0 * error) << k;
      // and the assumption behind it holds here: the true error is within the band
      EXPECT_LT(std::abs(all.full_gs_max_real[k] - grid.full_gs_max_real[k]), 10.0 * error) << k;
    }
  }
  EXPECT_EQ(computed, grid.model.exact_pole_speeds);
  EXPECT_EQ(worst(grid.full_gs_max_real), worst(all.full_gs_max_real));
  EXPECT_EQ(worst(grid.full_lq_max_real), worst(all.full_lq_max_real));

  const FullModelPoles poles = grid.poles();
  EXPECT_EQ(poles.exact, grid.exact);
  EXPECT_EQ(poles.error, error);
  EXPECT_TRUE(all.poles().exact.empty());
  VerificationOptions vopts;
  vopts.full_poles = &poles;
  const VerificationReport rep = VerifyGainTable(table, &full, vopts);
  EXPECT_EQ(rep.full_exact_speeds, computed);
  EXPECT_EQ(rep.full_max_real, worst(all.full_gs_max_real));
  EXPECT_THAT(rep.Report(), HasSubstr("(full model at " + std::to_string(computed) +
                                      " of 41 speeds, the verification model elsewhere"));
  const FullModelPoles every = all.poles();
  vopts.full_poles = &every;
  const VerificationReport exact = VerifyGainTable(table, &full, vopts);
  EXPECT_EQ(exact.full_exact_speeds, 41);
  EXPECT_EQ(exact.verdict(), rep.verdict());
  EXPECT_EQ(exact.full_stable, rep.full_stable);
  EXPECT_THAT(exact.Report(), Not(HasSubstr("(full model at")));
  // synth said the same, with the grid by default
  EXPECT_THAT(r.output, HasSubstr("(full model at " + std::to_string(computed) + " of 41 speeds"));
  EXPECT_THAT(r.output, HasSubstr("at " + std::to_string(computed) +
                                  " of 41 dense speeds (verification.full_poles = grid)"));
}

// A verification model too coarse to decide anything (the 3-node rotor at 4 of 6 modes per
// plane, errors of the size of the margins): grid computes the full model at every speed.
TEST_F(VerificationModelTest, GridFullPolesFallBackToEverySpeedWhenNothingIsDecided) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const auto [all, grid] =
      NominalLoopsAllAndGrid(table, model::AssembleRotor(model::DefaultRotorSpec()), 4);
  ASSERT_TRUE(grid.checked);
  EXPECT_EQ(grid.model.exact_pole_speeds, 41);
  EXPECT_TRUE(grid.poles().exact.empty());
  EXPECT_EQ(grid.full_gs_max_real, all.full_gs_max_real);
  EXPECT_EQ(grid.full_lq_max_real, all.full_lq_max_real);
  EXPECT_EQ(grid.model.gs_max_real_error, all.model.gs_max_real_error);
}

// RunDeploymentChecks runs the box on the verification model of the settings, and takes given
// nominal loops only when they were computed on that model.
TEST_F(VerificationModelTest, DeploymentChecksRunTheBoxOnTheVerificationModel) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  const model::LpvPlant full = model::FullModel(rotor);
  DeploymentSettings settings;
  settings.verification_modes = 4;
  settings.full_poles = FullPoles::kAll;  // the nominal row compared with the full model's
  GainTable reduced = table, exact = table;
  ASSERT_TRUE(RunDeploymentChecks(settings, rotor, full, &reduced));
  settings.verification_modes = kVerificationModesFull;
  ASSERT_TRUE(RunDeploymentChecks(settings, rotor, full, &exact));
  EXPECT_TRUE(reduced.verification_model.reduced);
  EXPECT_FALSE(exact.verification_model.reduced);
  ASSERT_TRUE(reduced.perturbation.checked);
  ASSERT_EQ(reduced.perturbation.corners.size(), 5u);

  // The nominal row carries the full model's poles (known exactly), the corners the model's.
  EXPECT_NEAR(reduced.perturbation.corners[0].gs_max_real,
              exact.perturbation.corners[0].gs_max_real, 1e-7);
  EXPECT_NEAR(reduced.perturbation.corners[0].lq_max_real,
              exact.perturbation.corners[0].lq_max_real, 1e-7);
  EXPECT_EQ(reduced.perturbation.corners[0].gs_iso.peak, reduced.iso_gs.peak);

  const std::vector<double> speeds = DenseVerificationSpeeds(table.plant.pmax, 5);
  const PerturbationSummary box4 =
      CheckBearingBox(table, rotor, 0.1, 0.2, speeds, nullptr, nullptr, 1, 4);
  bool differs = false;
  for (size_t c = 1; c < 5; ++c) {
    EXPECT_EQ(reduced.perturbation.corners[c].gs_max_real, box4.corners[c].gs_max_real) << c;
    EXPECT_EQ(reduced.perturbation.corners[c].gs_iso.peak, box4.corners[c].gs_iso.peak) << c;
    differs |=
        reduced.perturbation.corners[c].gs_max_real != exact.perturbation.corners[c].gs_max_real;
  }
  EXPECT_TRUE(differs) << "the box ran on the full model";

  // Nominal loops of the full model are not taken for a reduced check (recomputed instead).
  const NominalLoops full_loops = CheckNominalLoops(table, full);
  settings.verification_modes = 4;
  GainTable given = table;
  ASSERT_TRUE(RunDeploymentChecks(settings, rotor, full, &given, nullptr, &full_loops));
  EXPECT_TRUE(given.verification_model.reduced);
  EXPECT_EQ(given.iso_gs.peak, reduced.iso_gs.peak);
  EXPECT_THAT(DeploymentReport(given),
              HasSubstr("verification model: modal, 4 modes per plane (16 of the full model's 24"));
  // A corner whose max Re λ is within 10× the measured error of 0 is not decided by the box.
  // (The nominal row, first, has the full model's poles and is always decided.)
  double closest = 1e300;
  for (size_t i = 1; i < given.perturbation.corners.size(); ++i) {
    const PerturbationCorner& c = given.perturbation.corners[i];
    closest = std::min({closest, std::abs(c.gs_max_real), std::abs(c.lq_max_real)});
  }
  ASSERT_GT(closest, 0.0);
  given.verification_model.gs_max_real_error = 0.0;
  given.verification_model.lq_max_real_error = 0.09 * closest;
  EXPECT_THAT(DeploymentReport(given), Not(HasSubstr("UNDECIDED")));
  given.verification_model.lq_max_real_error = 0.0;
  given.verification_model.gs_max_real_error = 0.11 * closest;  // the larger error counts
  EXPECT_THAT(DeploymentReport(given), HasSubstr("UNDECIDED, peak"));
  EXPECT_THAT(DeploymentReport(given), HasSubstr("check with --verification-modes full"));
  EXPECT_THAT(DeploymentReport(exact), Not(HasSubstr("UNDECIDED")));
}

TEST(VerificationModelKey, JobFileAcceptsAutoFullOrAModeCount) {
  EXPECT_EQ(ParseJobToml("", "job.toml").design.deployment.verification_modes,
            kVerificationModesAuto);
  EXPECT_EQ(ParseJobToml("[verification]\nmodel_modes = \"full\"\n", "job.toml")
                .design.deployment.verification_modes,
            kVerificationModesFull);
  const JobSpec twelve = ParseJobToml("[verification]\nmodel_modes = 12\n", "job.toml");
  EXPECT_EQ(twelve.design.deployment.verification_modes, 12);
  EXPECT_EQ(ParseJobJson(twelve.ToJson(), "job.json").design.deployment.verification_modes, 12);
  EXPECT_THAT(ErrorOf([] { ParseJobToml("[verification]\nmodel_modes = \"half\"\n", "j.toml"); }),
              HasSubstr("j.toml:2: key 'verification.model_modes': must be an integer ≥ 1, "
                        "\"auto\" or \"full\", got 'half'"));
  EXPECT_THAT(ErrorOf([] { ParseJobToml("[verification]\nmodel_modes = 0\n", "j.toml"); }),
              HasSubstr("j.toml:2: key 'verification.model_modes'"));
  EXPECT_THAT(ErrorOf([] { ParseJobToml("[verification]\nmodel_modes = 2.5\n", "j.toml"); }),
              HasSubstr("j.toml:2: key 'verification.model_modes'"));
  EXPECT_EQ(ParseJobToml("", "job.toml").design.deployment.full_poles, FullPoles::kGrid);
  const JobSpec every = ParseJobToml("[verification]\nfull_poles = \"all\"\n", "job.toml");
  EXPECT_EQ(every.design.deployment.full_poles, FullPoles::kAll);
  EXPECT_EQ(ParseJobJson(every.ToJson(), "job.json").design.deployment.full_poles, FullPoles::kAll);
  EXPECT_THAT(ErrorOf([] { ParseJobToml("[verification]\nfull_poles = \"most\"\n", "j.toml"); }),
              HasSubstr("j.toml:2: key 'verification.full_poles'"));
}

TEST_F(VerificationModelTest, SynthAndVerifyTakeTheFlagAndGainsJsonReportsTheModel) {
  nlohmann::json stored;
  std::ifstream((Dir() / "gains.json").string()) >> stored;
  ASSERT_TRUE(stored.contains("verification_model"));
  EXPECT_EQ(stored["verification_model"]["kind"], "full");  // auto, 24 states
  EXPECT_EQ(stored["verification_model"]["states"], 24);

  const ScopedTempDir out("vmodel_cli");
  const auto r =
      RunGyrosyn("vmodel_cli",
                 "synth --grid 5 --solver fast --verification-modes 5 --out '" + out.path() + "'",
                 "OMP_NUM_THREADS=1");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("verification model: modal, 5 modes per plane"));
  nlohmann::json j;
  std::ifstream((fs::path(out.path()) / "gains.json").string()) >> j;
  const nlohmann::json& vm = j["verification_model"];
  EXPECT_EQ(vm["kind"], "modal");
  EXPECT_EQ(vm["modes_per_plane"], 5);
  EXPECT_EQ(vm["states"], 20);
  EXPECT_EQ(vm["full_states"], 24);
  EXPECT_GE(vm["gs_max_real_error"].get<double>(), 0.0);
  EXPECT_EQ(vm["peak_speeds"].front(), 0.0);
  // full_poles = grid by default; on this 3-node rotor the verification model decides no speed
  // (its error is of the size of the margins), so every one is the full model's.
  EXPECT_EQ(vm["full_poles"], "grid");
  EXPECT_EQ(vm["dense_speeds"], 41);
  EXPECT_EQ(vm["exact_pole_speeds"], 41);
  EXPECT_THAT(r.output, HasSubstr("at every dense speed"));
  // check 3 is the full model's whatever the verification model
  EXPECT_NEAR(j["verification"]["full_max_real"].get<double>(),
              stored["verification"]["full_max_real"].get<double>(), 1e-7);

  const auto v = RunGyrosyn(
      "vmodel_cli",
      "verify --gains '" + (Dir() / "gains.json").string() + "' --verification-modes 4 --json",
      "OMP_NUM_THREADS=1");
  ASSERT_EQ(v.code, 0) << v.output;
  EXPECT_THAT(v.output, HasSubstr("\"modes_per_plane\": 4"));

  const auto bad = RunGyrosyn(
      "vmodel_cli", "synth --grid 5 --verification-modes 9 --out '" + out.path() + "/bad'");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("command line: --verification-modes: must be an integer in "
                                    "[r, 2n] = [3, 6]"));
  EXPECT_FALSE(fs::exists(fs::path(out.path()) / "bad" / "gains.json"));
  // In a job file: FILE:LINE, before anything is solved; below the design's r as well.
  const fs::path job = fs::path(out.path()) / "job.toml";
  std::ofstream(job.string()) << "[reduction]\nmodes_per_plane = 4\n\n[verification]\n"
                                 "model_modes = 3\n";
  const auto low =
      RunGyrosyn("vmodel_cli", "synth --job '" + job.string() + "' --out '" + out.path() + "/low'");
  EXPECT_EQ(low.code, 2) << low.output;
  EXPECT_THAT(low.output, HasSubstr(job.string() + ":5: key 'verification.model_modes': must be "
                                                   "an integer in [r, 2n] = [4, 6]"));
  EXPECT_THAT(low.output, HasSubstr("got 3"));
  EXPECT_FALSE(fs::exists(fs::path(out.path()) / "low" / "gains.json"));
  // verify without the flag checks on the model the file records.
  const auto as_stored = RunGyrosyn(
      "vmodel_cli", "verify --gains '" + out.path() + "/gains.json' --json", "OMP_NUM_THREADS=1");
  ASSERT_EQ(as_stored.code, 0) << as_stored.output;
  EXPECT_THAT(as_stored.output, HasSubstr("\"modes_per_plane\": 5"));
  EXPECT_THAT(as_stored.output, HasSubstr("\"full_poles\": \"grid\""));
  const auto every = RunGyrosyn(
      "vmodel_cli", "verify --gains '" + out.path() + "/gains.json' --full-poles all --json",
      "OMP_NUM_THREADS=1");
  ASSERT_EQ(every.code, 0) << every.output;
  EXPECT_THAT(every.output, HasSubstr("\"full_poles\": \"all\""));
  const auto some =
      RunGyrosyn("vmodel_cli", "verify --gains '" + out.path() + "/gains.json' --full-poles some");
  EXPECT_EQ(some.code, 2) << some.output;
  EXPECT_THAT(some.output, HasSubstr("--full-poles"));
  // A recorded model that is not one is bad input, named by its key.
  nlohmann::json edited = j;
  edited["verification_model"]["kind"] = "half";
  const std::string edited_path = out.path() + "/edited.json";
  std::ofstream(edited_path) << edited.dump();
  const auto bad_kind = RunGyrosyn("vmodel_cli", "verify --gains '" + edited_path + "'");
  EXPECT_EQ(bad_kind.code, 2) << bad_kind.output;
  EXPECT_THAT(bad_kind.output,
              HasSubstr("key 'verification_model.kind': must be \"full\" or \"modal\""));
  edited = j;
  edited["verification_model"]["full_poles"] = "most";
  std::ofstream(edited_path) << edited.dump();
  const auto bad_poles = RunGyrosyn("vmodel_cli", "verify --gains '" + edited_path + "'");
  EXPECT_EQ(bad_poles.code, 2) << bad_poles.output;
  EXPECT_THAT(bad_poles.output, HasSubstr("key 'verification_model.full_poles': must be \"grid\" "
                                          "or \"all\""));
  const auto word = RunGyrosyn("vmodel_cli", "verify --gains '" + (Dir() / "gains.json").string() +
                                                 "' --verification-modes some");
  EXPECT_EQ(word.code, 2) << word.output;
  EXPECT_THAT(word.output, HasSubstr("--verification-modes: must be an integer ≥ 1, auto or full, "
                                     "got 'some'"));
  const auto high = RunGyrosyn("vmodel_cli", "verify --gains '" + (Dir() / "gains.json").string() +
                                                 "' --verification-modes 7");
  EXPECT_EQ(high.code, 2) << high.output;
  EXPECT_THAT(high.output, HasSubstr("command line: --verification-modes: must be an integer in"));
}

}  // namespace
}  // namespace gyrosyn::synthesis
