// `gyrosyn tune` end to end on a small problem (r = 3, grid 5, fast solver, 7 response speeds):
// tune.json contents, tuned.toml accepted by `gyrosyn synth --job` and reproducing the best γ,
// bit-identical reruns (timings aside), exit 1 with "no feasible weights found", exit 2 for bad
// bounds / algorithm / flags with nothing written.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "cli_test_util.h"

#include "gyrosyn/jobs/job.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

using gyrosyn::cli_test::RunResult;
RunResult RunGyrosyn(const std::string& args, const std::string& env = "") {
  return gyrosyn::cli_test::RunGyrosyn("tune_cli", args, env);
}
fs::path TempDir(const std::string& name) {
  return gyrosyn::cli_test::TempDir("tune_cli_test", name);
}

json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

json WithoutSeconds(json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [k, v] : j.items()) v = WithoutSeconds(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = WithoutSeconds(v);
  }
  return j;
}

// A small job with bounds on two weights.
fs::path WriteSmallJob(const fs::path& dir, const std::string& extra_tuning = "") {
  const fs::path job = dir / "job.toml";
  std::ofstream(job) << "[reduction]\nmodes_per_plane = 3\n\n"
                     << "[synthesis]\ngrid_points = 5\nsolver = \"fast\"\n\n"
                     << "[tuning]\nresponse_points = 7\n"
                     << "displacement_ref = [2e-5, 5e-4]\nvelocity_ref = [0.02, 1.0]\n"
                     << extra_tuning;
  return job;
}

TEST(TuneCliTest, WritesHistoryAndATunedJobThatSynthReproduces) {
  const fs::path dir = TempDir("ok");
  const fs::path job = WriteSmallJob(dir);
  const fs::path out = dir / "out";
  const RunResult r = RunGyrosyn("tune --job '" + job.string() +
                                 "' --algorithm sbplx --max-evals 6 --out '" + out.string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("eval 1/6"));
  EXPECT_THAT(r.output, HasSubstr("best"));
  const json t = ReadJson(out / "tune.json");
  EXPECT_EQ(t["algorithm"], "sbplx");
  EXPECT_EQ(t["objective"], "response");
  EXPECT_TRUE(t["feasible"].get<bool>());
  ASSERT_TRUE(t["history"].is_array());
  EXPECT_EQ(t["evaluations"].get<size_t>(), t["history"].size());
  EXPECT_LE(t["history"].size(), 6u);
  EXPECT_FALSE(t["stop_reason"].get<std::string>().empty());
  for (const auto& e : t["history"]) {
    for (const char* k : {"weights", "objective", "constraints", "feasible", "seconds"}) {
      EXPECT_TRUE(e.contains(k)) << k;
    }
  }
  const double best = t["best"]["objective"].get<double>();
  EXPECT_LE(best, t["start"]["objective"].get<double>());
  EXPECT_EQ(t["best_weights"], t["best"]["weights"]);

  // tuned.toml: a job synth accepts, with the best weights, reproducing the best γ (exactly the
  // cold confirmation run; the warm-started evaluation to solver tolerance).
  ASSERT_TRUE(fs::is_regular_file(out / "tuned.toml"));
  const gyrosyn::synthesis::JobSpec tuned =
      gyrosyn::synthesis::LoadJobFile((out / "tuned.toml").string());
  EXPECT_EQ(tuned.design.synthesis.weights.displacement_ref,
            t["best"]["weights"]["displacement_ref"].get<double>());
  EXPECT_EQ(tuned.design.synthesis.weights.velocity_ref,
            t["best"]["weights"]["velocity_ref"].get<double>());
  EXPECT_EQ(tuned.design.reduction.modes_per_plane, 3);
  const RunResult s = RunGyrosyn("synth --job '" + (out / "tuned.toml").string() + "' --out '" +
                                 (dir / "synth").string() + "'");
  ASSERT_EQ(s.code, 0) << s.output;
  const double gamma = ReadJson(dir / "synth" / "gains.json")["gamma"].get<double>();
  EXPECT_EQ(gamma, t["confirmation"]["gamma"].get<double>());
  EXPECT_NEAR(gamma, t["best"]["gamma"].get<double>(), 1e-5 * gamma);

  // The same start again: the same tune.json except timings.
  const RunResult r2 =
      RunGyrosyn("tune --job '" + job.string() + "' --algorithm sbplx --max-evals 6 --out '" +
                 (dir / "again").string() + "'");
  ASSERT_EQ(r2.code, 0) << r2.output;
  EXPECT_EQ(WithoutSeconds(ReadJson(dir / "again" / "tune.json")), WithoutSeconds(t));
  fs::remove_all(dir);
}

TEST(TuneCliTest, ImpossibleCurrentLimitExitsOneWithNoFeasibleWeights) {
  const fs::path dir = TempDir("infeasible");
  const fs::path job = WriteSmallJob(dir);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::ofstream(out / "tuned.toml") << "# stale\n";
  const RunResult r =
      RunGyrosyn("tune --job '" + job.string() + "' --current-limit 1e-9 --max-evals 2 --out '" +
                 out.string() + "'");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no feasible weights found"));
  const json t = ReadJson(out / "tune.json");
  EXPECT_FALSE(t["feasible"].get<bool>());
  EXPECT_TRUE(t["best"].is_null());
  EXPECT_FALSE(fs::exists(out / "tuned.toml"));
  fs::remove_all(dir);
}

TEST(TuneCliTest, BadInputExitsTwoNamingTheKeyOrFlagAndWritesNothing) {
  const fs::path dir = TempDir("bad");
  const fs::path out = dir / "out";
  struct Case {
    std::string job_tuning, flags, message;
  };
  for (const Case& c : {
           Case{"", "--algorithm cmaes", "--algorithm: must be one of"},
           Case{"", "--objective h2", "--objective: must be one of"},
           Case{"", "--max-evals 0", "--max-evals: must be an integer ≥ 1"},
           Case{"", "--current-limit -1", "--current-limit: must be a finite number ≥ 0"},
           Case{"current_ref = [1.0, 0.1]\n", "", "key 'tuning.current_ref'"},
           Case{"current_ref = [0.0, 1.0]\n", "", "> 0"},
           Case{"current_ref = [1.0, 2.0]\n", "", "must lie inside the bounds"},
           Case{"current_ref = 0.5\n", "", "must be an array [lower, upper]"},
           Case{"algorithm = \"simplex\"\n", "", "key 'tuning.algorithm'"},
       }) {
    const fs::path job = WriteSmallJob(dir, c.job_tuning);
    const RunResult r = RunGyrosyn("tune --job '" + job.string() + "' " + c.flags + " --out '" +
                                   out.string() + "'");
    EXPECT_EQ(r.code, 2) << c.job_tuning << c.flags << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.job_tuning << c.flags;
    EXPECT_FALSE(fs::exists(out)) << c.job_tuning << c.flags;
  }
  fs::remove_all(dir);
}

}  // namespace
