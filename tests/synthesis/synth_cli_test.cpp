// `gyrosyn synth` / `gyrosyn verify` end to end on small configurations (r = 2, grid 3): exit
// codes (0 / 1 computation failed / 2 bad input), files written only on success,
// docs/cli.md#exit-codes-and-errors keys, job file + flag precedence, verify re-running from the
// file alone.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

using gyrosyn::cli_test::RunResult;
RunResult RunGyrosyn(const std::string& args, const std::string& env = "") {
  return gyrosyn::cli_test::RunGyrosyn("synth_cli", args, env);
}
fs::path TempDir(const std::string& name) {
  return gyrosyn::cli_test::TempDir("synth_cli_test", name);
}

bool AnyGainsFile(const fs::path& dir) {
  for (const char* f : {"gains.json", "gains.mat", "gains.csv", "gains.h"}) {
    if (fs::exists(dir / f)) return true;
  }
  return false;
}

const std::string kSmall = " --modes-per-plane 2 --grid 3";

TEST(SynthCliTest, BadFlagsExitTwoWithAMessageAndWriteNothing) {
  const fs::path dir = TempDir("bad_flags");
  const std::string out = " --out '" + (dir / "out").string() + "'";
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{"--grid 1", "--grid: must be an integer ≥ 2"},
        Case{"--rate -1", "--rate: must be a finite number ≥ 0"},
        Case{"--lyapunov quadratic", "--lyapunov: must be one of"},
        Case{"--gamma-mode h2", "--gamma-mode: must be one of"},
        Case{"--method svd", "--method: must be one of"},
        Case{"--solver mosek", "--solver: must be one of"},
        Case{"--threads 0", "--threads: must be an integer in [1, 256]"},
        Case{"--threads 257", "--threads: must be an integer in [1, 256]"},
        Case{"--modes-per-plane 0", "--modes-per-plane"},
        Case{"--modes-per-plane 7", "must be an integer in [1, 6]"}, Case{"--grid abc", "grid"},
        Case{"--rotor /nonexistent/rotor.toml", "/nonexistent/rotor.toml"},
        Case{"--job /nonexistent/job.toml", "/nonexistent/job.toml"}}) {
    const RunResult r = RunGyrosyn("synth " + c.args + out);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
    EXPECT_FALSE(fs::exists(dir / "out")) << c.args;
  }
  fs::remove_all(dir);
}

TEST(SynthCliTest, BadJobKeysExitTwoNamingFileLineAndKey) {
  const fs::path dir = TempDir("bad_job");
  const fs::path job = dir / "job.toml";
  { std::ofstream(job) << "[synthesis]\ngrid_points = 1\n"; }
  RunResult r =
      RunGyrosyn("synth --job '" + job.string() + "' --out '" + (dir / "out").string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(job.string() + ":2: key 'synthesis.grid_points': must be an "
                                                 "integer ≥ 2"));
  { std::ofstream(job) << "[synthesis]\nstructure = \"affine\"\n"; }
  r = RunGyrosyn("synth --job '" + job.string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("unknown key"));
  { std::ofstream(job) << "[reduction]\nmodes_per_plane = 40\n"; }
  r = RunGyrosyn("synth --job '" + job.string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(job.string() + ":2: key 'reduction.modes_per_plane'"));
  EXPECT_FALSE(AnyGainsFile(dir / "out"));
  fs::remove_all(dir);
}

// A backend that cannot run (its program is not on PATH) is a computation failure: exit 1, the
// solver's status in the message, and no gains.* written.
TEST(SynthCliTest, SolverFailureExitsOneAndWritesNothing) {
  const fs::path dir = TempDir("solver_failure");
  const RunResult r = RunGyrosyn("synth" + kSmall + " --solver csdp --out '" + dir.string() + "'",
                                 "env PATH=/nonexistent-gyrosyn-path");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("status unavailable"));
  EXPECT_THAT(r.output, HasSubstr("no gains files written"));
  EXPECT_FALSE(AnyGainsFile(dir));
  fs::remove_all(dir);
}

TEST(SynthCliTest, SmallSynthesisWritesTheFilesAndVerifyReRunsFromThem) {
  const fs::path dir = TempDir("ok");
  const fs::path sdpa = dir / "lmi.dat-s";
  const RunResult r = RunGyrosyn("synth" + kSmall + " --out '" + dir.string() +
                                 "' --export-sdpa '" + sdpa.string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("lower bound"));
  EXPECT_THAT(r.output, HasSubstr("verification on 21 speeds"));
  for (const char* f : {"gains.json", "gains.mat", "gains.csv", "gains.h", "verification.png"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  }
  EXPECT_THAT(r.output, Not(HasSubstr("warning: verification.png")));
  EXPECT_GT(fs::file_size(sdpa), 0u);

  json j;
  std::ifstream(dir / "gains.json") >> j;
  for (const char* key : {"gamma", "gamma_lower_bound", "lyapunov", "gamma_mode", "modes_per_plane",
                          "states", "grid", "rate", "solver", "schedule", "verification", "lq"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["modes_per_plane"], 2);
  EXPECT_EQ(j["states"], 8);
  EXPECT_EQ(j["grid"].size(), 3u);
  EXPECT_EQ(j["schedule"].size(), 3u);
  EXPECT_EQ(j["lyapunov"], "affine");
  EXPECT_EQ(j["solver"]["status"], "optimal");
  EXPECT_GE(j["gamma"].get<double>(), j["gamma_lower_bound"].get<double>() * (1 - 1e-6));
  EXPECT_LT(j["verification"]["reduced_max_real"].get<double>(), 0.0);
  EXPECT_EQ(j["lq"]["p"], 1042.0);
  // Where the time went: every stage ≥ 0, the solve's share covers the solver's own seconds,
  // and the total is their sum; the report prints the same line.
  const json& st = j["stage_seconds"];
  double sum = 0.0;
  for (const char* stage : {"reduction", "solve", "lower_bound", "observers", "lq", "nominal_loops",
                            "verification", "deployment"}) {
    ASSERT_TRUE(st.contains(stage)) << stage;
    EXPECT_GE(st[stage].get<double>(), 0.0) << stage;
    sum += st[stage].get<double>();
  }
  EXPECT_GE(st["solve"].get<double>(), j["solver"]["seconds"].get<double>());
  EXPECT_GT(st["deployment"].get<double>(), 0.0);  // ISO margins and the bearing box ran
  EXPECT_NEAR(st["total"].get<double>(), sum, 1e-9 * (1.0 + sum));
  EXPECT_THAT(r.output, HasSubstr(" s: reduction "));
  const bool full_stable = j["verification"]["full_stable"].get<bool>();
  EXPECT_EQ(full_stable, j["verification"]["full_max_real"].get<double>() < 0.0);
  if (!full_stable) {
    EXPECT_THAT(r.output, HasSubstr("SPILLOVER"));
  }

  // gains.h of a real run compiles as C99.
  if (std::system("cc --version > /dev/null 2>&1") == 0) {
    {
      std::ofstream(dir / "use.c")
          << "#include \"gains.h\"\nint f(double p) { double K[GYROSYN_NU][GYROSYN_N], "
             "L[GYROSYN_N][GYROSYN_NY]; gyrosyn_gain_at(p, K, L); return K[0][0] > 0; }\n";
    }
    EXPECT_EQ(std::system(("cc -std=c99 -Wall -Werror -c -I'" + dir.string() + "' '" +
                           (dir / "use.c").string() + "' -o '" + (dir / "use.o").string() + "'")
                              .c_str()),
              0);
  }

  // verify re-runs from the file alone and agrees with what synth stored.
  const RunResult v = RunGyrosyn("verify --gains '" + (dir / "gains.json").string() + "' --json");
  const bool lmi_ok = j["verification"]["lmi_ok"].get<bool>();
  EXPECT_EQ(v.code, full_stable ? 0 : 1) << v.output;
  const json vj = json::parse(v.output);
  EXPECT_EQ(vj["verdict"], !full_stable ? "failed" : (lmi_ok ? "passed" : "not_certified"));
  // --strict also fails on LMI violations between grid points.
  const RunResult strict =
      RunGyrosyn("verify --strict --gains '" + (dir / "gains.json").string() + "' --json");
  EXPECT_EQ(strict.code, full_stable && lmi_ok ? 0 : 1) << strict.output;
  EXPECT_EQ(vj["full_stable"], full_stable);
  EXPECT_NEAR(vj["reduced_max_real"].get<double>(),
              j["verification"]["reduced_max_real"].get<double>(), 1e-9);
  EXPECT_NEAR(vj["full_max_real"].get<double>(), j["verification"]["full_max_real"].get<double>(),
              1e-9);
  const RunResult text = RunGyrosyn("verify --gains '" + (dir / "gains.json").string() + "'");
  EXPECT_THAT(text.output, HasSubstr("verdict"));
  fs::remove_all(dir);
}

TEST(SynthCliTest, ProgressLinesArriveWhileTheJobRuns) {
  // Piped to a file or a batch log, stdout is block-buffered: each progress line must be
  // flushed, so the first one is readable before the job has written its files.
  const fs::path dir = TempDir("progress");
  const std::string cmd = "'" + std::string(GYROSYN_EXECUTABLE) + "' synth" + kSmall +
                          " --solver fast --out '" + dir.string() + "' 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char line[4096] = {0};
  ASSERT_NE(std::fgets(line, sizeof line, pipe), nullptr);
  const bool written_before = fs::exists(dir / "gains.json");
  std::string rest;
  while (std::fgets(line + 0, sizeof line, pipe) != nullptr) rest += line;
  const int status = ::pclose(pipe);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << rest;
  EXPECT_FALSE(written_before) << "the first progress line came only after the files";
  EXPECT_TRUE(fs::exists(dir / "gains.json"));
  fs::remove_all(dir);
}

TEST(SynthCliTest, FlagsOverrideTheJobFile) {
  const fs::path dir = TempDir("override");
  const fs::path job = dir / "job.toml";
  {
    std::ofstream(job) << "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = "
                          "5\nlyapunov = \"constant\"\n";
  }
  const RunResult r = RunGyrosyn("synth --job '" + job.string() + "' --grid 3 --out '" +
                                 (dir / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  json j;
  std::ifstream(dir / "out" / "gains.json") >> j;
  EXPECT_EQ(j["grid"].size(), 3u);       // flag wins
  EXPECT_EQ(j["lyapunov"], "constant");  // job value kept
  EXPECT_EQ(j["modes_per_plane"], 2);
  fs::remove_all(dir);
}

// synthesis.threads / --threads parallelises the Newton/Schur matrix assembly with a fixed
// summation order: γ and the whole Lyapunov solution are the same bit for bit (JSON prints
// every double with 17 significant digits) for 1 and 2 threads, with the primal-dual and the
// barrier backends.
TEST(SynthCliTest, ThreadsGiveTheSameGammaBitForBit) {
  const fs::path dir = TempDir("threads");
  for (const char* solver : {"fast", "newton"}) {
    json ref;
    for (int threads : {1, 2}) {
      SCOPED_TRACE(std::string(solver) + ", threads " + std::to_string(threads));
      const fs::path out = dir / (std::string(solver) + std::to_string(threads));
      const RunResult r =
          RunGyrosyn("synth --modes-per-plane 2 --grid 5 --solver " + std::string(solver) +
                     " --threads " + std::to_string(threads) + " --out '" + out.string() + "'");
      ASSERT_EQ(r.code, 0) << r.output;
      json j;
      std::ifstream(out / "gains.json") >> j;
      ASSERT_TRUE(j["gamma"].is_number());
      if (threads == 1) {
        ref = j;
        continue;
      }
      EXPECT_EQ(j["gamma"].get<double>(), ref["gamma"].get<double>());
      EXPECT_EQ(j["lyapunov_solution"].dump(), ref["lyapunov_solution"].dump());
      EXPECT_EQ(j["schedule"].dump(), ref["schedule"].dump());
    }
  }
  fs::remove_all(dir);
}

// --certify refines where the dense check fails and says how it ended; --output-grid writes the
// table on a finer grid while `grid` keeps the synthesis speeds.
TEST(SynthCliTest, CertifyAndOutputGridAreReported) {
  const fs::path dir = TempDir("certify");
  const RunResult r =
      RunGyrosyn("synth" + kSmall + " --certify --certify-rounds 2 --output-grid 7 --out '" +
                 dir.string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("certify: "));
  json j;
  std::ifstream(dir / "gains.json") >> j;
  const std::string certify = j["verification"]["certify"];
  const bool lmi_ok = j["verification"]["lmi_ok"];
  if (lmi_ok) {
    EXPECT_THAT(certify, HasSubstr("certified"));
  } else {
    EXPECT_THAT(certify, HasSubstr("limit reached"));
  }
  EXPECT_EQ(j["schedule"].size(), 7u);
  EXPECT_GE(j["grid"].size(), 3u);
  EXPECT_EQ(j["synthesis"]["extra_speeds"].size() + 3, j["grid"].size());
  // Solver totals cover every solve: one per refinement round plus the first.
  const json& solver = j["solver"];
  const int solves = solver["solves"];
  EXPECT_GE(solves, 1);
  EXPECT_EQ(solves > 1, j["synthesis"]["extra_speeds"].size() > 0);
  EXPECT_GE(solver["total_iterations"].get<int>(), solver["iterations"].get<int>());
  EXPECT_GE(solver["total_seconds"].get<double>(), solver["seconds"].get<double>());
  if (solves > 1) {
    EXPECT_GT(solver["total_iterations"].get<int>(), solver["iterations"].get<int>());
  }
  fs::remove_all(dir);
}

TEST(SynthCliTest, VerifyRejectsCorruptFilesWithExitTwo) {
  const fs::path dir = TempDir("verify_bad");
  { std::ofstream(dir / "gains.json") << "{\"gamma\": 3}"; }
  RunResult r = RunGyrosyn("verify --gains '" + (dir / "gains.json").string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("gains.json"));
  r = RunGyrosyn("verify --gains '" + (dir / "missing.json").string() + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  r = RunGyrosyn("verify");
  EXPECT_EQ(r.code, 2) << r.output;
  fs::remove_all(dir);
}

}  // namespace
