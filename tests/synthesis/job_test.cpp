// Job files (docs/formats.md#job-files): defaults, every key, TOML/JSON equivalence, path
// resolution, overrides, and one test per kind of bad input (message names file, line, key and
// rule).
#include "gyrosyn/jobs/job.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace gyrosyn::synthesis {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr char kFullJob[] = R"(rotor = "rotors/heavy.toml"

[reduction]
method = "balanced"
modes_per_plane = 4

[weights]
displacement_ref = 2e-4
velocity_ref = 0.2
current_ref = 0.25
sensor_noise = 3e-5

[synthesis]
grid_points = 11
rate = 10
lyapunov = "paper"
gamma_mode = "paper"
solver = "csdp"
certify = true
threads = 2

[simulation]
acceleration = 13.05
controller = "gs"
current_limit = 2.5

[tuning]
algorithm = "cobyla"
max_evals = 7
)";

// The message of the std::invalid_argument thrown by `f`, or "" when nothing was thrown.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string TomlError(const std::string& text) {
  return ErrorOf([&] { ParseJobToml(text, "job.toml", "/base"); });
}

TEST(JobTest, EmptyJobHasSpecDefaults) {
  const JobSpec job = ParseJobToml("", "job.toml");
  EXPECT_TRUE(job.rotor.empty());
  EXPECT_EQ(job.design.reduction.method, model::ReductionMethod::kModal);
  EXPECT_EQ(job.design.reduction.modes_per_plane, 3);
  EXPECT_EQ(job.design.synthesis.weights.displacement_ref, 1e-4);
  EXPECT_EQ(job.design.synthesis.weights.velocity_ref, 0.1);
  EXPECT_EQ(job.design.synthesis.weights.current_ref, 0.5);
  EXPECT_EQ(job.design.synthesis.weights.sensor_noise, 1e-4);
  EXPECT_EQ(job.design.synthesis.grid_points, 21);
  EXPECT_EQ(job.design.synthesis.rate, 26.1);
  EXPECT_EQ(job.design.synthesis.lyapunov, LyapunovStructure::kAffine);
  EXPECT_EQ(job.design.synthesis.gamma_mode, GammaMode::kPhysical);
  EXPECT_EQ(job.design.synthesis.solver, "ipopt");
  EXPECT_FALSE(job.design.certify);
  EXPECT_EQ(job.simulation.acceleration, 26.1);
  EXPECT_EQ(ToString(job.simulation.controller), "both");
  EXPECT_EQ(job.simulation.current_limit, 0.0);
  EXPECT_EQ(ToString(job.tuning.algorithm), "bobyqa");
  EXPECT_EQ(job.tuning.max_evals, 50);
  // The defaults struct and an empty file agree.
  EXPECT_EQ(job.ToJson(), JobSpec{}.ToJson());
}

TEST(JobTest, EveryKeyIsRead) {
  const JobSpec job = ParseJobToml(kFullJob, "/jobs/j.toml", "/jobs");
  EXPECT_EQ(job.rotor, "/jobs/rotors/heavy.toml");
  EXPECT_EQ(job.design.reduction.method, model::ReductionMethod::kBalanced);
  EXPECT_EQ(job.design.reduction.modes_per_plane, 4);
  EXPECT_EQ(job.design.synthesis.weights.displacement_ref, 2e-4);
  EXPECT_EQ(job.design.synthesis.weights.velocity_ref, 0.2);
  EXPECT_EQ(job.design.synthesis.weights.current_ref, 0.25);
  EXPECT_EQ(job.design.synthesis.weights.sensor_noise, 3e-5);
  EXPECT_EQ(job.design.synthesis.grid_points, 11);
  EXPECT_EQ(job.design.synthesis.rate, 10.0);  // an integer is accepted for a real key
  EXPECT_EQ(job.design.synthesis.lyapunov, LyapunovStructure::kPaper);
  EXPECT_EQ(job.design.synthesis.gamma_mode, GammaMode::kPaper);
  EXPECT_EQ(job.design.synthesis.solver, "csdp");
  EXPECT_TRUE(job.design.certify);
  EXPECT_EQ(job.simulation.acceleration, 13.05);
  EXPECT_EQ(ToString(job.simulation.controller), "gs");
  EXPECT_EQ(job.simulation.current_limit, 2.5);
  EXPECT_EQ(ToString(job.tuning.algorithm), "cobyla");
  EXPECT_EQ(job.tuning.max_evals, 7);

  const SynthesisOptions opts = job.design.synthesis;
  EXPECT_EQ(opts.grid_points, 11);
  EXPECT_EQ(opts.rate, 10.0);
  EXPECT_EQ(opts.lyapunov, LyapunovStructure::kPaper);
  EXPECT_EQ(opts.gamma_mode, GammaMode::kPaper);
  EXPECT_EQ(opts.solver, "csdp");
  EXPECT_EQ(opts.weights.current_ref, 0.25);
  EXPECT_TRUE(opts.extra_speeds.empty());
}

TEST(JobTest, JsonWithTheSameKeysGivesTheSameJob) {
  const JobSpec from_toml = ParseJobToml(kFullJob, "j.toml", "/jobs");
  const JobSpec from_json = ParseJobJson(from_toml.ToJson(), "j.json", "/elsewhere");
  // The rotor path is already absolute, so the base folder no longer matters.
  EXPECT_EQ(from_json.ToJson(), from_toml.ToJson());
  const JobSpec partial =
      ParseJobJson(nlohmann::json::parse(R"({"synthesis": {"grid_points": 5}})"), "j.json");
  EXPECT_EQ(partial.design.synthesis.grid_points, 5);
  EXPECT_EQ(partial.design.reduction.modes_per_plane, 3);
}

TEST(JobTest, RotorPathsResolveAgainstTheJobFolder) {
  EXPECT_EQ(ParseJobToml("rotor = \"../r.toml\"", "j.toml", "/a/b").rotor, "/a/r.toml");
  EXPECT_EQ(ParseJobToml("rotor = \"/abs/r.toml\"", "j.toml", "/a/b").rotor, "/abs/r.toml");
  EXPECT_EQ(ParseJobToml("rotor = \"r.toml\"", "j.toml", "").rotor, "r.toml");
}

TEST(JobTest, LoadJobFileReadsTomlAndJsonFromDisk) {
  const auto dir = std::filesystem::temp_directory_path() / "gyrosyn_job_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "a.toml") << "rotor = \"r.toml\"\n[synthesis]\ngrid_points = 4\n";
    std::ofstream(dir / "a.json") << R"({"rotor": "r.toml", "synthesis": {"grid_points": 4}})";
  }
  const JobSpec t = LoadJobFile((dir / "a.toml").string());
  const JobSpec j = LoadJobFile((dir / "a.json").string());
  EXPECT_EQ(t.design.synthesis.grid_points, 4);
  EXPECT_EQ(t.rotor, (dir / "r.toml").lexically_normal().string());
  EXPECT_EQ(j.ToJson(), t.ToJson());
  EXPECT_THAT(ErrorOf([&] { LoadJobFile((dir / "missing.toml").string()); }),
              AllOf(HasSubstr("missing.toml"), HasSubstr("no such file")));
  EXPECT_THAT(ErrorOf([&] { LoadJobFile(dir.string()); }), HasSubstr("is a directory"));
  { std::ofstream(dir / "bad.json") << "{ not json"; }
  EXPECT_THAT(ErrorOf([&] { LoadJobFile((dir / "bad.json").string()); }),
              AllOf(HasSubstr("bad.json"), HasSubstr("not valid JSON")));
  EXPECT_EQ(LoadJobFileOrDefault("").ToJson(), JobSpec{}.ToJson());
  std::filesystem::remove_all(dir);
}

TEST(JobTest, GridPointsBelowTwoNamesFileLineKeyAndRule) {
  EXPECT_EQ(TomlError("[synthesis]\nrate = 1.0\ngrid_points = 1\n"),
            "job.toml:3: key 'synthesis.grid_points': must be an integer ≥ 2 (and ≤ 2001), got 1");
}

TEST(JobTest, WrongTypesAreRejected) {
  EXPECT_THAT(TomlError("[synthesis]\ngrid_points = 2.5\n"),
              AllOf(StartsWith("job.toml:2: key 'synthesis.grid_points'"),
                    HasSubstr("must be an integer"), HasSubstr("floating-point")));
  EXPECT_THAT(TomlError("[synthesis]\ngrid_points = \"21\"\n"), HasSubstr("got a string"));
  EXPECT_THAT(TomlError("[synthesis]\ncertify = \"yes\"\n"),
              AllOf(HasSubstr("'synthesis.certify'"), HasSubstr("must be a boolean")));
  EXPECT_THAT(TomlError("[weights]\ncurrent_ref = true\n"),
              AllOf(HasSubstr("'weights.current_ref'"), HasSubstr("must be a number")));
  EXPECT_THAT(TomlError("rotor = 3\n"),
              AllOf(StartsWith("job.toml:1: key 'rotor'"), HasSubstr("must be a string")));
  EXPECT_THAT(TomlError("synthesis = 3\n"),
              AllOf(HasSubstr("key 'synthesis'"), HasSubstr("must be a table")));
  EXPECT_THAT(TomlError("[reduction]\nmodes_per_plane = [3]\n"), HasSubstr("got an array"));
  EXPECT_THAT(TomlError("[tuning]\nmax_evals = 1979-05-27\n"), HasSubstr("got a date/time"));
}

TEST(JobTest, OutOfRangeValuesAreRejected) {
  EXPECT_THAT(TomlError("[synthesis]\nrate = -1.0\n"),
              AllOf(StartsWith("job.toml:2: key 'synthesis.rate'"), HasSubstr("≥ 0")));
  EXPECT_THAT(TomlError("[synthesis]\nrate = nan\n"), HasSubstr("finite"));
  EXPECT_THAT(TomlError("[synthesis]\nrate = inf\n"), HasSubstr("finite"));
  EXPECT_THAT(TomlError("[reduction]\nmodes_per_plane = 0\n"),
              AllOf(HasSubstr("'reduction.modes_per_plane'"), HasSubstr("≥ 1")));
  EXPECT_THAT(TomlError("[weights]\ndisplacement_ref = 0.0\n"), HasSubstr("> 0"));
  EXPECT_THAT(TomlError("[simulation]\nacceleration = -26.1\n"), HasSubstr("> 0"));
  EXPECT_THAT(TomlError("[simulation]\ncurrent_limit = -1\n"), HasSubstr("≥ 0"));
  EXPECT_THAT(TomlError("[tuning]\nmax_evals = 0\n"), HasSubstr("≥ 1"));
  EXPECT_THAT(TomlError("[synthesis]\ngrid_points = 2002\n"), HasSubstr("≤ 2001), got 2002"));
  EXPECT_THAT(TomlError("[synthesis]\ngrid_points = 99999999999\n"),
              HasSubstr("'synthesis.grid_points': must be an integer of at most 10 digits"));
  EXPECT_THAT(TomlError("rotor = \"\"\n"), HasSubstr("non-empty"));
}

TEST(JobTest, UnknownNamesAreRejected) {
  EXPECT_THAT(TomlError("[synthesis]\nlyapunov = \"quadratic\"\n"),
              AllOf(StartsWith("job.toml:2: key 'synthesis.lyapunov'"),
                    HasSubstr("'affine', 'constant' or 'paper'"), HasSubstr("'quadratic'")));
  EXPECT_THAT(TomlError("[synthesis]\ngamma_mode = \"h2\"\n"), HasSubstr("'physical' or 'paper'"));
  EXPECT_THAT(TomlError("[synthesis]\nsolver = \"mosek\"\n"), HasSubstr("'ipopt'"));
  EXPECT_THAT(TomlError("[reduction]\nmethod = \"svd\"\n"), HasSubstr("'modal'"));
  EXPECT_THAT(TomlError("[simulation]\ncontroller = \"pid\"\n"), HasSubstr("'both'"));
  EXPECT_THAT(TomlError("[tuning]\nalgorithm = \"cmaes\"\n"), HasSubstr("'bobyqa'"));
}

TEST(JobTest, UnknownKeysAreRejected) {
  EXPECT_THAT(TomlError("\n\n[synthesis]\ngrid_point = 3\n"),
              AllOf(StartsWith("job.toml:4: key 'synthesis.grid_point'"), HasSubstr("unknown key"),
                    HasSubstr("grid_points")));
  EXPECT_THAT(TomlError("[solver]\nname = \"ipopt\"\n"),
              AllOf(StartsWith("job.toml:1: key 'solver'"), HasSubstr("unknown key")));
  EXPECT_THAT(TomlError("speed = 3\n"), HasSubstr("unknown key"));
  EXPECT_THAT(ErrorOf([] {
                ParseJobJson(nlohmann::json::parse(R"({"synthesis": {"grid": 3}})"), "j.json");
              }),
              AllOf(StartsWith("j.json: key 'synthesis.grid'"), HasSubstr("unknown key")));
  EXPECT_THAT(ErrorOf([] { ParseJobJson(nlohmann::json::array(), "j.json"); }),
              HasSubstr("must be a table/object"));
}

TEST(JobTest, InvalidTomlNamesTheLine) {
  EXPECT_THAT(TomlError("[synthesis]\ngrid_points = = 3\n"),
              AllOf(StartsWith("job.toml:2:"), HasSubstr("not valid TOML")));
}

TEST(JobTest, OverridesReplaceJobValuesAndAreValidated) {
  JobSpec job = ParseJobToml(kFullJob, "j.toml", "/jobs");
  ApplyOverrides({{"synthesis.grid_points", "5"},
                  {"synthesis.rate", "0"},
                  {"synthesis.lyapunov", "constant"},
                  {"reduction.method", "modal"},
                  {"reduction.modes_per_plane", "2"},
                  {"synthesis.solver", "ipopt"},
                  {"rotor", "/r/mbc500.toml"}},
                 &job);
  EXPECT_EQ(job.design.synthesis.grid_points, 5);
  EXPECT_EQ(job.design.synthesis.rate, 0.0);
  EXPECT_EQ(job.design.synthesis.lyapunov, LyapunovStructure::kConstant);
  EXPECT_EQ(job.design.reduction.method, model::ReductionMethod::kModal);
  EXPECT_EQ(job.design.reduction.modes_per_plane, 2);
  EXPECT_EQ(job.design.synthesis.solver, "ipopt");
  EXPECT_EQ(job.rotor, "/r/mbc500.toml");
  EXPECT_EQ(job.design.synthesis.gamma_mode, GammaMode::kPaper);  // not overridden
  EXPECT_EQ(job.Origin("synthesis.grid_points"), "command line: --grid");
  EXPECT_EQ(job.Origin("synthesis.gamma_mode"), "j.toml:17: key 'synthesis.gamma_mode'");

  auto error = [](const std::string& key, const std::string& text) {
    JobSpec j;
    return ErrorOf([&] { ApplyOverrides({{key, text}}, &j); });
  };
  EXPECT_THAT(error("synthesis.grid_points", "1"),
              StartsWith("command line: --grid: must be an integer ≥ 2"));
  EXPECT_THAT(error("synthesis.grid_points", "1.5"),
              StartsWith("command line: --grid: must be an integer, got '1.5'"));
  EXPECT_THAT(error("synthesis.rate", "-0.5"),
              StartsWith("command line: --rate: must be a finite number ≥ 0"));
  EXPECT_THAT(error("synthesis.rate", "nan"),
              StartsWith("command line: --rate: must be a finite number ≥ 0"));
  EXPECT_THAT(error("synthesis.lyapunov", "full"),
              StartsWith("command line: --lyapunov: must be one of"));
  EXPECT_THAT(error("reduction.modes_per_plane", "-3"),
              StartsWith("command line: --modes-per-plane"));
  EXPECT_THAT(error("synthesis.gamma_mode", "H2"), StartsWith("command line: --gamma-mode"));
}

TEST(JobTest, ModesPerPlaneIsCheckedAgainstTheRotor) {
  EXPECT_NO_THROW(CheckModesPerPlane(1, 6, "x"));
  EXPECT_NO_THROW(CheckModesPerPlane(6, 6, "x"));
  EXPECT_THAT(ErrorOf([] { CheckModesPerPlane(7, 6, "command line: --modes-per-plane"); }),
              AllOf(StartsWith("command line: --modes-per-plane: must be an integer in [1, 6]"),
                    HasSubstr("got 7")));
  const JobSpec job = ParseJobToml("[reduction]\nmodes_per_plane = 9\n", "j.toml");
  EXPECT_THAT(
      ErrorOf([&] {
        CheckModesPerPlane(job.design.reduction.modes_per_plane, 6,
                           job.Origin("reduction.modes_per_plane"));
      }),
      StartsWith("j.toml:2: key 'reduction.modes_per_plane': must be an integer in [1, 6]"));
}

// --- [tuning] keys (gyrosyn tune) ---------------------------------------------------------------

constexpr char kTuningJob[] = R"([weights]
displacement_ref = 2e-4
current_ref = 0.25

[tuning]
objective = "gamma"
stability_margin = 5.0
current_limit = 0.3
response_points = 9
displacement_ref = [1e-5, 1e-3]
current_ref = [0.1, 1]
)";

TEST(JobTuningTest, DefaultsAndEveryTuningKeyIsRead) {
  const JobSpec d = ParseJobToml("", "job.toml");
  EXPECT_EQ(ToString(d.tuning.objective), "response");
  EXPECT_EQ(d.tuning.stability_margin, 1.0);
  EXPECT_EQ(d.tuning.current_limit, 0.0);
  EXPECT_EQ(d.tuning.response_points, 41);
  EXPECT_FALSE(d.tuning.bounds.any());

  const JobSpec job = ParseJobToml(kTuningJob, "job.toml");
  EXPECT_EQ(ToString(job.tuning.objective), "gamma");
  EXPECT_EQ(job.tuning.stability_margin, 5.0);
  EXPECT_EQ(job.tuning.current_limit, 0.3);
  EXPECT_EQ(job.simulation.current_limit, 0.0);  // [simulation] current_limit is a different key
  EXPECT_EQ(job.tuning.response_points, 9);
  ASSERT_TRUE(job.tuning.bounds.displacement_ref);
  EXPECT_EQ(job.tuning.bounds.displacement_ref->lower, 1e-5);
  EXPECT_EQ(job.tuning.bounds.displacement_ref->upper, 1e-3);
  ASSERT_TRUE(job.tuning.bounds.current_ref);
  EXPECT_EQ(job.tuning.bounds.current_ref->upper, 1.0);  // an integer bound is accepted
  EXPECT_FALSE(job.tuning.bounds.velocity_ref);
  EXPECT_FALSE(job.tuning.bounds.sensor_noise);
}

TEST(JobTuningTest, TuningKeysRoundTripThroughJsonAndToml) {
  const JobSpec job = ParseJobToml(kTuningJob, "job.toml");
  const nlohmann::json j = job.ToJson();
  EXPECT_EQ(j["tuning"]["displacement_ref"], nlohmann::json::array({1e-5, 1e-3}));
  EXPECT_FALSE(j["tuning"].contains("velocity_ref"));  // unset bounds are not written
  EXPECT_EQ(ParseJobJson(j, "j.json").ToJson(), j);
  EXPECT_EQ(ParseJobToml(job.ToToml(), "t.toml").ToJson(), j);
  // Every docs/formats.md#job-files key, at full precision, through TOML text.
  JobSpec full = ParseJobToml(kFullJob, "/jobs/j.toml", "/jobs");
  full.design.synthesis.weights.velocity_ref =
      0.1 + 1e-16 * 3;               // not representable in a few digits
  full.design.synthesis.rate = 3.0;  // a whole real must stay a real
  EXPECT_EQ(ParseJobToml(full.ToToml(), "t.toml").ToJson(), full.ToJson());
}

TEST(JobTuningTest, BadBoundsNameTheKeyAndRule) {
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [1.0, 0.1]\n"),
              AllOf(StartsWith("job.toml:2: key 'tuning.current_ref'"),
                    HasSubstr("lower must be < upper")));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [0.0, 1.0]\n"), HasSubstr("> 0"));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [-1.0, 1.0]\n"), HasSubstr("> 0"));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = 0.5\n"),
              AllOf(HasSubstr("must be an array [lower, upper]"), HasSubstr("floating-point")));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [0.1, 0.5, 1.0]\n"),
              HasSubstr("an array of 3 values"));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [0.1, \"1\"]\n"), HasSubstr("a string"));
  EXPECT_THAT(TomlError("[tuning]\nsensor_noise = [1e-3, inf]\n"), HasSubstr("finite"));
  // The start ([weights], default 0.5 A) must lie inside, whichever table comes first.
  EXPECT_THAT(TomlError("[tuning]\ncurrent_ref = [1.0, 2.0]\n"),
              AllOf(StartsWith("job.toml:2: key 'tuning.current_ref'"),
                    HasSubstr("start value weights.current_ref = 0.5 must lie inside")));
  EXPECT_EQ(TomlError("[tuning]\ncurrent_ref = [1.0, 2.0]\n[weights]\ncurrent_ref = 1.5\n"), "");
  EXPECT_THAT(TomlError("[tuning]\nobjective = \"h2\"\n"),
              AllOf(HasSubstr("'tuning.objective'"), HasSubstr("'response' or 'gamma'")));
  EXPECT_THAT(TomlError("[tuning]\nstability_margin = -1\n"), HasSubstr("≥ 0"));
  EXPECT_THAT(TomlError("[tuning]\ncurrent_limit = -0.1\n"), HasSubstr("≥ 0"));
  EXPECT_THAT(TomlError("[tuning]\nresponse_points = 1\n"), HasSubstr("≥ 2"));
  EXPECT_THAT(TomlError("[tuning]\nbounds = 1\n"), HasSubstr("unknown key in [tuning]"));
}

TEST(JobTuningTest, TuningOverridesAreValidatedNamingTheFlag) {
  JobSpec job;
  ApplyOverrides({{"tuning.objective", "gamma"},
                  {"tuning.stability_margin", "2"},
                  {"tuning.current_limit", "1e-9"},
                  {"tuning.response_points", "3"}},
                 &job);
  EXPECT_EQ(ToString(job.tuning.objective), "gamma");
  EXPECT_EQ(job.tuning.stability_margin, 2.0);
  EXPECT_EQ(job.tuning.current_limit, 1e-9);
  EXPECT_EQ(job.tuning.response_points, 3);
  EXPECT_EQ(job.Origin("tuning.current_limit"), "command line: --current-limit");
  auto error = [](const std::string& key, const std::string& text) {
    JobSpec j;
    return ErrorOf([&] { ApplyOverrides({{key, text}}, &j); });
  };
  EXPECT_THAT(error("tuning.objective", "h2"),
              StartsWith("command line: --objective: must be one of"));
  EXPECT_THAT(error("tuning.stability_margin", "-1"),
              StartsWith("command line: --stability-margin: must be a finite"));
  EXPECT_THAT(error("tuning.response_points", "1"),
              StartsWith("command line: --response-points: must be an integer ≥ 2"));
}

}  // namespace
}  // namespace gyrosyn::synthesis
