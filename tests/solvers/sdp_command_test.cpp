// `gyrosyn sdp`: exit codes and messages for bad input, JSON output on the tiny problems.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

class SdpCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gyrosyn-sdp-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }

  CliRun Gyrosyn(const std::string& args) {
    const std::string out = (dir_ / "stdout").string(), err = (dir_ / "stderr").string();
    const std::string command =
        std::string("'") + GYROSYN_EXECUTABLE + "' sdp " + args + " >'" + out + "' 2>'" + err + "'";
    const int status = std::system(command.c_str());
    CliRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream o(out), e(err);
    std::ostringstream os, es;
    os << o.rdbuf();
    es << e.rdbuf();
    run.out = os.str();
    run.err = es.str();
    return run;
  }

  fs::path dir_;
};

TEST_F(SdpCommandTest, MalformedFileExitsTwoWithTheReadersMessage) {
  const std::string path = Write("bad.dat-s", "2\n1\n2\n1 1\n1 1 1 1 1\n1 3 1 1 1\n");
  const CliRun run = Gyrosyn("'" + path + "' --solver csdp");
  EXPECT_EQ(run.exit_code, 2) << run.out << run.err;
  EXPECT_THAT(run.err, HasSubstr(path + ":6: block number 3 out of range"));
}

TEST_F(SdpCommandTest, TruncatedAndMissingFilesExitTwo) {
  const std::string path = Write("cut.dat-s", "3\n2\n");
  CliRun run = Gyrosyn("'" + path + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr(path + ":2: unexpected end of file"));
  run = Gyrosyn("'" + (dir_ / "missing.dat-s").string() + "'");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("cannot open"));
}

TEST_F(SdpCommandTest, BadFlagsExitTwo) {
  const std::string path = Write("one.dat-s", WriteSdpaString(testing::OneByOne().problem));
  EXPECT_EQ(Gyrosyn("'" + path + "' --solver bogus").exit_code, 2);
  EXPECT_EQ(Gyrosyn("'" + path + "' --tolerance -1").exit_code, 2);
  EXPECT_EQ(Gyrosyn("").exit_code, 2);  // the file is required
  const CliRun run = Gyrosyn("'" + path + "' --solver csdp --option novalue");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("expected KEY=VALUE"));
}

TEST_F(SdpCommandTest, JsonReportOfAnExternalSolve) {
  std::string why;
  if (!MakeSdpSolver("csdp")->available(&why)) GTEST_SKIP() << why;
  const testing::TinyProblem tiny = testing::TwoByTwo();
  const std::string path = Write("two.dat-s", WriteSdpaString(tiny.problem));
  const CliRun run = Gyrosyn("'" + path + "' --solver csdp --json");
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j.at("status"), "optimal");
  EXPECT_NEAR(j.at("objective").get<double>(), tiny.objective, 1e-7);
  EXPECT_NEAR(j.at("dual_objective").get<double>(), tiny.objective, 1e-7);
  EXPECT_GE(j.at("duality_gap").get<double>(), 0.0);
  EXPECT_GE(j.at("iterations").get<int>(), 1);
  EXPECT_GT(j.at("seconds").get<double>(), 0.0);
  EXPECT_EQ(j.at("backend"), "csdp");
  EXPECT_LT(j.at("dimacs").at("gap").get<double>(), 1e-6);
  EXPECT_EQ(j.at("problem").at("m"), 2);
  EXPECT_EQ(j.at("problem").at("blocks"), nlohmann::json::array({2}));
  ASSERT_EQ(j.at("x").size(), 2u);
  EXPECT_NEAR(j.at("x")[0].get<double>(), tiny.x(0), 1e-5);
}

TEST_F(SdpCommandTest, InfeasibleExitsOneWithItsStatus) {
  std::string why;
  if (!MakeSdpSolver("csdp")->available(&why)) GTEST_SKIP() << why;
  const std::string path = Write("inf.dat-s", WriteSdpaString(testing::Infeasible().problem));
  const CliRun run = Gyrosyn("'" + path + "' --solver csdp --json");
  EXPECT_EQ(run.exit_code, 1) << run.out << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j.at("status"), "infeasible");
  EXPECT_TRUE(j.at("objective").is_null());
  EXPECT_TRUE(j.at("x").empty());
}

TEST_F(SdpCommandTest, TextReportNamesTheBackendAndStatus) {
  std::string why;
  if (!MakeSdpSolver("sdpa")->available(&why)) GTEST_SKIP() << why;
  const std::string path = Write("lyap.dat-s", WriteSdpaString(testing::Lyapunov().problem));
  const CliRun run = Gyrosyn("'" + path + "' --solver sdpa --option epsilonStar=1e-7");
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_THAT(run.out, HasSubstr("m = 3, blocks [2,2]"));
  EXPECT_THAT(run.out, HasSubstr("sdpa: "));
  EXPECT_THAT(run.out, HasSubstr("objective 0.83333"));
}

}  // namespace
}  // namespace gyrosyn::solvers
