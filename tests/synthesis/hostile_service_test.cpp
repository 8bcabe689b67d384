// Hostile inputs and faults against `gyrosyn serve` and the JSON readers (issue 17): deeply
// nested and duplicate-key JSON, slow clients, chunked bodies beyond the limit, jobs beyond the
// resource limits, cancel / time limit / SIGTERM during the verification, media types and auth
// schemes, paths and names in what is served, and a few hundred mutated requests. The server
// runs as a child process (serve_test_util.h); raw sockets play the misbehaving clients.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"
#include "gyrosyn/model/rotor.h"

// Last: it includes <httplib.h>, whose <resolv.h> `_res` macro breaks Eigen headers after it.
#include "serve_test_util.h"

namespace {

namespace fs = std::filesystem;
using gyrosyn::cli_test::RunGyrosyn;
using nlohmann::json;
using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace gyrosyn::serve_test;

class TempDir : public gyrosyn::cli_test::ScopedTempDir {
 public:
  TempDir() : ScopedTempDir("hostile_service_test") {}
};

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A rotor of one shaft segment meshed into `elements` beam elements (elements + 1 nodes).
std::string SegmentRotor(long long elements, const std::string& name = "segments") {
  return "name = \"" + name +
         "\"\n[material]\nyoungs_modulus = 2.06e11\ndensity = 7850.0\n[shaft]\ndiameter = 0.010\n"
         "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = " +
         std::to_string(elements) + "\n[bearings]\nelements = [2, " +
         std::to_string(std::min<long long>(elements, 1000)) +
         "]\nforce_constant = 2.0e-6\nbias_current = 0.5\nnominal_gap = 0.4e-3\n"
         "[damping]\nmodal_ratio = 0.005\n[speed]\nmax = 1571.0\n";
}

/// A plain blocking socket to the server, for clients that misbehave.
class RawClient {
 public:
  explicit RawClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  bool ok() const { return fd_ >= 0; }
  /// False once the server has closed (EPIPE / ECONNRESET).
  bool Send(const std::string& data) {
    std::size_t sent = 0;
    while (fd_ >= 0 && sent < data.size()) {
      const ssize_t n = ::send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return fd_ >= 0;
  }
  /// True when the server has closed the connection (EOF or reset within 0.2 s).
  bool Closed() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) return false;
    char b;
    return ::recv(fd_, &b, 1, MSG_PEEK | MSG_DONTWAIT) <= 0;
  }
  /// What arrives within `seconds` or until the server closes.
  std::string Read(double seconds) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (fd_ >= 0) {
      const double left =
          std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) break;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  int fd_ = -1;
};

/// The status code of the first response in `raw` ("HTTP/1.1 408 …" → 408), 0 when none.
int StatusOf(const std::string& raw) {
  if (raw.rfind("HTTP/1.", 0) != 0 || raw.size() < 12) return 0;
  return std::atoi(raw.c_str() + 9);
}

/// Seconds a fresh connection takes to get 200 from /v1/health (infinity when it fails).
double HealthSeconds(int port) {
  const auto start = std::chrono::steady_clock::now();
  httplib::Client c("127.0.0.1", port);
  c.set_connection_timeout(5, 0);
  c.set_read_timeout(5, 0);
  auto r = c.Get("/v1/health");
  if (!r || r->status != 200 || Body(r).value("status", "") != "ok") {
    return std::numeric_limits<double>::infinity();
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

json InlineRotorJob(const std::string& rotor, int grid) {
  return json{{"rotor", rotor},
              {"reduction", {{"modes_per_plane", 2}}},
              {"synthesis", {{"grid_points", grid}, {"solver", "fast"}}}};
}

// --- 1: nesting, and the JSON rules in every reader -----------------------------------------

TEST(HostileServiceTest, DeeplyNestedBodiesAreRefusedAndTheServerStaysUp) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  auto r = c->Post("/v1/jobs", deep, "application/json");
  ASSERT_TRUE(r) << "the server died";
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""),
              HasSubstr("request body: not valid JSON: arrays and objects nested deeper than 64"));
  std::string objects;
  for (int i = 0; i < 50000; ++i) objects += "{\"synthesis\":";
  r = c->Post("/v1/jobs", objects, "application/json");  // unterminated as well
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  // TOML stops at its own depth limit.
  r = c->Post("/v1/jobs", "a = " + std::string(100000, '['), "application/toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_LT(HealthSeconds(server.port()), 1.0);
  EXPECT_EQ(Body(c->Get("/v1/health")).value("failed", -1), 0);
}

TEST(HostileServiceTest, JobAndGainFilesFollowTheJsonRulesWithExit2AndTheFileName) {
  TempDir dir;
  const std::string deep = dir.path() + "/deep.json";
  std::ofstream(deep) << std::string(200000, '[') << std::string(200000, ']');
  auto r = RunGyrosyn("hostile", "synth --job " + deep + " --out " + dir.path() + "/o1");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(deep + ": not valid JSON: arrays and objects nested deeper"));
  r = RunGyrosyn("hostile", "verify --gains " + deep);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(deep + ": not valid JSON: arrays and objects nested deeper"));

  const std::string dup = dir.path() + "/dup.json";
  std::ofstream(dup) << R"({"synthesis": {"rate": 1, "rate": 2}})";
  r = RunGyrosyn("hostile", "synth --job " + dup + " --out " + dir.path() + "/o2");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(dup + ": not valid JSON: duplicate key 'synthesis.rate'"));

  const std::string huge = dir.path() + "/huge.json";
  std::ofstream(huge) << R"({"synthesis": {"rate": 1e400}})";
  r = RunGyrosyn("hostile", "synth --job " + huge + " --out " + dir.path() + "/o3");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(huge + ": not valid JSON: number overflow parsing '1e400'"));

  r = RunGyrosyn("hostile", "synth --job /dev/zero --out " + dir.path() + "/o4");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("/dev/zero: cannot read job file: not a regular file"));

  // gains.json: a real one with a key repeated, and with a relative rotor path, which is read
  // against the file's folder.
  const std::string out = dir.path() + "/gains";
  const std::string rotor = std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/mbc500.toml";
  r = RunGyrosyn("hostile", "synth --rotor " + rotor +
                                " --grid 5 --modes-per-plane 2 --solver fast --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  json g = json::parse(ReadAll(out + "/gains.json"));
  fs::copy_file(rotor, out + "/rotor_copy.toml");
  g["rotor"]["path"] = "rotor_copy.toml";
  std::ofstream(out + "/relative.json") << g.dump();
  r = RunGyrosyn("hostile", "verify --gains " + out + "/relative.json");
  EXPECT_NE(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("against rotor mbc500"));
  std::string text = g.dump();
  text.insert(1, "\"gamma\": 1.0, ");
  std::ofstream(out + "/dup.json") << text;
  r = RunGyrosyn("hostile", "verify --gains " + out + "/dup.json");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(out + "/dup.json: not valid JSON: duplicate key 'gamma'"));
}

// --- 2 and the load check: slow clients and a flood ------------------------------------------

TEST(HostileServiceTest, HealthAnswersWithinASecondWhileFiftySlowClientsAndAFloodRun) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--header-timeout",
                        "2", "--max-queue", "100000"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  const int port = server.port();
  // 50 clients that send a request head one line at a time and never finish it.
  std::vector<std::unique_ptr<RawClient>> slow;
  for (int i = 0; i < 50; ++i) {
    slow.push_back(std::make_unique<RawClient>(port));
    ASSERT_TRUE(slow.back()->ok());
    slow.back()->Send("POST /v1/jobs HTTP/1.1\r\nHost: x\r\n");
  }
  std::atomic<bool> stop{false};
  std::thread trickle([&] {
    while (!stop) {
      for (auto& s : slow) s->Send("X-Slow: 1\r\n");
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
  });
  // A flood: bad jobs, lists, unknown routes, as fast as four clients can send them.
  std::atomic<int> flood_answers{0}, flood_5xx{0};
  std::vector<std::thread> flood;
  for (int t = 0; t < 4; ++t) {
    flood.emplace_back([&, t] {
      auto c = server.Client();
      for (int i = 0; !stop; ++i) {
        httplib::Result r = (i + t) % 3 == 0
                                ? c->Post("/v1/jobs", "{\"synthesis\": 1", "application/json")
                            : (i + t) % 3 == 1 ? c->Get("/v1/jobs")
                                               : c->Get("/v1/nothing");
        if (r) ++flood_answers;
        if (!r || r->status >= 500) ++flood_5xx;
      }
    });
  }
  double worst = 0.0;
  for (int i = 0; i < 6; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    worst = std::max(worst, HealthSeconds(port));
  }
  EXPECT_LT(worst, 1.0) << "health took " << worst << " s";
  stop = true;
  trickle.join();
  for (auto& t : flood) t.join();
  // The slow heads are cut off by the header deadline (2 s after they connected): a 408 each.
  int timed_out = 0;
  for (auto& s : slow) timed_out += StatusOf(s->Read(3.0)) == 408 ? 1 : 0;
  EXPECT_EQ(timed_out, 50);
  EXPECT_GT(flood_answers.load(), 0);
  EXPECT_EQ(flood_5xx.load(), 0);
  EXPECT_LT(HealthSeconds(port), 1.0);
}

TEST(HostileServiceTest, BeyondTheConnectionCapTheLongestWaitingIsEvicted) {
  TempDir dir;
  ServerProcess server(
      {"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--max-connections", "16"},
      dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  std::vector<std::unique_ptr<RawClient>> idle;
  for (int i = 0; i < 40; ++i) {
    idle.push_back(std::make_unique<RawClient>(server.port()));
    idle.back()->Send("GET /v1/health HTTP/1.1\r\n");  // never finished
  }
  for (int i = 0; i < 5; ++i) EXPECT_LT(HealthSeconds(server.port()), 1.0);
  int closed = 0;
  for (auto& c : idle) closed += c->Closed() ? 1 : 0;
  EXPECT_GE(closed, 24);  // at least the ones beyond the cap
}

// --- 3: every body is limited, chunked or not ------------------------------------------------

TEST(HostileServiceTest, ChunkedBodiesAreLimitedAndDecodedAndFramingErrorsRefused) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--max-body", "4096"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  const int port = server.port();
  {
    RawClient c(port);
    c.Send(
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\n\r\n");
    const std::string chunk(65536, ' ');
    char size[32];
    std::snprintf(size, sizeof size, "%zx\r\n", chunk.size());
    for (int i = 0; i < 32 && c.Send(size + chunk + "\r\n"); ++i) {
    }
    const std::string answer = c.Read(5.0);
    EXPECT_EQ(StatusOf(answer), 413) << answer.substr(0, 200);
    EXPECT_THAT(answer, HasSubstr("request body too large"));
  }
  {
    // A valid job in three chunks, with an extension and a trailer field.
    const std::string job = SmallJob().dump();
    const std::string a = job.substr(0, 10), b = job.substr(10, 7), rest = job.substr(17);
    auto hex = [](std::size_t n) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%zx", n);
      return std::string(buf);
    };
    RawClient c(port);
    c.Send(
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n" +
        hex(a.size()) + ";ext=1\r\n" + a + "\r\n" + hex(b.size()) + "\r\n" + b + "\r\n" +
        hex(rest.size()) + "\r\n" + rest + "\r\n0\r\nX-Trailer: t\r\n\r\n");
    const std::string answer = c.Read(10.0);
    EXPECT_EQ(StatusOf(answer), 201) << answer;
  }
  auto exchange = [port](const std::string& request) {
    RawClient c(port);
    c.Send(request);
    return c.Read(5.0);
  };
  // Content-Length beyond the limit is refused before the body is sent (Expect: 100-continue).
  std::string answer = exchange(
      "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 5000\r\nExpect: 100-continue\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 413) << answer;
  answer =
      exchange("POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: gzip, chunked\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 501) << answer;
  answer = exchange(
      "POST /v1/jobs HTTP/1.1\r\nContent-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n{}");
  EXPECT_EQ(StatusOf(answer), 400) << answer;
  answer = exchange("POST /v1/jobs HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 3\r\n\r\n{}");
  EXPECT_EQ(StatusOf(answer), 400) << answer;
  answer = exchange("POST /v1/jobs HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n");
  EXPECT_EQ(StatusOf(answer), 400) << answer;
  answer = exchange("GET /v1/health HTTP/1.1\r\nX-Folded: a\r\n b\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 400) << answer;
  answer = exchange("GET /v1/health HTTP/2.0\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 505) << answer;
  answer = exchange("GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 414) << answer.substr(0, 100);
  answer = exchange("GET /v1/health HTTP/1.1\r\n" + std::string(20000, 'X') + "\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 431) << answer.substr(0, 100);
  // Pipelined requests are answered in order on one connection.
  answer = exchange(
      "GET /v1/health HTTP/1.1\r\n\r\nGET /v1/nothing HTTP/1.1\r\n"
      "Connection: close\r\n\r\n");
  EXPECT_EQ(StatusOf(answer), 200);
  EXPECT_THAT(answer, HasSubstr("HTTP/1.1 404"));
  EXPECT_LT(HealthSeconds(port), 1.0);
}

// --- 4: resource limits, cancel, time limit, SIGTERM ------------------------------------------

TEST(HostileServiceTest, JobsBeyondTheResourceLimitsAreRefusedAtSubmission) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  auto post = [&](const json& job) { return c->Post("/v1/jobs", job.dump(), "application/json"); };
  // 50000 elements: refused from the rotor's node count, before anything is assembled.
  auto r = post(InlineRotorJob(SegmentRotor(50000), 5));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""),
              HasSubstr("50001 FE nodes exceed this server's limit of 200 (gyrosyn serve "
                        "--max-rotor-nodes)"));
  r = post(json{{"synthesis", {{"grid_points", 1001}, {"solver", "fast"}}}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""), HasSubstr("limit of 401 (gyrosyn serve --max-grid)"));
  // A job may not claim more than the one core a worker has.
  r = post(json{{"synthesis", {{"threads", 256}}}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""),
              HasSubstr("256 threads: this server runs every job on one thread"));
  // 41 nodes on 201 grid points: 2001 dense speeds × order 336.
  r = post(InlineRotorJob(SegmentRotor(40), 201));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""), HasSubstr("--max-verification-work"));
  // Counts that do not fit an int are bad input too, never a 500.
  std::string overflow = SegmentRotor(1000000000);
  overflow +=
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n"
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n";
  r = post(InlineRotorJob(overflow, 5));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  r = post(InlineRotorJob(SegmentRotor(5000000000LL), 5));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_EQ(Body(c->Get("/v1/health")).value("queued", -1) +
                Body(c->Get("/v1/health")).value("running", -1),
            0);
  // The limits are the server's to choose.
  ServerProcess strict(
      {"--jobs-dir", dir.path() + "/jobs2", "--workers", "1", "--max-rotor-nodes", "30"},
      dir.path() + "/server2.log");
  ASSERT_TRUE(strict.ok());
  r = strict.Client()->Post("/v1/jobs", InlineRotorJob(SegmentRotor(40), 5).dump(),
                            "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""),
              HasSubstr("41 FE nodes exceed this server's limit of 30"));
}

TEST(HostileServiceTest, RotorFilesWithCountsThatOverflowExit2) {
  TempDir dir;
  std::string text = SegmentRotor(1000000000);
  text +=
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n"
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n";
  std::ofstream(dir.path() + "/three.toml") << text;
  std::ofstream(dir.path() + "/huge.toml") << SegmentRotor(5000000000LL);
  for (const std::string name : {"three.toml", "huge.toml"}) {
    const auto r = RunGyrosyn(
        "hostile", "synth --rotor " + dir.path() + "/" + name + " --out " + dir.path() + "/out");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr(name));
  }
}

// Node counts beyond int: the message names the range without wrapping around.
TEST(HostileServiceTest, RotorNodeCountsDoNotOverflowInMessages) {
  TempDir dir;
  std::string text = SegmentRotor(1000000000);
  text +=
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n"
      "[[shaft_segment]]\nlength = 0.4\ndiameter = 0.02\nelements = 1000000000\n";
  std::ofstream(dir.path() + "/three.toml") << text;
  const auto r = RunGyrosyn(
      "hostile", "synth --rotor " + dir.path() + "/three.toml --out " + dir.path() + "/out");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, Not(HasSubstr("..-")));
}

TEST(HostileServiceTest, CancelStopsAJobDuringItsVerification) {
  TempDir dir;
  ServerProcess server(
      {"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--max-verification-work", "1e13"},
      dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  // 41 nodes, 41 grid points: 401 dense speeds of a 336-state closed loop (about a minute).
  const std::string id = Submit(*c, InlineRotorJob(SegmentRotor(40), 41));
  const json verifying = WaitFor(
      *c, id,
      [](const json& s) { return s.at("progress").at("stage") == "verifying" || IsFinal(s); }, 120);
  ASSERT_EQ(verifying.at("progress").at("stage"), "verifying") << verifying.dump();
  auto del = c->Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 200) << del->body;  // 202: still running after --cancel-wait (5 s)
  const json s = Body(c->Get(("/v1/jobs/" + id).c_str()));
  EXPECT_EQ(s.value("status", ""), "cancelled");
  EXPECT_EQ(Body(c->Get("/v1/health")).value("running", -1), 0);
}

TEST(HostileServiceTest, TheTimeLimitStopsARunningJob) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1",
                        "--max-verification-work", "1e13", "--max-job-seconds", "2"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const std::string id = Submit(*c, InlineRotorJob(SegmentRotor(40), 41));
  const json s = WaitFor(*c, id, IsFinal, 60);
  EXPECT_EQ(s.value("status", ""), "failed");
  EXPECT_THAT(s.value("error", ""),
              HasSubstr("ran longer than this server's limit of 2 s (gyrosyn serve "
                        "--max-job-seconds)"));
  // The worker is free again.
  const std::string next = Submit(*c, SmallJob());
  EXPECT_EQ(WaitFor(*c, next, IsFinal, 60).value("status", ""), "done");
}

TEST(HostileServiceTest, SigtermEndsTheProcessInBoundedTimeAndCheckpointsTheRunningJob) {
  TempDir dir;
  const std::string jobs = dir.path() + "/jobs";
  std::string id;
  {
    ServerProcess server({"--jobs-dir", jobs, "--workers", "1", "--shutdown-grace", "0.5"},
                         dir.path() + "/server.log");
    ASSERT_TRUE(server.ok());
    auto c = server.Client();
    // 200 nodes, 2 grid points, deployment checks on the full model: each verification speed
    // is a 1608-state eigenvalue problem (seconds, not interruptible inside), so the job cannot
    // stop within the 0.5 s grace.
    json job = InlineRotorJob(SegmentRotor(199), 2);
    job["verification"] = {{"model_modes", "full"}};
    id = Submit(*c, job);
    const json verifying = WaitFor(
        *c, id,
        [](const json& s) { return s.at("progress").at("stage") == "verifying" || IsFinal(s); },
        120);
    ASSERT_EQ(verifying.at("progress").at("stage"), "verifying") << verifying.dump();
    server.Signal(SIGTERM);
    EXPECT_EQ(server.WaitExit(5.0), 0);  // 0.5 s grace + the HTTP drain (≤ 2 s)
  }
  const json state = json::parse(ReadAll(jobs + "/" + id + "/state.json"));
  EXPECT_EQ(state.value("status", ""), "queued");
  EXPECT_EQ(state.value("attempts", -1), 0);
  EXPECT_THAT(ReadAll(dir.path() + "/server.log"), HasSubstr("left queued for the next start"));
  // The next start takes it up again.
  ServerProcess again({"--jobs-dir", jobs, "--workers", "1"}, dir.path() + "/server.log");
  ASSERT_TRUE(again.ok());
  auto c = again.Client();
  const json s = Body(c->Get(("/v1/jobs/" + id).c_str()));
  EXPECT_THAT(s.value("status", ""), AnyOf("queued", "running"));
  c->Delete(("/v1/jobs/" + id).c_str());
}

// --- 14, 16: status codes, media types, auth schemes ------------------------------------------

TEST(HostileServiceTest, MediaTypesAuthSchemesAndBadBytesGetTheRightStatus) {
  TempDir dir;
  const std::string token_file = dir.path() + "/token";
  std::ofstream(token_file) << "s3cret\n";
  ServerProcess server(
      {"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--token-file", token_file},
      dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  for (const std::string scheme : {"Bearer", "bearer", "BEARER", "bEaReR"}) {
    auto r = c->Get("/v1/jobs", httplib::Headers{{"Authorization", scheme + " s3cret"}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << scheme;
  }
  for (const std::string bad : {"Basic s3cret", "Bearer", "Bearer s3cret extra", "s3cret"}) {
    auto r = c->Get("/v1/jobs", httplib::Headers{{"Authorization", bad}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401) << bad;
  }
  const httplib::Headers auth = {{"Authorization", "bearer s3cret"}};
  auto post = [&](const std::string& body, const std::string& type) {
    return c->Post("/v1/jobs", auth, body, type.c_str());
  };
  const std::string toml =
      "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\n"
      "solver = \"fast\"\n";
  // A parameter does not make JSON into TOML: the body is read as JSON.
  auto r = post(toml, "application/json; x=toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""), HasSubstr("request body: not valid JSON"));
  r = post(SmallJob().dump(), "application/json; x=toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  r = post(toml, "Application/TOML; charset=UTF-8");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  r = post(toml, "text/x-json-but-not-really");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 415);
  r = post(SmallJob().dump(), "application/json; charset=latin1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 415);
  // 400, never 500: numbers out of range, bytes that are not UTF-8 (body, TOML, path).
  r = post(R"({"synthesis": {"rate": 1e400}})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""),
              HasSubstr("request body: not valid JSON: number overflow"));
  r = post("{\"synthesis\": {\"solver\": \"\xff\xfe\"}}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = post("[synthesis]\nsolver = \"\xff\xfe\"\n", "application/toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = post("[synthesis]\nsolver = 'fast'\nsolver = 'newton'\n", "application/toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = post(R"({"synthesis": {"solver": "fast", "solver": "newton"}})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_THAT(Body(r).value("error", ""), HasSubstr("duplicate key 'synthesis.solver'"));
  r = c->Get("/v1/jobs/%ff%fe", auth);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_TRUE(Body(r).is_object()) << r->body;
  r = c->Get("/v1/jobs/0123456789abcdef/%ff", auth);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  r = c->Put("/v1/jobs", auth, "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "GET, HEAD, POST");
}

// --- 15: what is served names no server path; names are escaped -----------------------------

TEST(HostileServiceTest, ServedFilesShowNoServerPathsAndEscapeNames) {
  TempDir dir;
  const std::string jobs = fs::absolute(dir.path() + "/jobs").string();
  ServerProcess server({"--jobs-dir", jobs, "--workers", "1"}, dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  std::string rotor(gyrosyn::model::DefaultRotorToml());
  const auto name_at = rotor.find("name = \"mbc500\"");
  ASSERT_NE(name_at, std::string::npos);
  rotor.replace(name_at, 15,
                R"X(name = "evil\n# Heading <script>alert(1)</script> **x** [l](http://x)")X");
  json job = SmallJob();
  job["rotor"] = rotor;
  const std::string id = Submit(*c, job);
  const json done = WaitFor(*c, id, IsFinal, 120);
  ASSERT_EQ(done.value("status", ""), "done") << done.dump();
  EXPECT_THAT(done.dump(), Not(HasSubstr(jobs)));
  const json gains = Body(c->Get(("/v1/jobs/" + id + "/gains.json").c_str()));
  EXPECT_EQ(gains.at("rotor").at("path"), "rotor.toml");
  for (const std::string name : {"gains.json", "report.md", "job.json", "gains.h", "gains.csv"}) {
    auto r = c->Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_THAT(r->body, Not(HasSubstr(jobs))) << name;
  }
  const std::string report = c->Get(("/v1/jobs/" + id + "/report.md").c_str())->body;
  EXPECT_THAT(report, Not(HasSubstr("<script>")));
  EXPECT_THAT(report, Not(HasSubstr("\n# Heading")));
  EXPECT_THAT(report, HasSubstr("Rotor: evil \\# Heading &lt;script&gt;alert\\(1\\)&lt;/script&gt; "
                                "\\*\\*x\\*\\* \\[l\\]\\(http://x\\)"));
  // The relative rotor path works where the files are.
  const auto r = RunGyrosyn("hostile", "verify --gains " + jobs + "/" + id + "/gains.json");
  EXPECT_NE(r.code, 2) << r.output;
}

// --- one request never takes the service down ------------------------------------------------

TEST(HostileServiceTest, AnInternalErrorAnswersOnlyThatRequest) {
  TempDir dir;
  const std::string jobs = dir.path() + "/jobs";
  ServerProcess server({"--jobs-dir", jobs, "--workers", "1"}, dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  // The jobs folder turns into a file under the running server: storing a job fails.
  fs::rename(jobs, dir.path() + "/moved");
  std::ofstream(jobs) << "not a folder";
  auto r = c->Post("/v1/jobs", SmallJob().dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 500);
  EXPECT_THAT(Body(r).value("error", ""), HasSubstr("cannot store the job"));
  EXPECT_LT(HealthSeconds(server.port()), 1.0);
  fs::remove(jobs);
  fs::rename(dir.path() + "/moved", jobs);
  const std::string id = Submit(*c, SmallJob());
  EXPECT_EQ(WaitFor(*c, id, IsFinal, 60).value("status", ""), "done");
}

TEST(HostileServiceTest, HundredsOfMutatedRequestsNeverTakeTheServiceDown) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--max-queue",
                        "100000", "--max-body", "65536"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const std::vector<std::string> bases = {
      SmallJob().dump(),
      R"({"rotor": "mbc500_heavy", "reduction": {"method": "balanced", "modes_per_plane": 2},)"
      R"( "weights": {"current_ref": 0.5}, "synthesis": {"grid_points": 5, "solver": "fast"}})",
      "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\nsolver = \"fast\"\n"};
  const std::vector<std::string> tokens = {"[",
                                           "]",
                                           "{",
                                           "}",
                                           "\"",
                                           "\\",
                                           ",",
                                           ":",
                                           "1e400",
                                           "-0",
                                           "null",
                                           "true",
                                           "\xff",
                                           "\xc3",
                                           "\\u0000",
                                           "\\ud800",
                                           "\"rotor\": \"../x.toml\",",
                                           "\"synthesis\": {},",
                                           "\n",
                                           "\r\n",
                                           std::string(200, '['),
                                           "9999999999999999999999",
                                           "\"grid_points\": 2001,",
                                           "NaN"};
  std::mt19937 rng(20240617);
  int answered = 0;
  for (int i = 0; i < 300; ++i) {
    const std::size_t which = i % bases.size();
    std::string body = bases[which];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !body.empty(); ++e) {
      const std::size_t at = rng() % body.size();
      switch (rng() % 5) {
        case 0:
          body[at] = static_cast<char>(rng() % 256);
          break;
        case 1:
          body.erase(at, 1 + rng() % 8);
          break;
        case 2:
          body.insert(at, tokens[rng() % tokens.size()]);
          break;
        case 3:
          body.insert(at, body.substr(at, 1 + rng() % 16));
          break;
        default:
          body.resize(at);
      }
    }
    auto r = c->Post("/v1/jobs", body, which == 2 ? "application/toml" : "application/json");
    ASSERT_TRUE(r) << "no answer to mutation " << i << ": " << body;
    EXPECT_THAT(r->status, AnyOf(201, 400, 413)) << body << "\n→ " << r->body;
    const json answer = Body(r);
    EXPECT_TRUE(answer.is_object() && (answer.contains("error") || answer.contains("id")))
        << r->body;
    ++answered;
  }
  EXPECT_EQ(answered, 300);
  // Garbage instead of HTTP: answered or closed, never fatal.
  for (int i = 0; i < 100; ++i) {
    RawClient raw(server.port());
    std::string junk = i % 2 ? "GET /v1/health HTTP/1.1\r\n" : "";
    const int n = 1 + static_cast<int>(rng() % 200);
    for (int k = 0; k < n; ++k) junk += static_cast<char>(rng() % 256);
    raw.Send(junk + "\r\n\r\n");
    raw.Read(0.05);
  }
  EXPECT_LT(HealthSeconds(server.port()), 1.0);
}

}  // namespace
