// Automatic order selection (reduction.modes_per_plane = "auto", docs/synthesis.md): the first
// order from the cutoff, the search up to a loop that is stable on the full model with margin,
// its record, the failure when no order works, the value rules; and the LQ baseline's design
// speed (synthesis.lq_speed). Small grids keep it fast; the verdicts are checked against the
// full-model verification of the same outcome, not against stored numbers.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/design.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

DesignSettings AutoSettings(int grid) {
  DesignSettings s;
  s.reduction.automatic_order = true;
  s.synthesis.grid_points = grid;
  s.synthesis.solver = "fast";  // the structured solver: seconds, not minutes, at r = 6
  return s;
}

const model::RotorModel& Mbc500() {
  static const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  return rotor;
}
const model::RotorModel& Heavy() {
  static const model::RotorModel rotor = model::AssembleRotor(model::HeavyDiskRotorSpec());
  return rotor;
}

// Every trial before the accepted one was rejected for the reason recorded, the accepted one
// is the outcome's order and matches its own full-model verification.
void ExpectConsistentSearch(const DesignOutcome& d, double margin) {
  ASSERT_TRUE(d.ok()) << d.status.message();
  ASSERT_FALSE(d.order_selection.empty());
  EXPECT_EQ(d.table.order_selection.size(), d.order_selection.size());
  const OrderTrial& chosen = d.order_selection.back();
  EXPECT_TRUE(chosen.full_stable);
  EXPECT_EQ(chosen.modes_per_plane, d.plant.modes_per_plane);
  EXPECT_EQ(chosen.full_max_real, d.verification.full_max_real);
  EXPECT_LE(d.verification.full_max_real, -margin);
  EXPECT_EQ(chosen.gamma, d.table.gamma);
  for (size_t i = 0; i + 1 < d.order_selection.size(); ++i) {
    const OrderTrial& t = d.order_selection[i];
    EXPECT_FALSE(t.full_stable);
    EXPECT_EQ(t.modes_per_plane, d.order_selection.front().modes_per_plane + static_cast<int>(i));
    EXPECT_TRUE(!std::isfinite(t.full_max_real) || t.full_max_real > -margin) << t.full_max_real;
    EXPECT_FALSE(t.note.empty());
  }
}

// MBC500: the two AMB-unstable rigid modes and the first bending mode (1042 rad/s) lie below
// p_max = 1571 rad/s, the second (2306) above: the search starts at the paper's r = 3.
TEST(OrderSelection, Mbc500StartsAtThreeFromTheCutoffAndAcceptsIt) {
  const DesignOutcome d = DesignController(Mbc500(), AutoSettings(5));
  ExpectConsistentSearch(d, 1.0);
  EXPECT_EQ(d.order_selection.front().modes_per_plane, 3);
  // The full-model verification of r = 3 is stable with margin (max Re λ ≈ −3.9 s⁻¹ at grid
  // 21), so the search stops at once.
  EXPECT_EQ(d.plant.modes_per_plane, 3);
  EXPECT_EQ(d.order_selection.size(), 1u);
}

TEST(OrderSelection, ALowerCutoffStartsLower) {
  DesignSettings s = AutoSettings(2);
  s.reduction.cutoff = 500.0;          // only the two unstable rigid modes are below
  s.reduction.stability_margin = 1e9;  // reject everything: the search visits every order
  const DesignOutcome d = DesignController(Mbc500(), s);
  EXPECT_FALSE(d.ok());
  EXPECT_EQ(d.status.code(), StatusCode::kNoStabilisingSolution);
  ASSERT_EQ(d.order_selection.size(), 5u);  // r = 2 … 6
  EXPECT_EQ(d.order_selection.front().modes_per_plane, 2);
  EXPECT_EQ(d.order_selection.back().modes_per_plane, 6);
  EXPECT_THAT(d.status.message(), HasSubstr("no order r in [2, 6]"));
  EXPECT_THAT(d.status.message(), HasSubstr("order search"));
}

// Heavy disk: both bending modes (999.5, 1137.9 rad/s) are below p_max, so the search starts at
// r = 4 and raises r until the GS loop is stable on the full model.
TEST(OrderSelection, HeavyDiskFindsAnOrderWhoseGsLoopIsStableOnTheFullModel) {
  const DesignOutcome d = DesignController(Heavy(), AutoSettings(5));
  ExpectConsistentSearch(d, 1.0);
  EXPECT_EQ(d.order_selection.front().modes_per_plane, 4);
  EXPECT_TRUE(d.verification.full_stable);
  std::printf("heavy disk: chosen r = %d, GS full max Re %.4g, LQ(%g) full max Re %.4g (%s)\n",
              d.plant.modes_per_plane, d.verification.full_max_real, d.table.lq.p,
              d.verification.lq_full_max_real,
              d.verification.lq_full_stable ? "stable" : "unstable");
}

TEST(OrderSelection, FixedOrderRecordsNoSearch) {
  DesignSettings s;
  s.synthesis.grid_points = 3;
  s.reduction.modes_per_plane = 2;
  const DesignOutcome d = DesignController(Mbc500(), s);
  ASSERT_TRUE(d.ok()) << d.status.message();
  EXPECT_TRUE(d.order_selection.empty());
  EXPECT_TRUE(d.table.order_selection.empty());
}

TEST(OrderSelection, ValueRules) {
  auto field_of = [](const DesignSettings& s) {
    const auto errors = s.Check();
    return errors.empty() ? std::string() : errors.front().field;
  };
  DesignSettings s = AutoSettings(3);
  EXPECT_EQ(field_of(s), "");
  s.reduction.modes_per_plane = 0;  // ignored with auto
  EXPECT_EQ(field_of(s), "");
  for (double bad : {0.0, -5.0, std::nan(""), HUGE_VAL}) {
    DesignSettings c = AutoSettings(3);
    c.reduction.cutoff = bad;
    EXPECT_EQ(field_of(c), "reduction.cutoff") << bad;
  }
  for (double bad : {-1.0, std::nan("")}) {
    DesignSettings c = AutoSettings(3);
    c.reduction.stability_margin = bad;
    EXPECT_EQ(field_of(c), "reduction.stability_margin") << bad;
  }
  for (double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    DesignSettings c;
    c.synthesis.lq_speed = bad;
    EXPECT_EQ(field_of(c), "synthesis.lq_speed") << bad;
  }
  DesignSettings fixed;
  fixed.reduction.modes_per_plane = 0;
  EXPECT_EQ(field_of(fixed), "reduction.modes_per_plane");
}

TEST(LqSpeed, DefaultIsThePapersAndTheBaselineIsDesignedAtTheGivenSpeed) {
  EXPECT_EQ(SynthesisOptions{}.lq_speed, kConventionalSpeed);
  EXPECT_EQ(kConventionalSpeed, 1042.0);
  DesignSettings s;
  s.synthesis.grid_points = 3;
  s.reduction.modes_per_plane = 2;
  s.synthesis.lq_speed = 500.0;
  const DesignOutcome d = DesignController(Mbc500(), s);
  ASSERT_TRUE(d.ok()) << d.status.message();
  EXPECT_EQ(d.table.lq.p, 500.0);
  const ConventionalLq ref = DesignConventionalLq(d.plant, s.synthesis.weights, 500.0);
  ASSERT_TRUE(ref.ok());
  EXPECT_TRUE(d.table.lq.K.isApprox(ref.K, 1e-12));
  s.synthesis.lq_speed = 1572.0;  // above p_max = 1571
  EXPECT_THROW(DesignController(Mbc500(), s), std::invalid_argument);
}

// --- the job keys and the CLI ------------------------------------------------------------------

using cli_test::RunGyrosyn;
using cli_test::RunResult;

TEST(OrderSelectionJob, AutoRoundTripsThroughTheJobFormats) {
  const JobSpec job = ParseJobToml(
      "[reduction]\nmodes_per_plane = \"auto\"\ncutoff = 1200.0\nstability_margin = 2.5\n"
      "[synthesis]\nlq_speed = 900.0\n",
      "job.toml", "");
  EXPECT_TRUE(job.design.reduction.automatic_order);
  ASSERT_TRUE(job.design.reduction.cutoff.has_value());
  EXPECT_EQ(*job.design.reduction.cutoff, 1200.0);
  EXPECT_EQ(job.design.reduction.stability_margin, 2.5);
  EXPECT_EQ(job.design.synthesis.lq_speed, 900.0);
  const JobSpec again = ParseJobToml(job.ToToml(), "again.toml", "");
  EXPECT_TRUE(again.design.reduction.automatic_order);
  EXPECT_EQ(*again.design.reduction.cutoff, 1200.0);
  EXPECT_EQ(again.design.synthesis.lq_speed, 900.0);
  const JobSpec json_job = ParseJobJson(job.ToJson(), "job.json", "");
  EXPECT_TRUE(json_job.design.reduction.automatic_order);
  // Without the key the cutoff stays unset (p_max) and is not written.
  EXPECT_FALSE(JobSpec{}.ToJson()["reduction"].contains("cutoff"));
}

TEST(OrderSelectionCli, BadValuesExitTwoNamingTheKey) {
  cli_test::ScopedTempDir dir("order_cli_bad");
  const fs::path job = fs::path(dir.path()) / "job.toml";
  struct Case {
    std::string toml, message;
  };
  for (const Case& c : {
           Case{"[reduction]\nmodes_per_plane = \"automatic\"\n",
                ":2: key 'reduction.modes_per_plane': must be an integer ≥ 1 or \"auto\""},
           Case{"[reduction]\nmodes_per_plane = \"auto\"\ncutoff = 0.0\n",
                ":3: key 'reduction.cutoff': must be a finite frequency > 0"},
           Case{"[reduction]\nmodes_per_plane = \"auto\"\ncutoff = -3.0\n",
                ":3: key 'reduction.cutoff'"},
           Case{"[reduction]\nmodes_per_plane = \"auto\"\nstability_margin = -1.0\n",
                ":3: key 'reduction.stability_margin': must be a finite number ≥ 0"},
           Case{"[synthesis]\nlq_speed = 2000.0\n",
                ":2: key 'synthesis.lq_speed': must lie in [0, p_max] = [0, 1571]"},
           Case{"[synthesis]\nlq_speed = -1.0\n", ":2: key 'synthesis.lq_speed'"},
       }) {
    { std::ofstream(job) << c.toml; }
    const RunResult r = RunGyrosyn(
        "order_cli", "synth --job '" + job.string() + "' --out '" + dir.path() + "/out'");
    EXPECT_EQ(r.code, 2) << c.toml << r.output;
    EXPECT_THAT(r.output, HasSubstr(job.string() + c.message)) << c.toml;
    EXPECT_FALSE(fs::exists(fs::path(dir.path()) / "out" / "gains.json"));
  }
  const RunResult flag = RunGyrosyn("order_cli", "synth --modes-per-plane auto --cutoff 0");
  EXPECT_EQ(flag.code, 2) << flag.output;
  EXPECT_THAT(flag.output, HasSubstr("command line: --cutoff"));
  const RunResult text = RunGyrosyn("order_cli", "synth --modes-per-plane three");
  EXPECT_EQ(text.code, 2) << text.output;
}

TEST(OrderSelectionCli, AutoRecordsTheSearchInGainsJson) {
  cli_test::ScopedTempDir dir("order_cli_ok");
  const RunResult r =
      RunGyrosyn("order_cli", "synth --modes-per-plane auto --grid 5 --out '" + dir.path() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("order search"));
  std::ifstream in(fs::path(dir.path()) / "gains.json");
  const nlohmann::json g = nlohmann::json::parse(in);
  ASSERT_TRUE(g.contains("order_selection"));
  const auto& trials = g["order_selection"];
  ASSERT_GE(trials.size(), 1u);
  EXPECT_EQ(trials.back()["modes_per_plane"], g["modes_per_plane"]);
  EXPECT_EQ(trials.back()["full_stable"], true);
  for (const char* key : {"modes_per_plane", "gamma", "full_max_real", "full_stable", "seconds"}) {
    EXPECT_TRUE(trials.front().contains(key)) << key;
  }
  // The file reads back (gyrosyn verify) with the search in it.
  const RunResult v = RunGyrosyn("order_cli", "verify --gains '" + dir.path() + "/gains.json'");
  EXPECT_EQ(v.code, 0) << v.output;
}

TEST(OrderSelectionCli, NoOrderWorksExitsOneWithTheTable) {
  cli_test::ScopedTempDir dir("order_cli_none");
  // Cutoff above every mode: only r = 6 is tried; an unreachable margin rejects it.
  const RunResult r = RunGyrosyn("order_cli",
                                 "synth --modes-per-plane auto --cutoff 1e5 --order-margin 1e9 "
                                 "--grid 3 --solver fast --out '" +
                                     dir.path() + "'");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no order r in [6, 6]"));
  EXPECT_THAT(r.output, HasSubstr("order search"));
  EXPECT_FALSE(fs::exists(fs::path(dir.path()) / "gains.json"));
}

}  // namespace
}  // namespace gyrosyn::synthesis
