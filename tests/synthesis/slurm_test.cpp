// `gyrosyn sweep --slurm` and `gyrosyn batch --slurm` against a real Slurm. The test starts a
// private single-node cluster — munged, slurmctld and slurmd of Debian's munge and slurm-wlm, in
// the foreground, with a slurm.conf, a munge key and every socket, pid, state and log file in a
// temporary folder, on free local ports — points the clients at it with SLURM_CONF, and stops it
// at the end, also when a test fails (and the daemons get SIGTERM if the test process dies).
//
// What it checks (docs/sweeps.md, "Slurm"):
//   - the merged CSV of a 3-shard array equals the local `gyrosyn sweep` byte for byte apart
//     from the `seconds` column, and the merge job runs although two shards exit 1 (cases that
//     fail: 'paper' on a balanced plant);
//   - a cancelled array task (scancel of one element — made deterministic by submitting held,
//     SBATCH_HOLD=1, and cancelling before the release) is reported by the merge with exactly its
//     cases, and the re-run command the merge prints completes the sweep;
//   - the same for a batch of job files (one task per job): batch.csv and the gains tables equal
//     those of the local `gyrosyn batch`, a cancelled job is named, the re-run completes it.
//
// Skipped, with the reason, only where the daemons cannot run: not root, or Slurm/munge not
// installed (.ci/install-deps installs slurm-wlm and munge).
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"
#include "slurm_test_util.h"

namespace {

namespace fs = std::filesystem;
using gyrosyn::cli_test::RunResult;
using gyrosyn::cli_test::ScopedTempDir;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace gyrosyn::slurm_test;

RunResult Gyrosyn(const std::string& args) {
  return gyrosyn::cli_test::RunGyrosyn("slurm", args, "OMP_NUM_THREADS=1");
}

// --- the private cluster
// --------------------------------------------------------------------------

std::string Find(const std::string& program) {
  std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  path += ":/usr/sbin:/sbin:/usr/local/sbin";
  std::istringstream dirs(path);
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  int port = 0;
  if (fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  if (fd >= 0) ::close(fd);
  return port;
}

bool Alive(pid_t pid) {
  int status = 0;
  return ::waitpid(pid, &status, WNOHANG) == 0;
}

/// Polls `done` every 0.2 s until it holds or `seconds` have passed.
bool WaitFor(double seconds, const std::function<bool()>& done) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return done();
}

class LocalSlurm {
 public:
  /// Starts the cluster. Returns null with *skip set when this machine cannot run the daemons,
  /// or with *error set when they should start but do not.
  static std::unique_ptr<LocalSlurm> Start(std::string* skip, std::string* error) {
    if (::geteuid() != 0) {
      *skip = "needs root: slurmd starts the jobs and this cluster runs with SlurmUser=root";
      return nullptr;
    }
    std::map<std::string, std::string> bin;
    for (const char* p :
         {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "scancel", "sinfo"}) {
      bin[p] = Find(p);
      if (bin[p].empty()) {
        *skip = std::string("'") + p +
                "' not found: install slurm-wlm and munge (.ci/install-deps) to run this test";
        return nullptr;
      }
    }
    std::unique_ptr<LocalSlurm> s(new LocalSlurm());
    if (!s->Launch(bin, error)) {
      *error += "\n" + s->Logs();
      return nullptr;
    }
    return s;
  }

  ~LocalSlurm() {
    // Jobs first (a failed test may leave some), then the daemons, newest first.
    Shell("squeue -h -o %A | sort -u | xargs -r scancel");
    WaitFor(20, [] { return Shell("squeue -h -o %i").output.empty(); });
    for (auto it = pids_.rbegin(); it != pids_.rend(); ++it) {
      ::kill(*it, SIGTERM);
      const pid_t pid = *it;
      if (!WaitFor(15, [pid] { return !Alive(pid); })) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
    if (std::getenv("GYROSYN_KEEP_SLURM_DIR") == nullptr) {
      std::error_code ec;
      fs::remove_all(dir_, ec);
    }
    ::unsetenv("SLURM_CONF");
  }

  /// The daemons' logs (for failure messages).
  std::string Logs() const {
    std::string out;
    for (const char* f :
         {"munged.log", "slurmctld.log", "slurmd.log", "slurmctld.out", "slurmd.out"}) {
      const std::string text = Read(dir_ / f);
      const size_t from = text.size() > 3000 ? text.size() - 3000 : 0;
      out += "--- " + std::string(f) + " (tail)\n" + text.substr(from) + "\n";
    }
    return out;
  }

 private:
  LocalSlurm() {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("gyrosyn_slurm_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "etc");
    fs::create_directories(dir_ / "state");
    fs::create_directories(dir_ / "spool");
    ::chmod(dir_.c_str(), 0755);  // munged wants its socket's folder searchable by all
    ::chmod((dir_ / "etc").c_str(), 0700);
  }

  pid_t Spawn(const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      std::FILE* f = std::fopen(log.c_str(), "w");
      if (f) {
        ::dup2(fileno(f), STDOUT_FILENO);
        ::dup2(fileno(f), STDERR_FILENO);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (pid > 0) pids_.push_back(pid);
    return pid;
  }

  bool Launch(std::map<std::string, std::string>& bin, std::string* error) {
    // munge: a fresh key (root-only), its own socket.
    const fs::path key = dir_ / "etc" / "munge.key";
    {
      std::random_device rd;
      std::string bytes(1024, '\0');
      for (auto& b : bytes) b = static_cast<char>(rd() & 0xff);
      Write(key, bytes);
      ::chmod(key.c_str(), 0400);
    }
    const fs::path socket = dir_ / "munge.socket";
    const pid_t munged =
        Spawn({bin["munged"], "--foreground", "--socket=" + socket.string(),
               "--key-file=" + key.string(), "--pid-file=" + (dir_ / "munged.pid").string(),
               "--log-file=" + (dir_ / "munged.log").string(),
               "--seed-file=" + (dir_ / "munged.seed").string()},
              dir_ / "munged.out");
    if (!WaitFor(15, [&] { return fs::exists(socket) || !Alive(munged); }) || !Alive(munged)) {
      *error = "munged did not start";
      return false;
    }

    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    std::string node = host;
    node = node.substr(0, node.find('.'));
    const int cpus = std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN));
    const int ctld_port = FreePort(), slurmd_port = FreePort();
    const fs::path conf = dir_ / "slurm.conf";
    std::ostringstream c;
    c << "ClusterName=gyrosyntest\n"
      << "SlurmctldHost=" << node << "(127.0.0.1)\n"
      << "SlurmctldPort=" << ctld_port << "\nSlurmdPort=" << slurmd_port << "\n"
      << "SlurmUser=root\nSlurmdUser=root\n"
      << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << socket.string() << "\n"
      << "StateSaveLocation=" << (dir_ / "state").string() << "\n"
      << "SlurmdSpoolDir=" << (dir_ / "spool").string() << "\n"
      << "SlurmctldPidFile=" << (dir_ / "slurmctld.pid").string() << "\n"
      << "SlurmdPidFile=" << (dir_ / "slurmd.pid").string() << "\n"
      << "SlurmctldLogFile=" << (dir_ / "slurmctld.log").string() << "\n"
      << "SlurmdLogFile=" << (dir_ / "slurmd.log").string() << "\n"
      << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
      << "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
      << "AccountingStorageType=accounting_storage/none\n"
      << "JobAcctGatherType=jobacct_gather/none\nJobCompType=jobcomp/none\n"
      << "MpiDefault=none\nReturnToService=2\nSchedulerType=sched/builtin\n"
      << "SlurmctldDebug=info\nSlurmdDebug=info\n"
      << "NodeName=" << node << " NodeAddr=127.0.0.1 CPUs=" << cpus << " State=UNKNOWN\n"
      << "PartitionName=test Nodes=" << node << " Default=YES MaxTime=INFINITE State=UP\n";
    Write(conf, c.str());
    ::setenv("SLURM_CONF", conf.c_str(), 1);

    const pid_t ctld = Spawn({bin["slurmctld"], "-D", "-f", conf.string()}, dir_ / "slurmctld.out");
    if (!WaitFor(30,
                 [&] {
                   return !Alive(ctld) ||
                          Shell("scontrol ping").output.find("UP") != std::string::npos;
                 }) ||
        !Alive(ctld)) {
      *error = "slurmctld did not come up (scontrol ping): " + Shell("scontrol ping").output;
      return false;
    }
    const pid_t slurmd =
        Spawn({bin["slurmd"], "-D", "-f", conf.string(), "-N", node}, dir_ / "slurmd.out");
    if (!WaitFor(30,
                 [&] {
                   return !Alive(slurmd) ||
                          Shell("sinfo -h -N -o %T").output.find("idle") != std::string::npos;
                 }) ||
        !Alive(slurmd)) {
      *error = "slurmd did not register as idle (sinfo): " + Shell("sinfo -N").output;
      return false;
    }
    return true;
  }

  fs::path dir_;
  std::vector<pid_t> pids_;  ///< munged, slurmctld, slurmd
};

// --- jobs
// ------------------------------------------------------------------------------------------

struct Submitted {
  std::string array, merge;
};

/// The job ids from gyrosyn's "submitted array job A (tasks 1-k) and merge job M" line.
Submitted IdsOf(const std::string& output) {
  std::smatch m;
  Submitted s;
  if (std::regex_search(output, m,
                        std::regex("submitted array job ([0-9]+) .* merge job ([0-9]+)"))) {
    s.array = m[1];
    s.merge = m[2];
  }
  return s;
}

bool QueueEmpty() { return Shell("squeue -h -o %i").output.empty(); }

/// "STATE EXIT" of each record of `scontrol show job ID` (an array: one per task), by task id
/// ("" for a job that is not an array).
std::map<std::string, std::string> States(const std::string& id) {
  const std::string text = Shell("scontrol show job " + id).output;
  std::map<std::string, std::string> out;
  std::istringstream records(text);
  std::string record, line;
  const std::regex task_re("ArrayTaskId=([0-9]+)"), state_re("JobState=([A-Z_]+)"),
      exit_re("ExitCode=([0-9]+):");
  auto flush = [&]() {
    std::smatch t, s, e;
    if (std::regex_search(record, s, state_re) && std::regex_search(record, e, exit_re)) {
      const std::string task = std::regex_search(record, t, task_re) ? t[1].str() : "";
      out[task] = s[1].str() + " " + e[1].str();
    }
    record.clear();
  };
  while (std::getline(records, line)) {
    if (line.rfind("JobId=", 0) == 0) flush();
    record += line + "\n";
  }
  flush();
  if (out.empty()) out["(none)"] = text;
  return out;
}

/// States(id)[task], or what scontrol said when it has no such record.
std::string StateOf(const std::string& id, const std::string& task) {
  const auto states = States(id);
  const auto it = states.find(task);
  if (it != states.end()) return it->second;
  std::string all;
  for (const auto& [t, s] : states) all += "[" + t + "] " + s + "\n";
  return "no record of task '" + task + "' of job " + id + ":\n" + all;
}

// 8 cases in well under a second of CPU; r=2,3 balanced 'paper' fail (case 3 in shard 1/3,
// case 7 in shard 2/3), so two of the three shards exit 1.
const std::string kSweep =
    "sweep --orders 2,3 --methods modal,balanced --grids 5 --lyapunov affine,paper --solver fast";

class SlurmTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cluster_ = LocalSlurm::Start(&skip_, &error_);
    if (!skip_.empty()) std::fprintf(stderr, "slurm_test: SKIPPED: %s\n", skip_.c_str());
  }
  static void TearDownTestSuite() { cluster_.reset(); }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(cluster_) << "the private Slurm did not start: " << error_;
  }
  /// Waits for every job to end (fails the test after 120 s, with the queue and the logs).
  void WaitForQueue() {  // call with ASSERT_NO_FATAL_FAILURE
    ASSERT_TRUE(WaitFor(120, QueueEmpty)) << Shell("squeue").output << "\n" << cluster_->Logs();
  }
  /// Releases held jobs, cancelling array task `cancel` first.
  void CancelTaskAndRelease(const Submitted& s, int cancel) {
    const auto c = Shell("scancel " + s.array + "_" + std::to_string(cancel));
    ASSERT_EQ(c.code, 0) << c.output;
    const auto r = Shell("scontrol release " + s.array + " " + s.merge);
    // Releasing the array may report the task just cancelled as "already finished" (exit 1),
    // depending on whether slurmctld has processed the cancel yet; any other complaint fails.
    if (r.code != 0) {
      std::istringstream lines(r.output);
      for (std::string line; std::getline(lines, line);) {
        if (line.empty() || line.find("No error") != std::string::npos) continue;
        EXPECT_EQ(line, s.array + "_" + std::to_string(cancel) + ": Job has already finished")
            << r.output;
      }
    }
  }

  static std::unique_ptr<LocalSlurm> cluster_;
  static std::string skip_, error_;
};
std::unique_ptr<LocalSlurm> SlurmTest::cluster_;
std::string SlurmTest::skip_, SlurmTest::error_;

TEST_F(SlurmTest, SweepMergedCsvEqualsLocalSweepAndShardsWithFailedCasesStillMerge) {
  ScopedTempDir tmp("slurm_test");
  const fs::path dir(tmp.path());
  const auto local = Gyrosyn(kSweep + " --jobs 1 --no-png --out " + Quoted(dir / "local.csv"));
  ASSERT_EQ(local.code, 1) << local.output;  // the two 'paper' cases on balanced plants fail

  const auto sub = Gyrosyn(kSweep + " --slurm --shards 3 --out " + Quoted(dir / "sweep.csv"));
  ASSERT_EQ(sub.code, 0) << sub.output;
  const Submitted ids = IdsOf(sub.output);
  ASSERT_FALSE(ids.array.empty()) << sub.output;
  EXPECT_THAT(sub.output, HasSubstr("the merged CSV will be " + (dir / "sweep.csv").string()));
  EXPECT_THAT(sub.output, HasSubstr("squeue -j " + ids.array + "," + ids.merge));
  ASSERT_NO_FATAL_FAILURE(WaitForQueue());

  const std::string merged = Read(dir / "sweep.csv");
  ASSERT_FALSE(merged.empty()) << Read(dir / "sweep.slurm" / "logs" / "merge.log");
  EXPECT_EQ(WithoutSeconds(merged), WithoutSeconds(Read(dir / "local.csv")));
  EXPECT_TRUE(fs::exists(dir / "sweep.png"));

  // Shards 1 and 2 hold a failing case and exit 1; the merge ran anyway (afterany) and failed
  // itself, as the sweep has failed cases.
  const fs::path parts = dir / "sweep.slurm" / "parts";
  EXPECT_EQ(Read(parts / "part-1.exit"), "1\n");
  EXPECT_EQ(Read(parts / "part-2.exit"), "1\n");
  EXPECT_EQ(Read(parts / "part-3.exit"), "0\n");
  EXPECT_EQ(StateOf(ids.array, "1"), "FAILED 1");
  EXPECT_EQ(StateOf(ids.array, "2"), "FAILED 1");
  EXPECT_EQ(StateOf(ids.array, "3"), "COMPLETED 0");
  EXPECT_EQ(StateOf(ids.merge, ""), "FAILED 1");

  const std::string summary = Read(dir / "sweep-summary.txt");
  EXPECT_THAT(summary, HasSubstr("collected 8 of 8 cases"));
  EXPECT_THAT(summary, HasSubstr("failed: 2 of 8 cases failed"));
  EXPECT_THAT(summary, HasSubstr("r=3 balanced grid 5 paper: gain-scheduled synthesis: lyapunov"));
  EXPECT_THAT(summary, HasSubstr("complete: every case of the 3 shards"));
  EXPECT_THAT(summary, Not(HasSubstr("missing")));
  // The merge job's log is the summary (and where it went).
  EXPECT_THAT(Read(dir / "sweep.slurm" / "logs" / "merge.log"), HasSubstr(summary));
}

TEST_F(SlurmTest, SweepCancelledShardIsReportedWithExactlyItsCasesAndItsRerunCompletesTheSweep) {
  ScopedTempDir tmp("slurm_test");
  const fs::path dir(tmp.path());
  const auto local = Gyrosyn(kSweep + " --jobs 1 --no-png --out " + Quoted(dir / "local.csv"));
  ASSERT_EQ(local.code, 1) << local.output;
  const std::string local_csv = Read(dir / "local.csv");

  // Submitted held (sbatch's SBATCH_HOLD, so that the re-run below is not), with an option of
  // the user's that must reach Slurm.
  const auto sub = gyrosyn::cli_test::RunGyrosyn(
      "slurm",
      kSweep + " --slurm --shards 3 --slurm-option comment=gyrosyn-slurm-test --out " +
          Quoted(dir / "sweep.csv"),
      "SBATCH_HOLD=1");
  ASSERT_EQ(sub.code, 0) << sub.output;
  const Submitted ids = IdsOf(sub.output);
  ASSERT_FALSE(ids.array.empty()) << sub.output;
  EXPECT_THAT(Shell("scontrol show job " + ids.merge).output,
              HasSubstr("Comment=gyrosyn-slurm-test"));
  CancelTaskAndRelease(ids, 2);
  ASSERT_NO_FATAL_FAILURE(WaitForQueue());
  EXPECT_EQ(StateOf(ids.array, "1"), "FAILED 1");
  EXPECT_EQ(StateOf(ids.array, "3"), "COMPLETED 0");
  EXPECT_FALSE(fs::exists(dir / "sweep.slurm" / "logs" / "shard-2.log"));  // it never ran
  EXPECT_EQ(StateOf(ids.merge, ""), "FAILED 1");

  // The merged CSV holds shards 1 and 3, exactly as the local sweep has them.
  EXPECT_EQ(WithoutSeconds(Read(dir / "sweep.csv")),
            WithoutSeconds(Rows(local_csv, [](int c) { return c % 3 != 1; })));
  // The summary names exactly the cases of shard 2 (case % 3 == 1), with their labels.
  const std::string summary = Read(dir / "sweep-summary.txt");
  EXPECT_THAT(summary, HasSubstr("collected 5 of 8 cases"));
  EXPECT_THAT(summary, HasSubstr("missing: 3 of 8 cases"));
  EXPECT_THAT(summary, HasSubstr("shard 2/3: no part file: the task was cancelled"));
  std::map<int, std::string> named, expected;
  const std::regex case_re("^    case ([0-9]+): (.*)$");
  for (const auto& line : Lines(summary)) {
    std::smatch m;
    if (std::regex_match(line, m, case_re)) named[std::stoi(m[1])] = m[2];
  }
  for (const auto& line : Lines(local_csv)) {
    const auto f = RawFields(line);
    if (f[0] == "case" || std::stoi(f[0]) % 3 != 1) continue;
    expected[std::stoi(f[0])] = "r=" + f[2] + " " + f[3] + " grid " + f[4] + " " + f[5];
  }
  EXPECT_EQ(expected.size(), 3u);
  EXPECT_EQ(named, expected) << summary;

  // The printed re-run command submits shard 2 and the merge again; the sweep is then complete.
  const std::string rerun = LineAfter(summary, "re-run only those shards");
  ASSERT_THAT(rerun, HasSubstr("sbatch --parsable --array=2 ")) << summary;
  const auto again = Shell(rerun);
  ASSERT_EQ(again.code, 0) << rerun << "\n" << again.output;
  ASSERT_NO_FATAL_FAILURE(WaitForQueue());
  EXPECT_EQ(WithoutSeconds(Read(dir / "sweep.csv")), WithoutSeconds(local_csv));
  const std::string after = Read(dir / "sweep-summary.txt");
  EXPECT_THAT(after, HasSubstr("complete: every case of the 3 shards"));
  EXPECT_THAT(after, Not(HasSubstr("missing")));
}

TEST_F(SlurmTest, BatchOfJobFilesEqualsLocalBatchAndACancelledJobIsNamedAndRerun) {
  ScopedTempDir tmp("slurm_test");
  const fs::path dir(tmp.path()), jobs = dir / "variants";
  fs::create_directories(jobs);
  Write(jobs / "a_light.toml",
        "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\nsolver = \"fast\"\n");
  Write(jobs / "b_heavy.toml", "rotor = \"" + std::string(GYROSYN_SOURCE_DIR) +
                                   "/model/rotors/mbc500_heavy.toml\"\n[reduction]\n"
                                   "modes_per_plane = 3\n[synthesis]\ngrid_points = 5\n"
                                   "solver = \"fast\"\n");
  Write(jobs / "c_paper_balanced.toml",
        "[reduction]\nmethod = \"balanced\"\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\n"
        "lyapunov = \"paper\"\nsolver = \"fast\"\n");

  const auto local = Gyrosyn("batch " + Quoted(jobs) + " --jobs 1 --out " + Quoted(dir / "local"));
  ASSERT_EQ(local.code, 1) << local.output;  // c_paper_balanced fails
  const std::string local_csv = Read(dir / "local" / "batch.csv");
  ASSERT_EQ(Lines(local_csv).size(), 4u) << local_csv;

  const auto sub = gyrosyn::cli_test::RunGyrosyn(
      "slurm", "batch " + Quoted(jobs) + " --slurm --out " + Quoted(dir / "study"),
      "SBATCH_HOLD=1");
  ASSERT_EQ(sub.code, 0) << sub.output;
  const Submitted ids = IdsOf(sub.output);
  ASSERT_FALSE(ids.array.empty()) << sub.output;
  CancelTaskAndRelease(ids, 2);
  ASSERT_NO_FATAL_FAILURE(WaitForQueue());
  EXPECT_EQ(StateOf(ids.array, "1"), "COMPLETED 0");
  EXPECT_EQ(StateOf(ids.array, "3"), "FAILED 1");
  EXPECT_FALSE(fs::exists(dir / "study" / "slurm" / "logs" / "job-2.log"));  // it never ran

  const fs::path study = dir / "study";
  EXPECT_EQ(WithoutSeconds(Read(study / "batch.csv")),
            WithoutSeconds(Rows(local_csv, [](int t) { return t != 2; })));
  const std::string summary = Read(study / "batch-summary.txt");
  EXPECT_THAT(summary, HasSubstr("missing: 1 of 3 jobs have no result:\n  task 2 b_heavy: no "
                                 "result: the task was cancelled"));
  EXPECT_THAT(summary, HasSubstr("task 3 c_paper_balanced: gain-scheduled synthesis"));

  const std::string rerun = LineAfter(summary, "re-run only those jobs");
  ASSERT_THAT(rerun, HasSubstr("sbatch --parsable --array=2 ")) << summary;
  const auto again = Shell(rerun);
  ASSERT_EQ(again.code, 0) << rerun << "\n" << again.output;
  ASSERT_NO_FATAL_FAILURE(WaitForQueue());
  EXPECT_EQ(WithoutSeconds(Read(study / "batch.csv")), WithoutSeconds(local_csv));
  EXPECT_THAT(Read(study / "batch-summary.txt"), Not(HasSubstr("missing")));
  // The same gain tables as the local batch (the files without timings), none for the failure.
  for (const char* job : {"a_light", "b_heavy"}) {
    for (const char* file : {"gains.csv", "gains.h"}) {
      const std::string here = Read(dir / "local" / job / file), there = Read(study / job / file);
      EXPECT_FALSE(there.empty()) << job << "/" << file;
      EXPECT_EQ(here, there) << job << "/" << file;
    }
  }
  EXPECT_FALSE(fs::exists(study / "c_paper_balanced" / "gains.json"));
  EXPECT_TRUE(fs::exists(study / "c_paper_balanced" / "result.csv"));
}

}  // namespace
