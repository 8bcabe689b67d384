// Load generator for `gyrosyn serve` (benchmarks/results/serve.md).
//
// Throughput mode (default): submits N small jobs from C client threads to a running server,
// polls each to a final status and prints throughput and latency. Bounded: at most --jobs jobs,
// and it gives up after --timeout seconds.
//
//   serve_load_bench --port 8080 [--host 127.0.0.1] [--jobs 40] [--clients 4] [--timeout 300]
//                    [--token T] [--job '{"synthesis": {...}}']
//
// Latency = from just before POST to the first poll that sees the job done (poll every 10 ms);
// the server-side queue and run times come from the job's `timings`.
//
// Hostile mode (--slow-clients or --flood-clients > 0): for --duration seconds,
//   - S slow clients each send a request head one header line every --slow-interval seconds and
//     never finish it (reconnecting whenever the server cuts them off);
//   - F flood clients send requests as fast as they can (bad JSON, deeply nested JSON, lists,
//     unknown jobs; every second client opens a new connection per request);
//   - B big-body clients stream chunked bodies of 60 MB;
//   - one prober asks GET /v1/health every 100 ms on a fresh connection.
// It prints the health latency percentiles, failed probes and the flood's answers.
//
//   serve_load_bench --port P --slow-clients 50 --flood-clients 8 [--big-bodies 2]
//                    [--duration 30] [--slow-interval 3]
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <httplib.h>

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Sample {
  std::string status;
  double latency = 0.0;  ///< s, client view
  double queued = 0.0;   ///< s, server view
  double run = 0.0;      ///< s, server view
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

/// A socket to host:port (IPv4 loopback or numeric address); −1 when it cannot connect.
int Connect(const std::string& host, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool SendAll(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

struct HostileOptions {
  std::string host;
  int port = 0;
  int slow = 0, flood = 0, big = 0;
  double duration = 30.0, slow_interval = 3.0;
};

int RunHostile(const HostileOptions& o) {
  std::atomic<bool> stop{false};
  std::atomic<long> slow_cut{0}, slow_connects{0};
  std::atomic<long> flood_answers{0}, flood_5xx{0}, flood_failed{0}, flood_503{0};
  std::atomic<long> big_streams{0}, big_413{0};

  // Slow clients: one thread keeps all of them trickling.
  std::thread slow([&] {
    std::vector<int> fds(static_cast<std::size_t>(o.slow), -1);
    const std::string head =
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n";
    while (!stop) {
      for (int& fd : fds) {
        if (fd >= 0) {
          pollfd p{fd, POLLIN, 0};
          if (::poll(&p, 1, 0) > 0) {  // answered (408) or closed: start over
            ::close(fd);
            fd = -1;
            ++slow_cut;
          }
        }
        if (fd < 0) {
          fd = Connect(o.host, o.port);
          if (fd >= 0 && !SendAll(fd, head)) {
            ::close(fd);
            fd = -1;
          }
          if (fd >= 0) ++slow_connects;
        } else if (!SendAll(fd, "X-Slow: 1\r\n")) {
          ::close(fd);
          fd = -1;
        }
      }
      const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(o.slow_interval));
      while (!stop && Clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (int fd : fds) {
      if (fd >= 0) ::close(fd);
    }
  });

  // Flood clients.
  const std::string deep = std::string(10000, '[') + std::string(10000, ']');
  std::vector<std::thread> flood;
  for (int t = 0; t < o.flood; ++t) {
    flood.emplace_back([&, t] {
      const bool fresh = t % 2 == 1;  // a new connection per request
      auto client = std::make_unique<httplib::Client>(o.host, o.port);
      for (long i = 0; !stop; ++i) {
        if (fresh) client = std::make_unique<httplib::Client>(o.host, o.port);
        client->set_connection_timeout(5, 0);
        client->set_read_timeout(10, 0);
        const int kind = static_cast<int>((i + t) % 4);
        httplib::Result r =
            kind == 0
                ? client->Post("/v1/jobs", "{\"synthesis\": {\"grid_points\": ", "application/json")
            : kind == 1 ? client->Post("/v1/jobs", deep, "application/json")
            : kind == 2 ? client->Get("/v1/jobs")
                        : client->Get("/v1/jobs/0123456789abcdef");
        if (!r) {
          ++flood_failed;
        } else {
          ++flood_answers;
          if (r->status == 503) ++flood_503;
          if (r->status >= 500 && r->status != 503) ++flood_5xx;
        }
      }
    });
  }

  // Big chunked bodies.
  std::vector<std::thread> big;
  for (int t = 0; t < o.big; ++t) {
    big.emplace_back([&] {
      const std::string chunk = "10000\r\n" + std::string(0x10000, ' ') + "\r\n";
      while (!stop) {
        const int fd = Connect(o.host, o.port);
        if (fd < 0) continue;
        ++big_streams;
        SendAll(fd, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n");
        for (int k = 0; k < 915 && !stop && SendAll(fd, chunk); ++k) {  // 60 MB
        }
        char buf[64] = {0};
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 2000) > 0 && ::recv(fd, buf, sizeof buf - 1, 0) > 12 &&
            std::strncmp(buf + 9, "413", 3) == 0) {
          ++big_413;
        }
        ::close(fd);
      }
    });
  }

  // The prober.
  std::vector<double> health;
  long probes = 0, probe_failures = 0;
  const Clock::time_point start = Clock::now();
  const Clock::time_point end = start + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(o.duration));
  while (Clock::now() < end) {
    const Clock::time_point t0 = Clock::now();
    httplib::Client c(o.host, o.port);
    c.set_connection_timeout(5, 0);
    c.set_read_timeout(5, 0);
    auto r = c.Get("/v1/health");
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    ++probes;
    if (r && r->status == 200) {
      health.push_back(seconds);
    } else {
      ++probe_failures;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  stop = true;
  slow.join();
  for (auto& t : flood) t.join();
  for (auto& t : big) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();

  std::printf(
      "| slow clients | flood clients | big bodies | s | health probes | failed | p50 ms | p95 ms "
      "| "
      "p99 ms | max ms | flood answers/s | flood 503 | flood other 5xx | flood no answer | slow "
      "heads cut off | 60 MB bodies refused |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf(
      "| %d | %d | %d | %.0f | %ld | %ld | %.1f | %.1f | %.1f | %.1f | %.0f | %ld | %ld | %ld | "
      "%ld "
      "| %ld / %ld |\n",
      o.slow, o.flood, o.big, wall, probes, probe_failures, 1e3 * Percentile(health, 0.5),
      1e3 * Percentile(health, 0.95), 1e3 * Percentile(health, 0.99),
      health.empty() ? 0.0 : 1e3 * *std::max_element(health.begin(), health.end()),
      static_cast<double>(flood_answers) / wall, flood_503.load(), flood_5xx.load(),
      flood_failed.load(), slow_cut.load(), big_413.load(), big_streams.load());
  const double worst = health.empty() ? 1e9 : *std::max_element(health.begin(), health.end());
  return probe_failures == 0 && worst < 1.0 && flood_5xx == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string host = "127.0.0.1", token;
  int port = 8080, jobs = 40, clients = 4;
  double timeout = 300.0;
  HostileOptions hostile;
  std::string job =
      R"({"reduction": {"modes_per_plane": 2}, "synthesis": {"grid_points": 5, "solver": "fast"}})";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "serve_load_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--host") {
      host = next();
    } else if (a == "--port") {
      port = std::atoi(next().c_str());
    } else if (a == "--jobs") {
      jobs = std::atoi(next().c_str());
    } else if (a == "--clients") {
      clients = std::atoi(next().c_str());
    } else if (a == "--timeout") {
      timeout = std::atof(next().c_str());
    } else if (a == "--token") {
      token = next();
    } else if (a == "--job") {
      job = next();
    } else if (a == "--slow-clients") {
      hostile.slow = std::atoi(next().c_str());
    } else if (a == "--flood-clients") {
      hostile.flood = std::atoi(next().c_str());
    } else if (a == "--big-bodies") {
      hostile.big = std::atoi(next().c_str());
    } else if (a == "--duration") {
      hostile.duration = std::atof(next().c_str());
    } else if (a == "--slow-interval") {
      hostile.slow_interval = std::atof(next().c_str());
    } else {
      std::fprintf(stderr,
                   "usage: serve_load_bench --port P [--host H] [--jobs N] [--clients C] "
                   "[--timeout S] [--token T] [--job JSON]\n"
                   "       serve_load_bench --port P --slow-clients S --flood-clients F "
                   "[--big-bodies B] [--duration S] [--slow-interval S]\n");
      return 2;
    }
  }
  if (hostile.slow > 0 || hostile.flood > 0 || hostile.big > 0) {
    if (port <= 0 || hostile.slow < 0 || hostile.slow > 10000 || hostile.flood < 0 ||
        hostile.flood > 256 || hostile.big < 0 || hostile.big > 64 ||
        !(hostile.duration > 0 && hostile.duration <= 3600) ||
        !(hostile.slow_interval > 0 && hostile.slow_interval <= 60)) {
      std::fprintf(stderr, "serve_load_bench: bad arguments\n");
      return 2;
    }
    hostile.host = host;
    hostile.port = port;
    return RunHostile(hostile);
  }
  if (port <= 0 || jobs < 1 || jobs > 100000 || clients < 1 || clients > 256 || timeout <= 0) {
    std::fprintf(stderr, "serve_load_bench: bad arguments\n");
    return 2;
  }
  httplib::Headers headers;
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
  int workers = 0;
  {
    httplib::Client c(host, port);
    auto h = c.Get("/v1/health");
    if (!h || h->status != 200) {
      std::fprintf(stderr, "serve_load_bench: no server at %s:%d\n", host.c_str(), port);
      return 1;
    }
    workers = json::parse(h->body).value("workers", 0);
  }

  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
  std::atomic<int> next_job{0};
  std::mutex mutex;
  std::vector<Sample> samples;
  int refused = 0;
  std::vector<std::thread> threads;
  for (int t = 0; t < clients; ++t) {
    threads.emplace_back([&] {
      httplib::Client c(host, port);
      c.set_read_timeout(60, 0);
      while (next_job.fetch_add(1) < jobs && Clock::now() < deadline) {
        const Clock::time_point t0 = Clock::now();
        auto r = c.Post("/v1/jobs", headers, job, "application/json");
        if (!r || r->status != 201) {
          std::lock_guard<std::mutex> lock(mutex);
          ++refused;
          if (r) std::fprintf(stderr, "refused: %d %s", r->status, r->body.c_str());
          continue;
        }
        const std::string id = json::parse(r->body).value("id", "");
        Sample s;
        s.status = "timeout";
        while (Clock::now() < deadline) {
          auto g = c.Get(("/v1/jobs/" + id).c_str(), headers);
          if (g && g->status == 200) {
            const json st = json::parse(g->body);
            const std::string status = st.value("status", "");
            if (status == "done" || status == "failed" || status == "cancelled") {
              s.status = status;
              s.latency = std::chrono::duration<double>(Clock::now() - t0).count();
              s.queued = st["timings"].value("queued_seconds", 0.0);
              s.run = st["timings"].value("run_seconds", 0.0);
              break;
            }
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        std::lock_guard<std::mutex> lock(mutex);
        samples.push_back(s);
      }
    });
  }
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();

  std::vector<double> latency, queued, run;
  int done = 0;
  for (const Sample& s : samples) {
    if (s.status != "done") continue;
    ++done;
    latency.push_back(s.latency);
    queued.push_back(s.queued);
    run.push_back(s.run);
  }
  std::printf(
      "| workers | clients | jobs done | refused | not done | wall s | jobs/s | "
      "latency mean s | p50 | p95 | max | server run mean s | server queue mean s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf(
      "| %d | %d | %d | %d | %d | %.2f | %.2f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n",
      workers, clients, done, refused, static_cast<int>(samples.size()) - done, wall, done / wall,
      Mean(latency), Percentile(latency, 0.5), Percentile(latency, 0.95),
      latency.empty() ? 0.0 : *std::max_element(latency.begin(), latency.end()), Mean(run),
      Mean(queued));
  return done == jobs ? 0 : 1;
}
