// Helpers of the tests that run `gyrosyn serve` as a child process (serve_test,
// hostile_service_test). Include this header last: <httplib.h> pulls in <resolv.h>, whose `_res`
// macro breaks Eigen headers included after it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <httplib.h>

namespace gyrosyn::serve_test {

using nlohmann::json;

/// The server as a child process; SIGKILLed and reaped when it goes out of scope, whatever the
/// test's assertions did.
class ServerProcess {
 public:
  /// Starts `gyrosyn serve --listen 127.0.0.1:0 ARGS…` and reads the port it printed.
  explicit ServerProcess(const std::vector<std::string>& args, const std::string& log_path) {
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (log >= 0) ::dup2(log, STDERR_FILENO);
      ::close(out[0]);
      std::vector<std::string> argv_s = {GYROSYN_EXECUTABLE, "serve", "--listen", "127.0.0.1:0"};
      argv_s.insert(argv_s.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = out[0];
    // "gyrosyn serve: listening on http://127.0.0.1:PORT (…)"
    std::string line;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (line.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, 200) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(out_, buf, sizeof buf);
      if (n <= 0) break;
      line.append(buf, static_cast<std::size_t>(n));
    }
    const auto at = line.find("127.0.0.1:");
    if (at != std::string::npos) port_ = std::atoi(line.c_str() + at + 10);
  }
  ~ServerProcess() { Kill(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  void Signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  /// Waits up to `timeout_seconds` for the process to end: its exit code, −2 when it did not
  /// end in time (it then still runs), −1 when a signal ended it.
  int WaitExit(double timeout_seconds) {
    if (pid_ <= 0) return -1;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -2;
  }
  bool ok() const { return pid_ > 0 && port_ > 0; }
  std::unique_ptr<httplib::Client> Client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_connection_timeout(5, 0);
    c->set_read_timeout(60, 0);
    c->set_write_timeout(10, 0);
    return c;
  }
  void Kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    if (out_ >= 0) {
      ::close(out_);
      out_ = -1;
    }
  }
  /// SIGTERM and wait for a clean exit; returns the exit status (−1 when it had to be killed).
  int Terminate(double timeout_seconds = 30.0) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Kill();
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  int port_ = 0;
};

inline json SmallJob(int grid = 5, double rate = 26.1) {
  return json{{"reduction", {{"modes_per_plane", 2}}},
              {"synthesis", {{"grid_points", grid}, {"rate", rate}, {"solver", "fast"}}}};
}

inline json Body(const httplib::Result& r) {
  if (!r) return json();
  return json::parse(r->body, nullptr, false);
}

inline std::string Submit(httplib::Client& c, const json& job,
                          const httplib::Headers& headers = {}) {
  auto r = c.Post("/v1/jobs", headers, job.dump(), "application/json");
  EXPECT_TRUE(r);
  if (!r) return "";
  EXPECT_EQ(r->status, 201) << r->body;
  const json body = Body(r);
  EXPECT_EQ(body.value("status", ""), "queued");
  EXPECT_EQ(r->get_header_value("Location"), "/v1/jobs/" + body.value("id", ""));
  return body.value("id", "");
}

/// Polls GET /v1/jobs/{id} until `pred(status json)` or the timeout; the last status.
template <typename Pred>
json WaitFor(httplib::Client& c, const std::string& id, Pred pred, double timeout_seconds,
             const httplib::Headers& headers = {}) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
  json last;
  while (std::chrono::steady_clock::now() < deadline) {
    auto r = c.Get(("/v1/jobs/" + id).c_str(), headers);
    if (r && r->status == 200) {
      last = Body(r);
      if (pred(last)) return last;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "timed out waiting for job " << id << ": " << last.dump();
  return last;
}

inline bool IsFinal(const json& s) {
  const std::string st = s.value("status", "");
  return st == "done" || st == "failed" || st == "cancelled";
}

}  // namespace gyrosyn::serve_test
