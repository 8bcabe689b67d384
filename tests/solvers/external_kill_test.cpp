// Killing `gyrosyn sdp --solver csdp` (SIGKILL or SIGTERM) must not leave `csdp` running nor its
// temporary folder behind (backend_external.cpp: the program runs under a supervisor with
// PR_SET_PDEATHSIG that kills it and removes the folder). And a folder left by a process that
// died anyway is removed by the next external solve.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "solvers/tiny_problems.h"

namespace gyrosyn::solvers {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Processes whose working directory is `dir` (the external program runs in its folder).
std::vector<pid_t> ProcessesIn(const fs::path& dir) {
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::error_code link_ec;
    const fs::path cwd = fs::read_symlink(entry.path() / "cwd", link_ec);
    if (!link_ec && cwd == dir) pids.push_back(static_cast<pid_t>(std::stoi(name)));
  }
  return pids;
}

bool Alive(pid_t pid) {
  // A zombie (exited, not yet reaped) counts as gone.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(stat, text)) return false;
  const size_t paren = text.rfind(')');
  return paren != std::string::npos && paren + 2 < text.size() && text[paren + 2] != 'Z';
}

class ExternalKillTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    std::string why;
    if (!MakeSdpSolver("csdp")->available(&why)) GTEST_SKIP() << why;
    tmp_ = fs::temp_directory_path() /
           ("gyrosyn-kill-test-" + std::to_string(::getpid()) + "-" + std::to_string(GetParam()));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
  fs::path tmp_;
};

TEST_P(ExternalKillTest, KillingGyrosynStopsCsdpAndRemovesItsFolder) {
  const int sig = GetParam();
  const std::string problem = std::string(GYROSYN_SDPLIB_DIR) + "/control7.dat-s";
  const pid_t gyrosyn = ::fork();
  ASSERT_GE(gyrosyn, 0);
  if (gyrosyn == 0) {
    ::setenv("TMPDIR", tmp_.c_str(), 1);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ::dup2(null_fd, STDOUT_FILENO);
    ::dup2(null_fd, STDERR_FILENO);
    ::execl(GYROSYN_EXECUTABLE, GYROSYN_EXECUTABLE, "sdp", problem.c_str(), "--solver", "csdp",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until csdp runs in its folder gyrosyn-sdp-<pid>-XXXXXX.
  fs::path folder;
  std::vector<pid_t> csdp;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (csdp.empty() && Clock::now() < deadline) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(tmp_, ec)) {
      if (entry.path().filename().string().rfind("gyrosyn-sdp-", 0) == 0) folder = entry.path();
    }
    if (!folder.empty()) csdp = ProcessesIn(folder);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(csdp.empty()) << "csdp did not start";
  EXPECT_EQ(folder.filename().string().rfind("gyrosyn-sdp-" + std::to_string(gyrosyn) + "-", 0), 0u)
      << folder;
  ASSERT_EQ(::kill(gyrosyn, sig), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(gyrosyn, &status, 0), gyrosyn);
  EXPECT_TRUE(WIFSIGNALED(status)) << "gyrosyn was not killed by the signal";
  // The supervisor stops csdp and removes the folder within a moment.
  const auto gone = Clock::now() + std::chrono::seconds(10);
  auto running = [&] {
    for (pid_t pid : csdp) {
      if (Alive(pid)) return true;
    }
    return false;
  };
  while ((running() || fs::exists(folder)) && Clock::now() < gone) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_FALSE(running()) << "csdp still runs after gyrosyn died";
  EXPECT_FALSE(fs::exists(folder)) << folder << " was left behind";
}

INSTANTIATE_TEST_SUITE_P(Signals, ExternalKillTest, ::testing::Values(SIGKILL, SIGTERM),
                         [](const auto& info) {
                           return info.param == SIGKILL ? std::string("SIGKILL")
                                                        : std::string("SIGTERM");
                         });

// A folder of a process that no longer exists (e.g. the machine went down mid-solve) is removed
// by the next external solve; a folder of a live process is not.
TEST(ExternalStaleFolderTest, FoldersOfDeadProcessesAreRemovedAtStart) {
  std::string why;
  if (!MakeSdpSolver("csdp")->available(&why)) GTEST_SKIP() << why;
  const fs::path tmp =
      fs::temp_directory_path() / ("gyrosyn-stale-test-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  // A pid that is certainly dead: a child that has exited and been reaped.
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const fs::path stale = tmp / ("gyrosyn-sdp-" + std::to_string(dead) + "-abcdef");
  const fs::path live = tmp / ("gyrosyn-sdp-" + std::to_string(::getpid()) + "-ghijkl");
  const fs::path other = tmp / "gyrosyn-sdp-notapid";
  for (const fs::path& p : {stale, live, other}) {
    fs::create_directories(p);
    std::ofstream(p / "problem.dat-s") << "x";
  }
  {
    const char* old = std::getenv("TMPDIR");
    const std::string saved = old ? old : "";
    ::setenv("TMPDIR", tmp.c_str(), 1);
    const SdpResult r = MakeSdpSolver("csdp")->Solve(testing::OneByOne().problem);
    if (old) {
      ::setenv("TMPDIR", saved.c_str(), 1);
    } else {
      ::unsetenv("TMPDIR");
    }
    EXPECT_TRUE(IsSolved(r.status)) << r.BriefReport();
  }
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace gyrosyn::solvers
