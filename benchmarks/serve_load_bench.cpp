// Load generator for `gyrosyn serve` (issue 7 figures): submits N small jobs from C client
// threads to a running server, polls each to a final status and prints throughput and latency.
// Bounded: at most --jobs jobs, and it gives up after --timeout seconds.
//
//   serve_load_bench --port 8080 [--host 127.0.0.1] [--jobs 40] [--clients 4] [--timeout 300]
//                    [--token T] [--job '{"synthesis": {...}}']
//
// Latency = from just before POST to the first poll that sees the job done (poll every 10 ms);
// the server-side queue and run times come from the job's `timings`.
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

}  // namespace

int main(int argc, char** argv) {
  std::string host = "127.0.0.1", token;
  int port = 8080, jobs = 40, clients = 4;
  double timeout = 300.0;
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
    } else {
      std::fprintf(stderr,
                   "usage: serve_load_bench --port P [--host H] [--jobs N] [--clients C] "
                   "[--timeout S] [--token T] [--job JSON]\n");
      return 2;
    }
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
