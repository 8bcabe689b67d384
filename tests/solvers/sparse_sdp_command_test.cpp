// `gyrosyn sdp --linear-solver`: the newton backend's sparse and dense paths from the command
// line (JSON backend_status names the path; same objective), and the flag's input errors.
#include <cmath>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/solvers/sdpa_format.h"
#include "solvers/sparse_problems.h"
#include "synthesis/cli_test_util.h"

namespace gyrosyn::solvers {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

class SparseSdpCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = dir_.path() + "/chain.dat-s";
    std::ofstream(file_) << WriteSdpaString(testing::BlockSparseProblem(80, 3, 4, false, 9));
  }
  cli_test::ScopedTempDir dir_{"sparse_sdp"};
  std::string file_;
};

TEST_F(SparseSdpCommandTest, LinearSolverFlagSelectsThePath) {
  double objective[3] = {0.0, 0.0, 0.0};
  const char* kinds[3] = {"sparse", "dense", "auto"};
  for (int k = 0; k < 3; ++k) {
    const cli_test::RunResult run = cli_test::RunGyrosyn(
        "sparse_sdp", "sdp '" + file_ + "' --solver newton --json --linear-solver " + kinds[k]);
    ASSERT_EQ(run.code, 0) << run.output;
    const nlohmann::json out = nlohmann::json::parse(run.output);
    EXPECT_EQ(out["status"], "optimal");
    EXPECT_EQ(out["problem"]["m"], 240);
    const std::string path = out["backend_status"];
    EXPECT_THAT(path, StartsWith(k == 1 ? "linear solver: dense" : "linear solver: sparse"))
        << kinds[k];
    objective[k] = out["objective"];
  }
  EXPECT_NEAR(objective[0], objective[1], 1e-7 * std::abs(objective[1]));
  EXPECT_NEAR(objective[2], objective[1], 1e-7 * std::abs(objective[1]));
}

TEST_F(SparseSdpCommandTest, BadLinearSolverFlagsExitTwo) {
  const cli_test::RunResult bad =
      cli_test::RunGyrosyn("sparse_sdp", "sdp '" + file_ + "' --solver newton --linear-solver lu");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("--linear-solver"));
  const cli_test::RunResult other = cli_test::RunGyrosyn(
      "sparse_sdp", "sdp '" + file_ + "' --solver ipopt --linear-solver dense");
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_THAT(other.output,
              HasSubstr("--linear-solver applies to --solver newton, fast or fast-barrier only"));
}

}  // namespace
}  // namespace gyrosyn::solvers
