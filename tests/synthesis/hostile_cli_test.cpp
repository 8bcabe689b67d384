// Hostile inputs to the command line: counts that would start hours of work, paths that are
// devices, and gain files altered after synthesis. Each case failed once (hang, crash, device
// replaced, or a tampered table reported PASSED); see docs/cli.md for the limits.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/formats/output.h"
#include "synthesis/cli_test_util.h"

namespace gyrosyn::cli_test {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::json;
namespace fs = std::filesystem;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// One small synthesis (fast solver, 5 grid points) shared by the tests of this file.
class HostileCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScopedTempDir("hostile_cli");
    const RunResult r =
        RunGyrosyn("hostile_cli", "synth --grid 5 --solver fast --out " + dir_->path() + "/good");
    ASSERT_EQ(r.code, 0) << r.output;
    std::ifstream in(dir_->path() + "/good/gains.json");
    gains_ = new json(json::parse(in));
  }
  static void TearDownTestSuite() {
    delete gains_;
    delete dir_;
  }
  // Writes `j` as NAME.json in the scratch folder and runs `verify --gains` on it.
  static RunResult Verify(const json& j, const std::string& name) {
    const std::string path = dir_->path() + "/" + name + ".json";
    std::ofstream(path) << j.dump();
    return RunGyrosyn("hostile_cli", "verify --gains " + path);
  }
  static ScopedTempDir* dir_;
  static json* gains_;
};
ScopedTempDir* HostileCliTest::dir_ = nullptr;
json* HostileCliTest::gains_ = nullptr;

TEST_F(HostileCliTest, TheUntouchedTableIsConsistent) {
  const RunResult r = Verify(*gains_, "untouched");
  EXPECT_THAT(r.output, HasSubstr("(0) stored K, gamma, bound  consistent")) << r.output;
  EXPECT_THAT(r.output, Not(HasSubstr("INCONSISTENT"))) << r.output;
}

TEST_F(HostileCliTest, ScaledGainsFailVerification) {
  for (double factor : {0.5, 0.9, 1.1, 2.0, 10.0}) {
    json j = *gains_;
    for (json& row : j["schedule"]) {
      for (json& line : row["K"]) {
        for (json& v : line) v = v.get<double>() * factor;
      }
    }
    const RunResult r = Verify(j, "scaled");
    EXPECT_EQ(r.code, 1) << factor << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("INCONSISTENT: K(p) differs from Y(p) X(p)^-1")) << r.output;
    EXPECT_THAT(r.output, HasSubstr("verdict: FAILED")) << r.output;
  }
}

TEST_F(HostileCliTest, AlteredGammaOrBoundFailsVerification) {
  const double gamma = (*gains_)["gamma"].get<double>();
  struct Case {
    const char* key;
    double value;
    const char* message;
  };
  for (const Case& c : {Case{"gamma", -5.0, "is not a positive finite number"},
                        Case{"gamma", 1.0, "differs from trace(Z)"},
                        Case{"gamma_lower_bound", 2.0 * gamma, "gamma_lower_bound ="}}) {
    json j = *gains_;
    j[c.key] = c.value;
    const RunResult r = Verify(j, "altered");
    EXPECT_EQ(r.code, 1) << c.key << " = " << c.value << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << r.output;
  }
}

TEST_F(HostileCliTest, ASolutionViolatingTheLmisAtTheGridPointsFails) {
  json j = *gains_;
  for (json& line : j["lyapunov_solution"]["X0"]) {
    for (json& v : line) v = -v.get<double>();  // X(0) negative definite
  }
  const RunResult r = Verify(j, "negative_x");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("the LMIs are violated at")) << r.output;
  EXPECT_THAT(r.output, HasSubstr("verdict: FAILED")) << r.output;
}

TEST_F(HostileCliTest, CountsThatWouldRunForHoursAreRefused) {
  json j = *gains_;
  j["synthesis"]["grid_points"] = 1000000;
  RunResult r = Verify(j, "huge_grid");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("key 'synthesis.grid_points': must be in [2, 2001]"));
  r = RunGyrosyn("hostile_cli", "model --speeds 1000000000");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--speeds: must be an integer in [2, 100001]"));
  const std::string gains = dir_->path() + "/good/gains.json";
  r = RunGyrosyn("hostile_cli", "simulate --gains " + gains + " --samples 2000000000 --out " +
                                    dir_->path() + "/sim");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--samples: must be an integer in [2, 10000000]"));
}

TEST_F(HostileCliTest, ARotorPathThatIsADeviceIsRefused) {
  const std::string job = dir_->path() + "/devzero.toml";
  std::ofstream(job) << "rotor = \"/dev/zero\"\n";
  const RunResult r =
      RunGyrosyn("hostile_cli", "synth --job " + job + " --out " + dir_->path() + "/dz");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("/dev/zero: cannot read rotor file: not a regular file"));
}

TEST_F(HostileCliTest, ADeviceAsAnOutputFileIsRefusedAndKept) {
  struct stat before {};
  ASSERT_EQ(::stat("/dev/full", &before), 0);
  const RunResult r = RunGyrosyn("hostile_cli",
                                 "synth --grid 5 --solver fast --export-sdpa "
                                 "/dev/full --out " +
                                     dir_->path() + "/devfull");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("/dev/full: cannot write there: not a regular file"));
  struct stat after {};
  ASSERT_EQ(::stat("/dev/full", &after), 0);
  EXPECT_TRUE(S_ISCHR(after.st_mode));
  EXPECT_EQ(after.st_rdev, before.st_rdev);
}

// A failed re-run into a used folder says so in run.json and names the earlier files.
TEST_F(HostileCliTest, EveryRunLeavesARunRecord) {
  const std::string out = dir_->path() + "/record";
  RunResult r = RunGyrosyn("hostile_cli", "synth --grid 5 --solver fast --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  json record = json::parse(std::ifstream(out + "/run.json"));
  EXPECT_EQ(record["status"], "ok");
  EXPECT_EQ(record["exit_code"], 0);
  EXPECT_THAT(record["command"].get<std::string>(), HasSubstr("gyrosyn synth --grid 5"));
  EXPECT_NE(std::find(record["files"].begin(), record["files"].end(), "gains.json"),
            record["files"].end())
      << record.dump();
  EXPECT_TRUE(record["earlier_files"].empty()) << record.dump();

  // Bad input: the old result stays, the record says it is from an earlier run.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  r = RunGyrosyn("hostile_cli", "synth --grid 5 --solver nonsense --out " + out);
  ASSERT_EQ(r.code, 2) << r.output;
  record = json::parse(std::ifstream(out + "/run.json"));
  EXPECT_EQ(record["status"], "bad_input");
  EXPECT_EQ(record["exit_code"], 2);
  EXPECT_THAT(record["message"].get<std::string>(), HasSubstr("nonsense"));
  EXPECT_TRUE(record["files"].empty()) << record.dump();
  EXPECT_NE(std::find(record["earlier_files"].begin(), record["earlier_files"].end(), "gains.json"),
            record["earlier_files"].end())
      << record.dump();
}

// The files of a set appear together: an exception before Commit() leaves the earlier set.
TEST(FileSetTest, AnUncommittedSetLeavesTheEarlierFiles) {
  ScopedTempDir dir("fileset");
  const std::string a = dir.path() + "/a.json", b = dir.path() + "/b.csv";
  synthesis::WriteFileAtomic(a, "old a");
  synthesis::WriteFileAtomic(b, "old b");
  try {
    synthesis::FileSet set;
    synthesis::WriteFileAtomic(a, "new a");
    EXPECT_EQ(ReadAll(a), "old a");  // not yet visible
    throw std::runtime_error("disk full while writing b");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(ReadAll(a), "old a");
  EXPECT_EQ(ReadAll(b), "old b");
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
  {
    synthesis::FileSet set;
    synthesis::WriteFileAtomic(a, "new a");
    synthesis::WriteFileAtomic(b, "new b");
    EXPECT_EQ(set.Commit().size(), 2u);
  }
  EXPECT_EQ(ReadAll(a), "new a");
  EXPECT_EQ(ReadAll(b), "new b");
}

// Temporaries of a killed process are removed when the folder is written again.
TEST(FileSetTest, StaleTemporariesOfDeadProcessesAreRemoved) {
  ScopedTempDir dir("stale");
  const std::string dead = dir.path() + "/gains.json.tmp.999999999";
  const std::string alive = dir.path() + "/gains.json.tmp." + std::to_string(::getppid());
  std::ofstream(dead) << "x";
  std::ofstream(alive) << "x";
  synthesis::RemoveStaleTemporaries(dir.path());
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));
}

}  // namespace
}  // namespace gyrosyn::cli_test
