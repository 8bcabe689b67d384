// External SDP programs as backends: csdp (/usr/bin/csdp), sdpa (/usr/bin/sdpa), dsdp
// (/usr/bin/dsdp5). Each solve writes the problem to a private temporary folder in SDPA sparse
// format, runs the program there (fork + exec with an argument vector, no shell, stdout and
// stderr captured to a file, OMP_NUM_THREADS=OPENBLAS_NUM_THREADS=1), enforces the time limit and
// the cancel flag by killing the child, parses objective, status, iterations, the solver's own
// time and the solution, and removes the folder. The program runs under a supervisor process
// (RunProgram) so that it never outlives gyrosyn and its folder goes with it even when gyrosyn
// is killed (SIGKILL, SIGTERM); folders left by a machine crash are removed by the next solve.
//
// Conventions (docs/formats.md, SDPA primal = min cᵀx s.t. Σ x_i F_i − F0 ⪰ 0):
//  - CSDP solves this as its *dual*: "Dual objective value" is cᵀx, "Primal objective value" is
//    tr(F0 Y). Return codes: 0 solved, 1 "primal infeasible" (CSDP's primal = our dual, so our
//    problem is UNBOUNDED), 2 "dual infeasible" (our problem is INFEASIBLE), 3 partial success
//    (kInaccurate), 4 iteration limit (kIterationLimit) and 5–9 numerical failures
//    (kNumericalError). The solution file holds
//    y = x on its first line, then "1 b i j v" (Z = F(x)) and "2 b i j v" (X = our dual Y).
//  - SDPA uses the same convention as we do: phase pdOPT → optimal; pFEAS, dFEAS, pdFEAS →
//    inaccurate; pUNBD, pFEAS_dINF → unbounded; dUNBD, pINF_dFEAS, pdINF → infeasible;
//    noINFO → error. xVec is x, yMat is Y.
//  - DSDP maximises −cᵀx: "DSDP Solution" is −cᵀx, "P Objective" is −tr(F0 Y). "Dual Unbounded,
//    Primal Infeasible" → unbounded, "Primal Unbounded, Dual Infeasible" → infeasible. Its
//    solution file renumbers blocks when the problem has LP blocks, so Z is then left empty.
//
// Tolerances: SdpOptions::tolerance becomes CSDP's objtol, SDPA's epsilonStar and DSDP's
// -gaptol; max_iterations becomes maxiter / maxIteration / -maxit. backend_options override or
// add program parameters by name (CSDP param.csdp keys, SDPA parameter names, DSDP flags
// without the dash); unknown names are an error. SDPA's lowerBound/upperBound default to ∓1e12
// instead of ∓1e5, so that problems with |cᵀx| > 1e5 are not declared unbounded.
// SdpResult::seconds is the solver's own solve time where it prints one (SDPA "main loop
// time", DSDP "DSDP Solve Time"), else the wall time of the process (CSDP).
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "backends.h"
#include "gyrosyn/solvers/sdpa_format.h"

extern char** environ;

namespace gyrosyn::solvers::internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Dense dual matrices are only built for blocks up to this size.
constexpr int kMaxDenseDualDim = 4000;

/// Absolute path of `program` found on PATH, or "" when missing.
std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + program;
    struct stat info;
    if (::stat(candidate.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return "";
}

constexpr const char* kTempPrefix = "gyrosyn-sdp-";

/// Removes the regular files directly inside `dir`, then `dir` itself, with system calls only
/// (open, getdents64, unlinkat, rmdir): safe in a child forked from a multi-threaded process.
/// The programs write only plain files into their folder.
void RemoveFlatDirectory(const char* dir) {
  const int fd = ::open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    alignas(8) char buffer[4096];
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
      if (n <= 0) break;
      for (long at = 0; at < n;) {
        // struct linux_dirent64 { u64 d_ino; s64 d_off; u16 d_reclen; u8 d_type; char d_name[]; }
        unsigned short reclen = 0;
        std::memcpy(&reclen, buffer + at + 16, sizeof reclen);
        const char* name = buffer + at + 19;
        if (std::strcmp(name, ".") != 0 && std::strcmp(name, "..") != 0) ::unlinkat(fd, name, 0);
        at += reclen;
      }
    }
    ::close(fd);
  }
  ::rmdir(dir);
}

/// Removes temporary folders of earlier runs whose process is gone (killed before it could
/// clean up): gyrosyn-sdp-<pid>-XXXXXX in `base`, owned by this user, <pid> not running.
void RemoveStaleFolders(const std::filesystem::path& base) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(base, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kTempPrefix, 0) != 0) continue;
    const std::string rest = name.substr(std::strlen(kTempPrefix));
    const size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos) continue;
    char* end = nullptr;
    const long pid = std::strtol(rest.c_str(), &end, 10);
    if (end != rest.c_str() + dash || pid <= 0) continue;
    struct stat info;
    if (::lstat(entry.path().c_str(), &info) != 0 || !S_ISDIR(info.st_mode) ||
        info.st_uid != ::getuid()) {
      continue;
    }
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or unknown)
    std::filesystem::remove_all(entry.path(), ec);
  }
}

/// A private temporary folder gyrosyn-sdp-<pid>-XXXXXX, removed with everything in it on
/// destruction. Creating one first removes the stale folders of dead processes.
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) base = "/tmp";
    RemoveStaleFolders(base);
    std::string pattern =
        (base / (std::string(kTempPrefix) + std::to_string(::getpid()) + "-XXXXXX")).string();
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (::mkdtemp(buffer.data()) != nullptr) path_ = buffer.data();
  }
  ~TempDir() {
    if (path_.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  bool ok() const { return !path_.empty(); }
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct ProcessOutcome {
  bool started = false;
  bool exited = false;  // normal exit with exit_code
  int exit_code = -1;
  int signal = 0;
  bool timed_out = false;
  bool cancelled = false;
  double wall_seconds = 0.0;
  std::string error;  // why it could not start
};

/// Runs `program` with `args` in `cwd`, stdout+stderr into `log_path`; polls the time limit
/// (seconds, 0 = none) and the cancel flag, stopping the program when either trips.
///
/// The program never outlives this process, and its folder `cwd` is removed when this process
/// dies first: it runs under a small supervisor, a forked child S of this thread (no exec, only
/// system calls) with PR_SET_PDEATHSIG = SIGTERM. S forks the program C (PR_SET_PDEATHSIG =
/// SIGKILL on S's death) and waits for it or for SIGTERM/SIGINT/SIGHUP: the signal comes from
/// the kernel when this thread dies (killed, crashed, exited), or from here to stop C (time
/// limit, cancel). S then kills C, removes `cwd` if this process is gone, and exits; C's wait
/// status reaches this process through a pipe.
ProcessOutcome RunProgram(const std::string& program, const std::vector<std::string>& args,
                          const std::string& cwd, const std::string& log_path, double time_limit,
                          const std::atomic<bool>* cancel) {
  ProcessOutcome outcome;
  // Everything the children need is prepared before fork(): after it only system calls.
  std::vector<std::string> argv_storage;
  argv_storage.push_back(program);
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::vector<std::string> env_storage;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string entry(*e);
    if (entry.rfind("OMP_NUM_THREADS=", 0) == 0 || entry.rfind("OPENBLAS_NUM_THREADS=", 0) == 0 ||
        entry.rfind("MKL_NUM_THREADS=", 0) == 0) {
      continue;
    }
    env_storage.push_back(entry);
  }
  env_storage.push_back("OMP_NUM_THREADS=1");
  env_storage.push_back("OPENBLAS_NUM_THREADS=1");
  env_storage.push_back("MKL_NUM_THREADS=1");
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  const char* dir = cwd.c_str();

  const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (log_fd < 0) {
    outcome.error = "cannot create " + log_path + ": " + std::strerror(errno);
    return outcome;
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int status_pipe[2] = {-1, -1};
  if (::pipe2(status_pipe, O_CLOEXEC) != 0) {
    outcome.error = std::string("pipe failed: ") + std::strerror(errno);
    ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    return outcome;
  }
  // The supervisor's signals are blocked from before the fork (no window in which a signal
  // would take its default action), and restored for the program and in this thread.
  sigset_t supervised, previous;
  sigemptyset(&supervised);
  sigaddset(&supervised, SIGTERM);
  sigaddset(&supervised, SIGINT);
  sigaddset(&supervised, SIGHUP);
  sigaddset(&supervised, SIGCHLD);
  ::pthread_sigmask(SIG_BLOCK, &supervised, &previous);
  const pid_t parent = ::getpid();
  const auto start = std::chrono::steady_clock::now();
  const pid_t supervisor = ::fork();
  if (supervisor == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) {  // the parent died before prctl
      RemoveFlatDirectory(dir);
      ::_exit(125);
    }
    // Its own process group: a terminal's Ctrl-C reaches this process only, whose death then
    // stops the program through PR_SET_PDEATHSIG (and the folder is removed).
    ::setpgid(0, 0);
    ::signal(SIGCHLD, SIG_DFL);
    ::close(status_pipe[0]);
    const pid_t self = ::getpid();
    const pid_t child = ::fork();
    if (child == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != self) ::_exit(125);
      ::sigprocmask(SIG_SETMASK, &previous, nullptr);
      if (::chdir(dir) != 0) ::_exit(126);
      if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    int status = 0;
    if (child < 0) ::_exit(124);
    for (;;) {
      const struct timespec period = {0, 100000000};  // also poll: a signal may be missed
      const int sig = ::sigtimedwait(&supervised, nullptr, &period);
      const bool orphaned = ::getppid() != parent;
      if (sig == SIGTERM || sig == SIGINT || sig == SIGHUP || orphaned) {
        ::kill(child, SIGKILL);
        while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
        }
        if (orphaned || ::getppid() != parent) RemoveFlatDirectory(dir);
        ::_exit(123);
      }
      if (::waitpid(child, &status, WNOHANG) == child) {
        ssize_t written;
        do {
          written = ::write(status_pipe[1], &status, sizeof status);
        } while (written < 0 && errno == EINTR);
        ::_exit(0);
      }
    }
  }
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  ::close(status_pipe[1]);
  if (supervisor < 0) {
    outcome.error = std::string("fork failed: ") + std::strerror(errno);
    ::close(status_pipe[0]);
    return outcome;
  }
  outcome.started = true;

  int supervisor_status = 0;
  auto sleep = std::chrono::microseconds(200);
  bool stop_sent = false;
  for (;;) {
    const pid_t done = ::waitpid(supervisor, &supervisor_status, WNOHANG);
    if (done == supervisor) break;
    if (done < 0 && errno != EINTR) {
      outcome.error = std::string("waitpid failed: ") + std::strerror(errno);
      break;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const bool cancelled = cancel != nullptr && cancel->load();
    const bool timed_out = time_limit > 0.0 && elapsed > time_limit;
    if ((cancelled || timed_out) && !stop_sent) {
      outcome.cancelled = cancelled;
      outcome.timed_out = timed_out && !cancelled;
      ::kill(supervisor, SIGTERM);  // the supervisor kills the program and exits
      stop_sent = true;
    }
    std::this_thread::sleep_for(sleep);
    sleep = std::min(sleep * 2, std::chrono::microseconds(20000));
  }
  outcome.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int status = 0;
  ssize_t got;
  do {
    got = ::read(status_pipe[0], &status, sizeof status);
  } while (got < 0 && errno == EINTR);
  ::close(status_pipe[0]);
  if (got != static_cast<ssize_t>(sizeof status)) {
    if (!stop_sent && outcome.error.empty()) {
      outcome.error = "the supervisor of " + program + " failed (wait status " +
                      std::to_string(supervisor_status) + ")";
      outcome.started = false;
    }
    return outcome;
  }
  if (WIFEXITED(status)) {
    outcome.exited = true;
    outcome.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    outcome.signal = WTERMSIG(status);
  }
  return outcome;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream stream(text);
  std::string line;
  while (std::getline(stream, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

/// Numbers in `text` where `{ } , ( )` count as separators; stops at the first non-number.
std::vector<double> Numbers(const std::string& text) {
  std::string cleaned = text;
  for (char& ch : cleaned) {
    if (ch == '{' || ch == '}' || ch == ',' || ch == '(' || ch == ')') ch = ' ';
  }
  std::vector<double> values;
  std::stringstream stream(cleaned);
  std::string token;
  while (stream >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size()) break;
    values.push_back(value);
  }
  return values;
}

/// The number after `key` on the first line containing it (NaN if absent).
double NumberAfter(const std::string& text, const std::string& key) {
  const size_t at = text.find(key);
  if (at == std::string::npos) return kNaN;
  const char* begin = text.c_str() + at + key.size();
  while (*begin == ' ' || *begin == '\t' || *begin == '=' || *begin == ':') ++begin;
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  return end == begin ? kNaN : value;
}

bool Contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

std::string FormatReal(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

/// Parses "<mat> <blk> <i> <j> <v>" lines with mat == `want` into dense per-block matrices.
/// Returns false if any line is malformed or out of range.
bool ParseBlockEntries(const std::vector<std::string>& lines, size_t first, int want,
                       const SdpProblem& problem, std::vector<Eigen::MatrixXd>* out) {
  for (const SdpBlock& block : problem.blocks) {
    if (block.dim > kMaxDenseDualDim) return false;
  }
  out->clear();
  for (const SdpBlock& block : problem.blocks) {
    out->push_back(Eigen::MatrixXd::Zero(block.dim, block.dim));
  }
  for (size_t k = first; k < lines.size(); ++k) {
    std::istringstream stream(lines[k]);
    long mat = 0, blk = 0, i = 0, j = 0;
    std::string value_text;
    if (!(stream >> mat)) continue;  // blank line
    if (!(stream >> blk >> i >> j >> value_text)) return false;
    if (mat != want) continue;
    if (blk < 1 || blk > problem.num_blocks()) return false;
    const int dim = problem.blocks[blk - 1].dim;
    if (i < 1 || i > dim || j < 1 || j > dim) return false;
    const double value = std::strtod(value_text.c_str(), nullptr);
    (*out)[blk - 1](i - 1, j - 1) = value;
    (*out)[blk - 1](j - 1, i - 1) = value;
  }
  return true;
}

double MinEigenvalue(const Eigen::MatrixXd& a) {
  if (a.rows() == 0) return std::numeric_limits<double>::infinity();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a, Eigen::EigenvaluesOnly);
  return eig.info() == Eigen::Success ? eig.eigenvalues()(0) : kNaN;
}

/// DIMACS errors in the SDPA convention from x and the dual matrices Z (SdpResult docs);
/// NaN for measures that need what is missing. Sets result->dual_objective = tr(F0 Z) if Z known.
void ComputeCertificates(const SdpProblem& problem, SdpResult* result) {
  const double c_norm = problem.c.norm();
  double f0_norm2 = 0.0;
  for (const SdpBlock& block : problem.blocks) f0_norm2 += block.F0.squaredNorm();
  result->errors = {kNaN, kNaN, kNaN, kNaN};
  const bool have_x = result->x.size() == problem.num_vars();
  const bool have_z = static_cast<int>(result->Z.size()) == problem.num_blocks();
  if (have_x) {
    double f_min = std::numeric_limits<double>::infinity();
    bool small = true;
    for (int j = 0; j < problem.num_blocks(); ++j) {
      if (problem.blocks[j].dim > kMaxDenseDualDim) small = false;
    }
    if (small) {
      for (int j = 0; j < problem.num_blocks(); ++j) {
        f_min = std::min(f_min, MinEigenvalue(problem.BlockValue(j, result->x)));
      }
      result->errors.dual_infeasibility = std::max(0.0, -f_min) / (1.0 + std::sqrt(f0_norm2));
    }
  }
  if (have_z) {
    Eigen::VectorXd traces = Eigen::VectorXd::Zero(problem.num_vars());
    double dual = 0.0;
    double z_min = std::numeric_limits<double>::infinity();
    for (int j = 0; j < problem.num_blocks(); ++j) {
      const SdpBlock& block = problem.blocks[j];
      const Eigen::MatrixXd& z = result->Z[j];
      dual += Eigen::MatrixXd(block.F0).cwiseProduct(z).sum();
      for (size_t k = 0; k < block.vars.size(); ++k) {
        double trace = 0.0;
        for (int col = 0; col < block.F[k].outerSize(); ++col) {
          for (Eigen::SparseMatrix<double>::InnerIterator it(block.F[k], col); it; ++it) {
            trace += it.value() * z(it.row(), it.col());
          }
        }
        traces(block.vars[k]) += trace;
      }
      z_min = std::min(z_min, MinEigenvalue(z));
    }
    result->dual_objective = dual;
    result->errors.primal_infeasibility = (traces - problem.c).norm() / (1.0 + c_norm);
    result->errors.primal_cone = std::max(0.0, -z_min) / (1.0 + c_norm);
    if (have_x) {
      result->errors.gap =
          std::abs(result->objective - dual) / (1.0 + std::abs(result->objective) + std::abs(dual));
    }
  }
}

struct Invocation {
  std::vector<std::string> args;
  std::string solution_file;  // relative to the temp dir ("" = none)
};

class ExternalSdpSolver final : public SdpSolver {
 public:
  ExternalSdpSolver(std::string name, std::string program)
      : name_(std::move(name)), program_(std::move(program)) {}

  std::string name() const override { return name_; }

  bool available(std::string* why) const override {
    if (!FindOnPath(program_).empty()) return true;
    if (why) *why = "program '" + program_ + "' not found on PATH";
    return false;
  }

 protected:
  SdpResult DoSolve(const SdpProblem& problem, const SdpOptions& options) const override {
    SdpResult result;
    result.backend = name_;
    result.dual_objective = kNaN;
    result.errors = {kNaN, kNaN, kNaN, kNaN};
    auto fail = [&](SdpStatus status, const std::string& message) {
      result.status = status;
      result.message = message;
      return result;
    };
    const std::string program = FindOnPath(program_);
    if (program.empty()) {
      return fail(SdpStatus::kUnavailable, "program '" + program_ + "' not found on PATH");
    }
    result.details["program"] = program;
    TempDir dir;
    if (!dir.ok()) {
      return fail(SdpStatus::kUnavailable,
                  std::string("cannot create a temporary folder: ") + std::strerror(errno));
    }
    {
      std::ofstream out(dir.File("problem.dat-s"), std::ios::binary);
      WriteSdpa(problem, out);
      if (!out.good()) {
        return fail(SdpStatus::kUnavailable, "cannot write " + dir.File("problem.dat-s"));
      }
    }
    Invocation invocation;
    std::string error;
    if (!Prepare(options, dir, &invocation, &error)) {
      return fail(SdpStatus::kInvalidProblem, error);
    }

    const ProcessOutcome run = RunProgram(program, invocation.args, dir.path(), dir.File("log.txt"),
                                          options.time_limit, options.cancel);
    const std::string log = ReadText(dir.File("log.txt"));
    if (options.verbose) std::fprintf(stderr, "%s", log.c_str());
    result.seconds = run.wall_seconds;
    if (!run.started) return fail(SdpStatus::kUnavailable, run.error);
    if (run.cancelled) return fail(SdpStatus::kCancelled, "cancelled");
    if (run.timed_out) {
      return fail(SdpStatus::kTimeLimit, "time limit of " + FormatReal(options.time_limit) +
                                             " s reached; " + program_ + " was killed");
    }
    if (!run.exited) {
      return fail(SdpStatus::kNumericalError,
                  program_ + " was killed by signal " + std::to_string(run.signal));
    }
    if (run.exit_code == 126 || run.exit_code == 127) {
      return fail(SdpStatus::kUnavailable, "could not execute " + program + " (exit code " +
                                               std::to_string(run.exit_code) + ")");
    }
    Parse(problem, options, dir, invocation, run, log, &result);
    if (result.status == SdpStatus::kOptimal || result.status == SdpStatus::kInaccurate) {
      ComputeCertificates(problem, &result);
      if (std::isfinite(result.dual_objective)) {
        result.duality_gap = std::abs(result.objective - result.dual_objective);
      }
    } else {
      // Iterates of infeasible/unbounded/failed runs are not solutions.
      result.x.resize(0);
      result.Z.clear();
      if (result.status == SdpStatus::kInfeasible || result.status == SdpStatus::kUnbounded) {
        result.objective = result.status == SdpStatus::kInfeasible
                               ? std::numeric_limits<double>::infinity()
                               : -std::numeric_limits<double>::infinity();
      } else {
        result.objective = kNaN;
      }
      result.duality_gap = kNaN;
      result.dual_objective = kNaN;
    }
    return result;
  }

 private:
  bool Prepare(const SdpOptions& options, const TempDir& dir, Invocation* invocation,
               std::string* error) const {
    if (name_ == "csdp") return PrepareCsdp(options, dir, invocation, error);
    if (name_ == "sdpa") return PrepareSdpa(options, dir, invocation, error);
    return PrepareDsdp(options, invocation, error);
  }

  void Parse(const SdpProblem& problem, const SdpOptions& options, const TempDir& dir,
             const Invocation& invocation, const ProcessOutcome& run, const std::string& log,
             SdpResult* result) const {
    if (name_ == "csdp") return ParseCsdp(problem, dir, invocation, run, log, result);
    if (name_ == "sdpa") return ParseSdpa(problem, dir, log, options.max_iterations, result);
    return ParseDsdp(problem, options, dir, invocation, log, result);
  }

  // --- CSDP -----------------------------------------------------------------------------------
  static bool PrepareCsdp(const SdpOptions& options, const TempDir& dir, Invocation* invocation,
                          std::string* error) {
    static const char* kKeys[] = {"axtol",    "atytol",     "objtol",      "pinftol",
                                  "dinftol",  "maxiter",    "minstepfrac", "maxstepfrac",
                                  "minstepp", "minstepd",   "usexzgap",    "tweakgap",
                                  "affine",   "printlevel", "perturbobj",  "fastmode"};
    std::map<std::string, std::string> params = {
        {"objtol", FormatReal(options.tolerance)},
        {"maxiter", std::to_string(options.max_iterations)}};
    for (const auto& [key, value] : options.backend_options) {
      if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
        *error = "unknown csdp option '" + key +
                 "' (param.csdp keys: axtol, atytol, objtol, "
                 "pinftol, dinftol, maxiter, minstepfrac, maxstepfrac, minstepp, minstepd, "
                 "usexzgap, tweakgap, affine, printlevel, perturbobj, fastmode)";
        return false;
      }
      if (!IsNumber(value)) {
        *error = "csdp option '" + key + "' must be a number, got '" + value + "'";
        return false;
      }
      params[key] = value;
    }
    std::ofstream out(dir.File("param.csdp"));
    for (const auto& [key, value] : params) out << key << "=" << value << "\n";
    if (!out.good()) {
      *error = "cannot write " + dir.File("param.csdp");
      return false;
    }
    invocation->args = {"problem.dat-s", "solution.txt"};
    invocation->solution_file = "solution.txt";
    return true;
  }

  static void ParseCsdp(const SdpProblem& problem, const TempDir& dir, const Invocation& invocation,
                        const ProcessOutcome& run, const std::string& log, SdpResult* result) {
    const int code = run.exit_code;
    static const char* kMeaning[] = {"solved",
                                     "primal infeasible (SDPA problem unbounded)",
                                     "dual infeasible (SDPA problem infeasible)",
                                     "partial success: solved with reduced accuracy",
                                     "maximum iterations reached",
                                     "stuck at edge of primal feasibility",
                                     "stuck at edge of dual feasibility",
                                     "lack of progress",
                                     "X, Z or O singular",
                                     "NaN or Inf values detected"};
    result->backend_status =
        "return code " + std::to_string(code) +
        (code >= 0 && code <= 9 ? std::string(" (") + kMeaning[code] + ")" : std::string());
    switch (code) {
      case 0:
        result->status = SdpStatus::kOptimal;
        break;
      case 1:
        result->status = SdpStatus::kUnbounded;
        break;
      case 2:
        result->status = SdpStatus::kInfeasible;
        break;
      case 3:
        result->status = SdpStatus::kInaccurate;
        break;
      case 4:
        result->status = SdpStatus::kIterationLimit;
        break;
      default:
        result->status = SdpStatus::kNumericalError;
        break;
    }
    result->details["csdp_return_code"] = std::to_string(code);
    if (result->status != SdpStatus::kOptimal) {
      result->message = "csdp: " + result->backend_status;
    }
    // Iterations: the largest "Iter: N".
    int iterations = 0;
    for (const std::string& line : Lines(log)) {
      if (line.rfind("Iter:", 0) == 0) {
        iterations = std::max(iterations, std::atoi(line.c_str() + 5));
      }
    }
    result->iterations = iterations;
    result->objective = NumberAfter(log, "Dual objective value:");
    result->dual_objective = NumberAfter(log, "Primal objective value:");
    result->seconds = run.wall_seconds;
    const std::vector<std::string> lines = Lines(ReadText(dir.File(invocation.solution_file)));
    if (!lines.empty()) {
      const std::vector<double> y = Numbers(lines[0]);
      if (static_cast<int>(y.size()) == problem.num_vars()) {
        result->x = Eigen::Map<const Eigen::VectorXd>(y.data(), problem.num_vars());
        result->objective = problem.c.dot(result->x);
      }
      std::vector<Eigen::MatrixXd> z;
      if (ParseBlockEntries(lines, 1, 2, problem, &z)) result->Z = std::move(z);
    }
  }

  // --- SDPA -----------------------------------------------------------------------------------
  static bool PrepareSdpa(const SdpOptions& options, const TempDir& dir, Invocation* invocation,
                          std::string* error) {
    // Order and defaults of /usr/share/sdpa/param.sdpa; x and Y printed at full precision.
    std::vector<std::pair<std::string, std::string>> params = {
        {"maxIteration", std::to_string(options.max_iterations)},
        {"epsilonStar", FormatReal(options.tolerance)},
        {"lambdaStar", "1.0E2"},
        {"omegaStar", "2.0"},
        {"lowerBound", "-1.0E12"},
        {"upperBound", "1.0E12"},
        {"betaStar", "0.1"},
        {"betaBar", "0.2"},
        {"gammaStar", "0.9"},
        {"epsilonDash", "1.0E-7"},
        {"xPrint", "%+.17e"},
        {"XPrint", "NOPRINT"},
        {"YPrint", "%+.17e"},
        {"infPrint", "%+10.16e"}};
    for (const auto& [key, value] : options.backend_options) {
      auto it =
          std::find_if(params.begin(), params.end(), [&](const auto& p) { return p.first == key; });
      if (it == params.end() || key == "xPrint" || key == "XPrint" || key == "YPrint" ||
          key == "infPrint") {
        *error = "unknown sdpa option '" + key +
                 "' (parameters: maxIteration, epsilonStar, "
                 "lambdaStar, omegaStar, lowerBound, upperBound, betaStar, betaBar, gammaStar, "
                 "epsilonDash)";
        return false;
      }
      if (!IsNumber(value)) {
        *error = "sdpa option '" + key + "' must be a number, got '" + value + "'";
        return false;
      }
      it->second = value;
    }
    std::ofstream out(dir.File("param.sdpa"));
    for (const auto& [key, value] : params) out << value << "\t" << key << "\n";
    if (!out.good()) {
      *error = "cannot write " + dir.File("param.sdpa");
      return false;
    }
    invocation->args = {"-ds", "problem.dat-s", "-o",          "result.txt",
                        "-p",  "param.sdpa",    "-numThreads", "1"};
    invocation->solution_file = "result.txt";
    return true;
  }

  static void ParseSdpa(const SdpProblem& problem, const TempDir& dir, const std::string& log,
                        int max_iterations, SdpResult* result) {
    const std::string text = ReadText(dir.File("result.txt"));
    const std::string& source = text.empty() ? log : text;
    std::string phase;
    {
      const size_t at = source.find("phase.value");
      if (at != std::string::npos) {
        std::istringstream stream(source.substr(at));
        std::string key, equals;
        stream >> key >> equals >> phase;
      }
    }
    result->backend_status = phase.empty() ? "no phase reported" : "phase " + phase;
    if (phase == "pdOPT") {
      result->status = SdpStatus::kOptimal;
    } else if (phase == "pFEAS" || phase == "dFEAS" || phase == "pdFEAS") {
      result->status = SdpStatus::kInaccurate;
    } else if (phase == "pUNBD" || phase == "pFEAS_dINF") {
      result->status = SdpStatus::kUnbounded;
    } else if (phase == "dUNBD" || phase == "pINF_dFEAS" || phase == "pdINF") {
      result->status = SdpStatus::kInfeasible;
    } else {
      result->status = SdpStatus::kNumericalError;
    }
    if (!phase.empty()) result->details["sdpa_phase"] = phase;
    const double iterations = NumberAfter(source, "Iteration =");
    result->iterations = std::isfinite(iterations) ? static_cast<int>(iterations) : 0;
    if (result->status == SdpStatus::kNumericalError && result->iterations >= max_iterations) {
      result->status = SdpStatus::kIterationLimit;
    }
    if (result->status != SdpStatus::kOptimal) result->message = "sdpa: " + result->backend_status;
    result->objective = NumberAfter(source, "objValPrimal =");
    result->dual_objective = NumberAfter(source, "objValDual   =");
    const double main_loop = NumberAfter(source, "main loop time =");
    if (std::isfinite(main_loop) && main_loop > 0.0) result->seconds = main_loop;

    const std::vector<std::string> lines = Lines(text);
    for (size_t k = 0; k + 1 < lines.size(); ++k) {
      if (lines[k].rfind("xVec =", 0) == 0) {
        const std::vector<double> x = Numbers(lines[k + 1]);
        if (static_cast<int>(x.size()) == problem.num_vars()) {
          result->x = Eigen::Map<const Eigen::VectorXd>(x.data(), problem.num_vars());
          result->objective = problem.c.dot(result->x);
        }
      }
      if (lines[k].rfind("yMat =", 0) == 0) {
        std::string body;
        for (size_t l = k + 1; l < lines.size(); ++l) {
          const size_t first = lines[l].find_first_not_of(" \t");
          if (first == std::string::npos || (lines[l][first] != '{' && lines[l][first] != '}')) {
            break;
          }
          body += lines[l] + " ";
        }
        const std::vector<double> values = Numbers(body);
        size_t needed = 0;
        bool small = true;
        for (const SdpBlock& block : problem.blocks) {
          needed += block.diagonal ? block.dim : static_cast<size_t>(block.dim) * block.dim;
          if (block.dim > kMaxDenseDualDim) small = false;
        }
        if (small && values.size() == needed) {
          size_t at = 0;
          for (const SdpBlock& block : problem.blocks) {
            Eigen::MatrixXd z = Eigen::MatrixXd::Zero(block.dim, block.dim);
            for (int r = 0; r < block.dim; ++r) {
              if (block.diagonal) {
                z(r, r) = values[at++];
              } else {
                for (int c = 0; c < block.dim; ++c) z(r, c) = values[at++];
              }
            }
            result->Z.push_back(0.5 * (z + z.transpose()));
          }
        }
      }
    }
  }

  // --- DSDP -----------------------------------------------------------------------------------
  static bool PrepareDsdp(const SdpOptions& options, Invocation* invocation, std::string* error) {
    static const char* kKeys[] = {"gaptol", "maxit",   "r0",  "penalty", "boundy",
                                  "zbar",   "mu0",     "rho", "drho",    "pnormtol",
                                  "reuse",  "dobjmin", "bigM"};
    std::vector<std::pair<std::string, std::string>> flags = {
        {"gaptol", FormatReal(options.tolerance)},
        {"maxit", std::to_string(options.max_iterations)}};
    for (const auto& [key, value] : options.backend_options) {
      if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
        *error = "unknown dsdp option '" + key +
                 "' (flags without the dash: gaptol, maxit, r0, "
                 "penalty, boundy, zbar, mu0, rho, drho, pnormtol, reuse, dobjmin, bigM)";
        return false;
      }
      if (!IsNumber(value)) {
        *error = "dsdp option '" + key + "' must be a number, got '" + value + "'";
        return false;
      }
      auto it =
          std::find_if(flags.begin(), flags.end(), [&](const auto& f) { return f.first == key; });
      if (it != flags.end()) {
        it->second = value;
      } else {
        flags.emplace_back(key, value);
      }
    }
    invocation->args = {"problem.dat-s", "-save", "solution.txt", "-print", "1"};
    for (const auto& [key, value] : flags) {
      invocation->args.push_back("-" + key);
      invocation->args.push_back(value);
    }
    invocation->solution_file = "solution.txt";
    return true;
  }

  static void ParseDsdp(const SdpProblem& problem, const SdpOptions& options, const TempDir& dir,
                        const Invocation& invocation, const std::string& log, SdpResult* result) {
    const double relative_gap = NumberAfter(log, "Relative P - D Objective values:");
    std::string reason = "DSDP Finished";
    static const char* kReasons[] = {"DSDP Converged",
                                     "DSDP Terminated Because Dual Objective Exceeded its Bound",
                                     "DSDP Terminated Due to Small Steps",
                                     "DSDP Terminated Due Maximum Number of Iterations",
                                     "DSDP Terminated Due to Infeasible Starting Point",
                                     "DSDP Terminated Due to Indefinite Schur Complement"};
    for (const char* r : kReasons) {
      if (Contains(log, r)) reason = r;
    }
    result->backend_status = reason;
    if (Contains(log, "DSDP Dual Unbounded, Primal Infeasible")) {
      result->backend_status += "; Dual Unbounded, Primal Infeasible";
      result->status = SdpStatus::kUnbounded;
    } else if (Contains(log, "DSDP Primal Unbounded, Dual Infeasible")) {
      result->backend_status += "; Primal Unbounded, Dual Infeasible";
      result->status = SdpStatus::kInfeasible;
    } else if (reason == "DSDP Converged") {
      result->status = SdpStatus::kOptimal;
    } else if (reason == "DSDP Terminated Because Dual Objective Exceeded its Bound") {
      result->status = SdpStatus::kUnbounded;
    } else if ((reason == "DSDP Terminated Due to Small Steps" ||
                reason == "DSDP Terminated Due to Indefinite Schur Complement") &&
               std::isfinite(relative_gap) &&
               std::abs(relative_gap) <= std::max(1e-4, options.tolerance)) {
      result->status = SdpStatus::kInaccurate;
    } else if (reason == "DSDP Terminated Due Maximum Number of Iterations") {
      result->status = SdpStatus::kIterationLimit;
    } else {
      result->status = SdpStatus::kNumericalError;
    }
    result->details["dsdp_reason"] = reason;
    if (result->status != SdpStatus::kOptimal) result->message = "dsdp: " + result->backend_status;
    // DSDP maximises −cᵀx.
    result->objective = -NumberAfter(log, "DSDP Solution:");
    result->dual_objective = -NumberAfter(log, "P Objective  :");
    const double solve_time = NumberAfter(log, "DSDP Solve Time:");
    if (std::isfinite(solve_time) && solve_time > 0.0) result->seconds = solve_time;
    // Iterations: the last row of the iteration table before the termination message.
    int iterations = 0;
    bool in_table = false;
    for (const std::string& line : Lines(log)) {
      if (line.rfind("Iter", 0) == 0) {
        in_table = true;
        continue;
      }
      if (!in_table) continue;
      if (line.rfind("---", 0) == 0) continue;
      char* end = nullptr;
      const long it = std::strtol(line.c_str(), &end, 10);
      if (end == line.c_str() || (*end != ' ' && *end != '\t')) break;
      iterations = static_cast<int>(it);
    }
    result->iterations = iterations;
    const std::vector<std::string> lines = Lines(ReadText(dir.File(invocation.solution_file)));
    if (!lines.empty()) {
      const std::vector<double> y = Numbers(lines[0]);
      if (static_cast<int>(y.size()) == problem.num_vars()) {
        result->x = Eigen::Map<const Eigen::VectorXd>(y.data(), problem.num_vars());
        result->objective = problem.c.dot(result->x);
      }
      // DSDP renumbers blocks when it regroups LP blocks: only trust X without them.
      const bool has_diagonal = std::any_of(problem.blocks.begin(), problem.blocks.end(),
                                            [](const SdpBlock& block) { return block.diagonal; });
      std::vector<Eigen::MatrixXd> z;
      if (!has_diagonal && ParseBlockEntries(lines, 1, 2, problem, &z)) result->Z = std::move(z);
    }
  }

  static bool IsNumber(const std::string& text) {
    if (text.empty()) return false;
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    return end == text.c_str() + text.size() && std::isfinite(value);
  }

  std::string name_;
  std::string program_;
};

}  // namespace

std::unique_ptr<SdpSolver> MakeExternalSdpSolver(const std::string& name) {
  if (name == "csdp") return std::make_unique<ExternalSdpSolver>("csdp", "csdp");
  if (name == "sdpa") return std::make_unique<ExternalSdpSolver>("sdpa", "sdpa");
  if (name == "dsdp") return std::make_unique<ExternalSdpSolver>("dsdp", "dsdp5");
  throw std::invalid_argument("unknown external SDP solver '" + name +
                              "' (expected csdp, sdpa or dsdp)");
}

}  // namespace gyrosyn::solvers::internal
