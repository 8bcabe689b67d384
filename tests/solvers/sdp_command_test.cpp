// `gyrosyn sdp`: exit codes and messages for bad input, JSON output on the tiny problems, and the
// verdicts on hostile problems (unbounded through a free variable, feasible without interior, an
// all-zero constraint, out-of-range tolerances) for every native backend.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"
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

// Hostile inputs (issue classes: false success, silently wrong verdicts). The files are the
// ones of the report, byte for byte.
const std::vector<std::string> kNativeBackends = {"ipopt", "newton", "fast", "fast-barrier"};

TEST_F(SdpCommandTest, UnboundedProblemIsUnboundedNotASolution) {
  // min x1 + x2 s.t. x1 − 1 ⪰ 0: x2 appears in no block.
  const std::string free_var = Write("free.dat-s", "2\n1\n1\n1.0 1.0\n0 1 1 1 1.0\n1 1 1 1 1.0\n");
  // min x1 − x2 s.t. x1 + x2 − 1 ⪰ 0: unbounded along (−1, 1), no free variable.
  const std::string ray =
      Write("ray.dat-s", WriteSdpaString(testing::RecessionDirection().problem));
  for (const std::string& path : {free_var, ray}) {
    for (const std::string& solver : kNativeBackends) {
      SCOPED_TRACE(path + " " + solver);
      const CliRun run = Gyrosyn("'" + path + "' --json --solver " + solver);
      EXPECT_EQ(run.exit_code, 1) << run.out << run.err;
      const nlohmann::json j = nlohmann::json::parse(run.out);
      EXPECT_EQ(j.at("status"), "unbounded") << j.dump();
      EXPECT_EQ(j.at("termination"), "unbounded");
      EXPECT_THAT(j.at("message").get<std::string>(), HasSubstr("unbounded"));
    }
  }
}

TEST_F(SdpCommandTest, FeasibleProblemsWithoutInteriorAreNotInfeasible) {
  // min x s.t. diag(x, 0) ⪰ 0 (optimum 0), an all-zero 1×1 block next to x − 1 ⪰ 0 (optimum
  // 1), and x1 = 0 through [x1] ⪰ 0, [−x1] ⪰ 0 with x2 ≥ 1 (optimum 1).
  const std::vector<std::pair<std::string, double>> files = {
      {Write("diag.dat-s", "1\n1\n2\n1.0\n1 1 1 1 1.0\n"), 0.0},
      {Write("zero.dat-s", "1\n2\n1 1\n1.0\n0 1 1 1 1.0\n1 1 1 1 1.0\n"), 1.0},
      {Write("flat.dat-s", WriteSdpaString(testing::NoInterior().problem)), 1.0}};
  for (const auto& [path, optimum] : files) {
    for (const std::string& solver : kNativeBackends) {
      SCOPED_TRACE(path + " " + solver);
      const CliRun run = Gyrosyn("'" + path + "' --json --solver " + solver);
      EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
      const nlohmann::json j = nlohmann::json::parse(run.out);
      const std::string status = j.at("status");
      EXPECT_TRUE(status == "optimal" || status == "inaccurate") << j.dump();
      ASSERT_TRUE(j.at("objective").is_number()) << j.dump();
      EXPECT_NEAR(j.at("objective").get<double>(), optimum, 1e-6) << j.dump();
      if (status == "inaccurate") {
        EXPECT_THAT(j.at("message").get<std::string>(), HasSubstr("no strictly feasible point"));
      }
    }
  }
  std::string why;
  if (MakeSdpSolver("csdp")->available(&why)) {  // the reference agrees on the first
    const CliRun run = Gyrosyn("'" + files[0].first + "' --json --solver csdp");
    EXPECT_EQ(nlohmann::json::parse(run.out).at("status"), "optimal") << run.out;
  }
}

TEST_F(SdpCommandTest, ToleranceOutOfRangeIsRefused) {
  const std::string path = Write("one.dat-s", WriteSdpaString(testing::OneByOne().problem));
  for (const std::string bad : {"nan", "1e10", "0.5", "0", "1e-300", "inf"}) {
    SCOPED_TRACE(bad);
    const CliRun run = Gyrosyn("'" + path + "' --tolerance " + bad);
    EXPECT_EQ(run.exit_code, 2) << run.out << run.err;
    EXPECT_THAT(run.err, HasSubstr("tolerance"));
  }
  // The bounds themselves are accepted, and the loosest still gives the optimum 1 within 10%.
  for (const std::string good : {"0.1", "1e-14"}) {
    SCOPED_TRACE(good);
    const CliRun run = Gyrosyn("'" + path + "' --json --solver newton --tolerance " + good);
    EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
    const double objective = nlohmann::json::parse(run.out).at("objective").get<double>();
    EXPECT_GE(objective, 1.0 - 1e-9);                    // feasible: F(x) = x − 1 ⪰ 0
    EXPECT_LE(objective - 1.0, 0.1 * objective + 1e-9);  // within the relative gap asked for
  }
}

TEST_F(SdpCommandTest, JsonCarriesTerminationAndDetails) {
  const std::string path = Write("two.dat-s", WriteSdpaString(testing::TwoByTwo().problem));
  CliRun run = Gyrosyn("'" + path + "' --json --solver fast --threads 2");
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j.at("status"), "optimal");
  EXPECT_EQ(j.at("termination"), "optimal");
  EXPECT_EQ(j.at("details").at("method"), "primal-dual");
  // An iteration limit is "error" in the contract, "iteration_limit" in detail.
  run = Gyrosyn("'" + path + "' --json --solver newton --max-iterations 1");
  EXPECT_EQ(run.exit_code, 1) << run.out << run.err;
  j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j.at("status"), "error");
  EXPECT_EQ(j.at("termination"), "iteration_limit");
  EXPECT_EQ(Gyrosyn("'" + path + "' --threads 0").exit_code, 2);
}

}  // namespace
}  // namespace gyrosyn::solvers
