// gyrosyn serve: synthesis jobs over HTTP/JSON. The job store, queue and workers are a JobService
// (gyrosyn/service/job_service.h), the routes an HttpServer (gyrosyn/service/http_server.h); this
// file reads the flags and the token, handles SIGINT/SIGTERM and wires the two together.
//
// Stopping: the first SIGINT/SIGTERM stops accepting jobs and requests, raises the cancel flag of
// every running job (they are left queued for the next start) and lets answers in progress go
// out; the process then exits 0 within --shutdown-grace seconds (+ about 2 s for the HTTP
// drain) even when a job does not stop in time (it is checkpointed as queued).
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "command.h"
#include "gyrosyn/service/http_server.h"
#include "gyrosyn/service/job_service.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

// The stop signals reach the stopper thread through a pipe: a handler may run on any thread
// (libraries such as OpenBLAS start threads before main, with the signals unblocked, so blocking
// them in main and sigwait-ing cannot catch them all).
int g_stop_pipe = -1;  ///< write end

extern "C" void OnStopSignal(int sig) {
  const int saved = errno;
  const unsigned char byte = static_cast<unsigned char>(sig);
  if (g_stop_pipe >= 0) {
    [[maybe_unused]] const ssize_t n = ::write(g_stop_pipe, &byte, 1);
  }
  errno = saved;
}

/// The next byte of the pipe (a signal number; 0 = serving ended on its own).
int ReadStopByte(int fd) {
  unsigned char byte = 0;
  for (;;) {
    const ssize_t n = ::read(fd, &byte, 1);
    if (n == 1) return byte;
    if (n < 0 && errno == EINTR) continue;
    return 0;
  }
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

class ServeCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--listen", listen_,
                   "HOST:PORT to bind (loopback by default; port 0 = any free port, printed)")
        ->capture_default_str();
    sub.add_option("--jobs-dir", jobs_dir_, "Folder of persistent jobs (created when missing)")
        ->capture_default_str();
    sub.add_option("--workers", workers_, "Worker threads (default: number of cores)")
        ->check(CLI::Range(1, 256));
    sub.add_option("--token-file", token_file_,
                   "File holding a bearer token; /v1/jobs then needs 'Authorization: Bearer T'");
    sub.add_option("--rotors-dir", rotors_dir_,
                   "Folder of rotor TOML files a job may name as rotor = \"NAME.toml\"");
    sub.add_option("--max-queue", max_queue_, "Queued jobs beyond which POST answers 429")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    sub.add_option("--max-body", max_body_, "Largest accepted request body, bytes (else 413)")
        ->check(CLI::Range(16, 64 << 20))
        ->capture_default_str();
    sub.add_option("--max-attempts", max_attempts_,
                   "Starts before a job interrupted by a crash is marked failed")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    sub.add_option("--cancel-wait", cancel_wait_,
                   "Seconds DELETE waits for a running job to stop (then 202)")
        ->check(CLI::Range(0.0, 600.0))
        ->capture_default_str();
    sub.add_option("--max-connections", http_.max_connections,
                   "Open connections at most; beyond, the longest-waiting idle or slow one is "
                   "closed (503 when all are busy)")
        ->check(CLI::Range(2, 100000))
        ->capture_default_str();
    sub.add_option("--header-timeout", http_.header_timeout,
                   "Seconds a client has to send the request line and headers (else 408)")
        ->check(CLI::Range(0.1, 3600.0))
        ->capture_default_str();
    sub.add_option("--body-timeout", http_.body_timeout,
                   "Seconds a client has to send the body after the headers (else 408)")
        ->check(CLI::Range(0.1, 3600.0))
        ->capture_default_str();
    sub.add_option("--http-threads", http_.handler_threads,
                   "Threads answering requests (health is answered without them)")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    sub.add_option("--max-rotor-nodes", limits_.max_rotor_nodes,
                   "Largest rotor a job may use, FE nodes (else 400)")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    sub.add_option("--max-grid", limits_.max_grid_points,
                   "Largest synthesis.grid_points a job may use (else 400)")
        ->check(CLI::Range(2, 2001))
        ->capture_default_str();
    sub.add_option("--max-verification-work", limits_.max_verification_work,
                   "Largest verification work of a job: dense speeds × (closed-loop order)^3 "
                   "(else 400)")
        ->check(CLI::Range(1.0, 1e18))
        ->capture_default_str();
    sub.add_option("--max-job-seconds", limits_.max_job_seconds,
                   "A running job is stopped (failed) after this many seconds; 0 = no limit")
        ->check(CLI::Range(0.0, 1e7))
        ->capture_default_str();
    sub.add_option("--shutdown-grace", shutdown_grace_,
                   "Seconds after SIGTERM/SIGINT to wait for running jobs to stop before they "
                   "are checkpointed as queued and the process exits")
        ->check(CLI::Range(0.0, 3600.0))
        ->capture_default_str();
    sub.add_flag("--log-requests", log_requests_, "Log every request on stderr");
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2) ---
    const auto colon = listen_.rfind(':');
    if (colon == std::string::npos || colon == 0) {
      throw std::invalid_argument("command line: --listen: must be HOST:PORT, got \"" + listen_ +
                                  "\"");
    }
    std::string host = listen_.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
      host = host.substr(1, host.size() - 2);
    }
    int port = -1;
    try {
      std::size_t used = 0;
      port = std::stoi(listen_.substr(colon + 1), &used);
      if (used != listen_.size() - colon - 1) port = -1;
    } catch (const std::exception&) {
      port = -1;
    }
    if (port < 0 || port > 65535) {
      throw std::invalid_argument(
          "command line: --listen: port must be an integer in [0, 65535]"
          ", got \"" +
          listen_.substr(colon + 1) + "\"");
    }
    std::string token;
    if (!token_file_.empty()) {
      std::ifstream in(token_file_);
      if (!in) throw std::invalid_argument(token_file_ + ": cannot read the token file");
      std::ostringstream text;
      text << in.rdbuf();
      token = Trim(text.str());
      if (token.empty()) throw std::invalid_argument(token_file_ + ": the token file is empty");
    }
    JobServiceOptions options;
    options.jobs_dir = jobs_dir_;
    options.rotors_dir = rotors_dir_;
    options.workers = workers_ > 0
                          ? workers_
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    options.max_queued = max_queue_;
    options.max_attempts = max_attempts_;
    options.limits = limits_;
    options.log = [](const std::string& line) {
      std::cerr << "gyrosyn serve: " + line + "\n" << std::flush;
    };
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument("command line: " + why);

    signal(SIGPIPE, SIG_IGN);
    int stop_pipe[2];
    if (::pipe2(stop_pipe, O_CLOEXEC) != 0) {
      std::cerr << "gyrosyn serve: failed: cannot create a pipe\n";
      return kExitFailed;
    }
    g_stop_pipe = stop_pipe[1];
    struct sigaction on_stop {};
    on_stop.sa_handler = OnStopSignal;
    sigemptyset(&on_stop.sa_mask);
    on_stop.sa_flags = SA_RESTART;
    sigaction(SIGINT, &on_stop, nullptr);
    sigaction(SIGTERM, &on_stop, nullptr);

    // Bind first: a server that cannot listen must not touch (re-queue, run) the jobs folder.
    HttpServerOptions http = http_;
    http.host = host;
    http.port = port;
    http.token = token;
    http.max_body = max_body_;
    http.cancel_wait = cancel_wait_;
    http.log_requests = log_requests_;
    http.log = options.log;
    if (!http.IsValid(&why)) throw std::invalid_argument("command line: " + why);
    std::unique_ptr<HttpServer> server;
    try {
      server = std::make_unique<HttpServer>(http);
    } catch (const std::runtime_error& e) {
      std::cerr << "gyrosyn serve: failed: " << e.what() << "\n";
      return kExitFailed;
    }
    JobService service(options);
    std::cout << "gyrosyn serve: listening on http://" << host << ":" << server->port() << " ("
              << options.workers << " workers, jobs dir " << options.jobs_dir << ")" << std::endl;

    std::thread stopper([&server, &service, fd = stop_pipe[0]] {
      if (ReadStopByte(fd) == 0) return;
      // Jobs first: running ones see their cancel flag, and a DELETE waiting for one returns.
      service.BeginShutdown();
      server->Stop();
      if (ReadStopByte(fd) == 0) return;
      // A second signal: no more waiting. Checkpoint what still runs and end the process.
      std::cerr << "gyrosyn serve: second stop signal; exiting now\n" << std::flush;
      service.Shutdown(0.0);
      std::fflush(nullptr);
      std::_Exit(kExitOk);
    });
    server->Run(service);
    server->Stop();
    OnStopSignal(0);  // wakes the stopper: serving has ended
    stopper.join();
    std::cerr << "gyrosyn serve: stopping; running jobs stay queued for the next start\n";
    if (!service.Shutdown(shutdown_grace_)) {
      // A job did not stop in time; it is checkpointed as queued. Its worker still runs, so
      // the service cannot be destroyed: end the process here.
      std::cerr << "gyrosyn serve: exiting with jobs still stopping (checkpointed as queued)\n"
                << std::flush;
      std::fflush(nullptr);
      std::_Exit(kExitOk);
    }
    return kExitOk;
  }

 private:
  std::string listen_ = "127.0.0.1:8080";
  std::string jobs_dir_ = "gyrosyn-jobs";
  std::string token_file_, rotors_dir_;
  int workers_ = 0, max_queue_ = 64, max_body_ = 1 << 20, max_attempts_ = 2;
  double cancel_wait_ = 5.0;
  double shutdown_grace_ = 10.0;
  bool log_requests_ = false;
  HttpServerOptions http_;
  JobLimits limits_;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("serve", "Synthesis job service over HTTP/JSON (jobs persist on disk)",
                         ServeCommand);

}  // namespace gyrosyn::cli
