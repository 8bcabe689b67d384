#include "gyrosyn/service/http_server.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_wire.h"

namespace gyrosyn::synthesis {
namespace {

using http_internal::Request;
using http_internal::RequestReader;
using http_internal::Response;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kMaxRequestsPerConnection = 1000;
constexpr double kLingerSeconds = 1.0;            ///< discarding input after an error response
constexpr std::size_t kMaxLingerBytes = 4 << 20;  ///< … at most this much
constexpr double kDrainSeconds = 2.0;             ///< Stop(): answers in progress may finish
constexpr std::size_t kReadChunk = 64 << 10;
constexpr int kReadsPerEvent = 4;  ///< fairness: at most this many reads per connection and turn
constexpr std::size_t kMaxPendingPerLane = 256;

// --- responses ----------------------------------------------------------------------------------

Response JsonResponse(int status, const json& body) {
  Response r;
  r.status = status;
  // replace: a message quoting bytes that are not UTF-8 must not turn into an exception.
  r.body = body.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  return r;
}

Response ErrorResponse(int status, const std::string& message) {
  return JsonResponse(status, json{{"error", message}});
}

/// `text` for a message: at most `max` bytes, control characters as \xNN, in double quotes
/// unless `quotes` is false.
std::string Quote(std::string_view text, std::size_t max = 64, bool quotes = true) {
  std::string out = quotes ? "\"" : "";
  for (std::size_t i = 0; i < text.size() && i < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f || c == '"' || c == '\\') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (text.size() > max) out += "…";
  return quotes ? out + "\"" : out;
}

bool ConstantTimeEqual(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string ContentTypeOf(const std::string& name) {
  auto ends = [&](const char* ext) {
    const std::string e(ext);
    return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".json")) return "application/json";
  if (ends(".md")) return "text/markdown; charset=utf-8";
  if (ends(".csv")) return "text/csv";
  if (ends(".h")) return "text/x-c; charset=utf-8";
  if (ends(".png")) return "image/png";
  return "application/octet-stream";
}

std::vector<std::string> Segments(const std::string& path) {
  std::vector<std::string> out;
  std::size_t from = path.empty() || path[0] != '/' ? 0 : 1;
  while (true) {
    const auto slash = path.find('/', from);
    out.push_back(path.substr(from, slash - from));
    if (slash == std::string::npos) break;
    from = slash + 1;
  }
  return out;
}

// --- routes -------------------------------------------------------------------------------------

/// The route table. Handle() may throw; the caller answers 500/503 for that request.
class Router {
 public:
  Router(JobService& service, const HttpServerOptions& options)
      : service_(service), options_(options) {}

  static bool IsHealth(const Request& req) { return req.path == "/v1/health"; }

  Response Health(const Request& req) const {
    if (req.method != "GET" && req.method != "HEAD") return MethodNotAllowed(req, "GET, HEAD");
    return JsonResponse(200, service_.Health().ToJson());
  }

  Response Handle(const Request& req) const {
    if (IsHealth(req)) return Health(req);
    const std::vector<std::string> seg = Segments(req.path);
    if (seg.size() < 2 || seg[0] != "v1" || seg[1] != "jobs") return NoRoute(req);
    if (auto denied = CheckToken(req)) return *denied;
    const bool get = req.method == "GET" || req.method == "HEAD";
    switch (seg.size()) {
      case 2:
        if (get) return List();
        if (req.method == "POST") return Submit(req);
        return MethodNotAllowed(req, "GET, HEAD, POST");
      case 3:
        if (get) return Status(seg[2]);
        if (req.method == "DELETE") return Cancel(seg[2]);
        return MethodNotAllowed(req, "GET, HEAD, DELETE");
      case 4:
        if (get) return Artefact(seg[2], seg[3]);
        return MethodNotAllowed(req, "GET, HEAD");
      default:
        return NoRoute(req);
    }
  }

 private:
  static Response NoRoute(const Request& req) {
    return ErrorResponse(404, "no route " + req.method + " " + Quote(req.path, 200, false));
  }

  static Response MethodNotAllowed(const Request& req, const std::string& allow) {
    Response r = ErrorResponse(405, "method " + req.method + " not allowed on " +
                                        Quote(req.path, 200, false) + " (allowed: " + allow + ")");
    r.headers.emplace_back("Allow", allow);
    return r;
  }

  std::optional<Response> CheckToken(const Request& req) const {
    if (options_.token.empty()) return std::nullopt;
    const std::string* got = req.Header("authorization");
    if (got) {
      const auto token = http_internal::BearerToken(*got);
      if (token && ConstantTimeEqual(*token, options_.token)) return std::nullopt;
    }
    Response r =
        ErrorResponse(401, got ? "wrong bearer token"
                               : "missing bearer token: send 'Authorization: Bearer <token>'");
    r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"gyrosyn\"");
    return r;
  }

  static std::optional<Response> CheckId(const std::string& id) {
    if (IsValidJobId(id)) return std::nullopt;
    return ErrorResponse(400, "invalid job id " + Quote(id) + ": expected 16 lowercase hex digits");
  }

  Response List() const {
    json jobs = json::array();
    for (const JobRecord& r : service_.List()) jobs.push_back(r.ToJson());
    return JsonResponse(200, json{{"jobs", jobs}});
  }

  Response Submit(const Request& req) const {
    JobFormat format = JobFormat::kJson;
    if (const std::string* type = req.Header("content-type")) {
      const auto media = http_internal::ParseMediaType(*type);
      if (!media)
        return ErrorResponse(415, "Content-Type " + Quote(*type) + " is not a media type");
      const std::string& t = media->type;
      if (t == "application/toml" || t == "application/x-toml" || t == "text/toml" ||
          t == "text/x-toml") {
        format = JobFormat::kToml;
      } else if (t == "application/json" || t == "text/json" ||
                 (t.size() > 5 && t.compare(t.size() - 5, 5, "+json") == 0) ||
                 t == "application/x-www-form-urlencoded" || t == "text/plain") {
        format = JobFormat::kJson;  // the last two: what curl -d sends by default
      } else {
        return ErrorResponse(415, "Content-Type " + Quote(t) +
                                      " is not supported: send application/json or "
                                      "application/toml");
      }
      for (const auto& [name, value] : media->parameters) {
        if (name == "charset" && !http_internal::EqualsIgnoreCase(value, "utf-8") &&
            !http_internal::EqualsIgnoreCase(value, "utf8")) {
          return ErrorResponse(415, "charset " + Quote(value) + " is not supported (UTF-8 only)");
        }
      }
    }
    SubmitOutcome out;
    try {
      out = service_.Submit(req.body, format, "request body");
    } catch (const std::invalid_argument& e) {
      return ErrorResponse(400, e.what());
    }
    if (!out.accepted) {
      Response r = ErrorResponse(out.shutting_down ? 503 : 429, out.message);
      r.headers.emplace_back("Retry-After", "1");
      return r;
    }
    Response r = JsonResponse(
        201, json{{"id", out.id}, {"status", "queued"}, {"url", "/v1/jobs/" + out.id}});
    r.headers.emplace_back("Location", "/v1/jobs/" + out.id);
    return r;
  }

  Response Status(const std::string& id) const {
    if (auto bad = CheckId(id)) return *bad;
    const auto record = service_.Get(id);
    if (!record) return ErrorResponse(404, "no job " + id);
    return JsonResponse(200, record->ToJson());
  }

  Response Artefact(const std::string& id, const std::string& name) const {
    if (auto bad = CheckId(id)) return *bad;
    const auto record = service_.Get(id);
    if (!record) return ErrorResponse(404, "no job " + id);
    const auto& names = JobArtefactNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      return ErrorResponse(404, "no artefact " + Quote(name) + " (artefacts: " + list + ")");
    }
    const auto path = service_.ArtefactPath(id, name);
    if (!path) {
      return ErrorResponse(
          404, "job " + id + " has no " + name + " (status " + ToString(record->status) + ")");
    }
    std::ifstream in(*path, std::ios::binary);
    std::ostringstream data;
    data << in.rdbuf();
    if (!in) return ErrorResponse(500, "cannot read " + name);
    Response r;
    r.status = 200;
    r.content_type = ContentTypeOf(name);
    r.body = data.str();
    return r;
  }

  Response Cancel(const std::string& id) const {
    if (auto bad = CheckId(id)) return *bad;
    const CancelOutcome out = service_.Cancel(id, options_.cancel_wait);
    const auto record = service_.Get(id);
    switch (out) {
      case CancelOutcome::kNotFound:
        return ErrorResponse(404, "no job " + id);
      case CancelOutcome::kAlreadyFinished:
        return ErrorResponse(
            409, "job " + id + " is already " + ToString(record->status) + "; nothing to cancel");
      case CancelOutcome::kCancelled:
        return JsonResponse(200, record->ToJson());
      case CancelOutcome::kCancelling:
        return JsonResponse(202, record->ToJson());
    }
    return ErrorResponse(500, "unknown cancel outcome");
  }

  JobService& service_;
  const HttpServerOptions& options_;
};

/// Runs `handle` and turns anything it throws into an answer for this request only.
template <typename Handle>
Response Guarded(Handle&& handle) {
  try {
    return handle();
  } catch (const std::bad_alloc&) {
    Response r = ErrorResponse(503, "out of memory while handling the request; retry later");
    r.headers.emplace_back("Retry-After", "5");
    return r;
  } catch (const std::exception& e) {
    return ErrorResponse(500, std::string("internal error: ") + e.what());
  } catch (...) {
    return ErrorResponse(500, "internal error");
  }
}

// --- handler threads ----------------------------------------------------------------------------

struct Task {
  std::uint64_t connection = 0;
  Request request;
};

/// A fixed set of threads taking tasks from a bounded queue.
class HandlerLane {
 public:
  HandlerLane(int threads, std::function<void(Task&)> run) : run_(std::move(run)) {
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
  }
  ~HandlerLane() { Stop(); }

  /// False when the queue is full.
  bool TryPush(Task task) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_ || pending_.size() >= kMaxPendingPerLane) return false;
      pending_.push_back(std::move(task));
    }
    cv_.notify_one();
    return true;
  }

  /// Drops what has not started, waits for what has.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      pending_.clear();
    }
    cv_.notify_all();
    for (std::thread& t : threads_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  void Loop() {
    for (;;) {
      Task task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return stopping_ || !pending_.empty(); });
        if (stopping_) return;
        task = std::move(pending_.front());
        pending_.pop_front();
      }
      run_(task);
    }
  }

  std::function<void(Task&)> run_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Task> pending_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace

bool HttpServerOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  auto positive = [](double s) { return s > 0.0 && s <= 86400.0; };
  if (port < 0 || port > 65535) return fail("--listen: port must be in [0, 65535]");
  if (max_body < 16) return fail("--max-body: must be ≥ 16 bytes");
  if (max_connections < 2 || max_connections > 100000) {
    return fail("--max-connections: must be in [2, 100000]");
  }
  if (!positive(header_timeout)) return fail("--header-timeout: must be in (0, 86400] s");
  if (!positive(body_timeout)) return fail("--body-timeout: must be in (0, 86400] s");
  if (!positive(write_timeout)) return fail("--write-timeout: must be in (0, 86400] s");
  if (!positive(keep_alive_timeout)) return fail("--keep-alive-timeout: must be in (0, 86400] s");
  if (handler_threads < 1 || handler_threads > 256) {
    return fail("--http-threads: must be in [1, 256]");
  }
  if (!(cancel_wait >= 0.0 && cancel_wait <= 600.0))
    return fail("--cancel-wait: must be in [0, 600]");
  return true;
}

// --- the event loop -----------------------------------------------------------------------------

namespace {

/// What the event loop shares with HttpServer (the listening socket, the wake-up pipe, the stop
/// flag).
struct ServerCore {
  HttpServerOptions options;
  int listen_fd = -1;
  int port = -1;
  int wake_read = -1, wake_write = -1;
  std::atomic<bool> stop{false};

  void Wake() const {
    const char b = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_write, &b, 1);
  }
  void Log(const std::string& line) const {
    if (options.log) options.log(line);
  }
};

}  // namespace

struct HttpServer::Impl : ServerCore {};

namespace {

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
Clock::duration Duration(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

class EventLoop {
 public:
  EventLoop(ServerCore& impl, JobService& service)
      : impl_(impl),
        options_(impl.options),
        router_(service, impl.options),
        limits_{8192, 16384, 100, static_cast<std::size_t>(impl.options.max_body)},
        buffer_budget_(std::max<std::size_t>(
            std::size_t{32} << 20, 4 * static_cast<std::size_t>(impl.options.max_body))) {}

  void Run() {
    auto run = [this](Task& task) {
      const Request& req = task.request;
      Response r = Guarded([&] { return router_.Handle(req); });
      Complete(task.connection, std::move(r));
    };
    reads_ = std::make_unique<HandlerLane>(std::max(2, options_.handler_threads / 2), run);
    writes_ = std::make_unique<HandlerLane>(options_.handler_threads, run);

    std::vector<pollfd> fds;
    std::vector<std::uint64_t> ids;
    Clock::time_point drain_deadline{};
    for (;;) {
      const Clock::time_point now = Clock::now();
      if (impl_.stop && !stopping_) {
        stopping_ = true;
        drain_deadline = now + Duration(kDrainSeconds);
        if (impl_.listen_fd >= 0) {
          ::close(impl_.listen_fd);
          impl_.listen_fd = -1;
        }
        for (auto it = conns_.begin(); it != conns_.end();) {
          Conn& c = *it->second;
          ++it;
          if (c.phase != Phase::kHandling && c.phase != Phase::kWriting) Close(c);
        }
      }
      if (stopping_) {
        const bool busy = std::any_of(conns_.begin(), conns_.end(), [](const auto& kv) {
          return kv.second->phase == Phase::kHandling || kv.second->phase == Phase::kWriting;
        });
        if (!busy || now >= drain_deadline) break;
      }

      // --- what to wait for ---
      fds.clear();
      ids.clear();
      fds.push_back({impl_.wake_read, POLLIN, 0});
      ids.push_back(0);
      const bool accepting = impl_.listen_fd >= 0 && now >= accept_paused_until_;
      if (accepting) {
        fds.push_back({impl_.listen_fd, POLLIN, 0});
        ids.push_back(0);
      }
      Clock::time_point next = now + std::chrono::seconds(1);
      if (stopping_) next = std::min(next, drain_deadline);
      if (!accepting && impl_.listen_fd >= 0) next = std::min(next, accept_paused_until_);
      for (const auto& [id, c] : conns_) {
        if (c->phase == Phase::kHandling) continue;  // nothing to do until the handler answers
        fds.push_back(
            {c->fd, static_cast<short>(c->phase == Phase::kWriting ? POLLOUT : POLLIN), 0});
        ids.push_back(id);
        next = std::min(next, c->deadline);
      }
      int timeout_ms = static_cast<int>(std::ceil(std::max(0.0, Seconds(next - now)) * 1000.0));
      if (!ready_.empty()) timeout_ms = 0;
      const int n = ::poll(fds.data(), fds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) {
        impl_.Log("http: poll failed: " + std::string(std::strerror(errno)));
        break;
      }

      // --- act ---
      if (fds[0].revents & POLLIN) {
        char buf[256];
        while (::read(impl_.wake_read, buf, sizeof buf) > 0) {
        }
      }
      Safely(0, [&] { TakeCompletions(); });
      std::size_t first_conn = 1;
      if (accepting) {
        if (fds[1].revents & POLLIN) Safely(0, [&] { Accept(); });
        first_conn = 2;
      }
      for (std::size_t i = first_conn; i < fds.size(); ++i) {
        if (fds[i].revents == 0) continue;
        auto it = conns_.find(ids[i]);
        if (it == conns_.end()) continue;
        Conn& c = *it->second;
        const short revents = fds[i].revents;
        Safely(c.id, [&] {
          if (c.phase == Phase::kWriting) {
            Flush(c);
          } else if (revents & (POLLIN | POLLERR | POLLHUP)) {
            Receive(c);
          }
        });
      }
      std::vector<std::uint64_t> ready;
      ready.swap(ready_);
      for (std::uint64_t id : ready) {
        auto it = conns_.find(id);
        if (it != conns_.end()) Safely(id, [&] { Advance(*it->second); });
      }
      Safely(0, [&] { Expire(Clock::now()); });
      LogRefusals();
    }
    for (auto it = conns_.begin(); it != conns_.end();) {
      Conn& c = *it->second;
      ++it;
      Close(c);
    }
    reads_->Stop();
    writes_->Stop();
  }

 private:
  enum class Phase {
    kHead,      ///< waiting for (the rest of) a request head; a fresh or kept-alive connection
    kBody,      ///< head complete, reading the body
    kHandling,  ///< a handler works on the request; nothing is read meanwhile
    kWriting,   ///< sending the answer
    kLinger,    ///< answer sent, output shut down; discarding input until the peer closes
  };

  struct Conn {
    std::uint64_t id = 0;
    int fd = -1;
    Phase phase = Phase::kHead;
    Clock::time_point since;     ///< when the current phase began
    Clock::time_point deadline;  ///< when the current phase must be over
    std::string in;
    RequestReader reader;
    std::string out;
    std::size_t out_pos = 0;
    bool keep_alive = true;
    bool head_only = false;
    bool close_after = false;
    bool peer_closed = false;
    bool idle = true;  ///< kHead with no byte of the next request yet
    int served = 0;
    std::size_t held = 0;  ///< bytes counted in buffered_
    std::size_t discarded = 0;
    std::string request_line;  ///< "METHOD TARGET", for --log-requests
    explicit Conn(const http_internal::WireLimits& limits) : reader(limits) {}
  };

  /// Runs `step` for connection `id` (0: none); an exception (bad_alloc while buffering, say)
  /// closes that connection and nothing else.
  template <typename Step>
  void Safely(std::uint64_t id, Step&& step) {
    try {
      step();
    } catch (const std::exception& e) {
      impl_.Log(std::string("http: dropped a connection after an internal error: ") + e.what());
      auto it = id == 0 ? conns_.end() : conns_.find(id);
      if (it != conns_.end()) Close(*it->second);
    }
  }

  void Complete(std::uint64_t connection, Response response) {
    {
      std::lock_guard<std::mutex> lock(done_mutex_);
      done_.emplace_back(connection, std::move(response));
    }
    impl_.Wake();
  }

  void TakeCompletions() {
    std::vector<std::pair<std::uint64_t, Response>> done;
    {
      std::lock_guard<std::mutex> lock(done_mutex_);
      done.swap(done_);
    }
    for (auto& [id, response] : done) {
      auto it = conns_.find(id);
      if (it == conns_.end() || it->second->phase != Phase::kHandling) continue;
      Respond(*it->second, std::move(response));
    }
  }

  void Accept() {
    for (int k = 0; k < 128; ++k) {
      const int fd = ::accept4(impl_.listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
          // Out of descriptors: stop accepting for a moment instead of spinning on the backlog.
          accept_paused_until_ = Clock::now() + std::chrono::milliseconds(100);
          ++refused_;
        }
        return;  // EAGAIN, or an aborted connection
      }
      if (static_cast<int>(conns_.size()) >= options_.max_connections && !EvictOne()) {
        static const std::string kBusy = SerializeResponse(
            ErrorResponse(503, "too many connections; retry later"), false, false);
        [[maybe_unused]] const ssize_t sent =
            ::send(fd, kBusy.data(), kBusy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        ::close(fd);
        ++refused_;
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      auto c = std::make_unique<Conn>(limits_);
      c->id = ++last_id_;
      c->fd = fd;
      const Clock::time_point now = Clock::now();
      c->phase = Phase::kHead;
      c->since = now;
      c->deadline = now + Duration(options_.header_timeout);
      conns_.emplace(c->id, std::move(c));
    }
  }

  /// Closes the connection that has waited longest for input (lingering first, then idle
  /// keep-alive connections, then the slowest request); false when every one is busy.
  bool EvictOne() {
    Conn* victim = nullptr;
    auto rank = [](const Conn& c) {
      if (c.phase == Phase::kLinger) return 0;
      if (c.phase == Phase::kHead && c.idle && c.served > 0) return 1;
      if (c.phase == Phase::kHead || c.phase == Phase::kBody) return 2;
      return 3;
    };
    for (const auto& [id, c] : conns_) {
      const int r = rank(*c);
      if (r == 3) continue;
      if (!victim || r < rank(*victim) || (r == rank(*victim) && c->since < victim->since)) {
        victim = c.get();
      }
    }
    if (!victim) return false;
    ++evicted_;
    Close(*victim);
    return true;
  }

  void Receive(Conn& c) {
    char buf[kReadChunk];
    for (int k = 0; k < kReadsPerEvent; ++k) {
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
      if (n > 0) {
        if (c.phase == Phase::kLinger) {
          c.discarded += static_cast<std::size_t>(n);
          if (c.discarded > kMaxLingerBytes) return Close(c);
          continue;
        }
        if (c.phase == Phase::kHead && c.idle) {
          // The first byte of a request: from now on the head must be complete in time (on a
          // fresh connection the clock runs since the accept).
          c.idle = false;
          if (c.served > 0) {
            c.since = Clock::now();
            c.deadline = c.since + Duration(options_.header_timeout);
          }
        }
        c.in.append(buf, static_cast<std::size_t>(n));
        if (static_cast<std::size_t>(n) < sizeof buf) break;
        continue;
      }
      if (n == 0) {
        c.peer_closed = true;
        break;
      }
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
      return Close(c);  // ECONNRESET etc.
    }
    if (c.phase == Phase::kLinger) {
      if (c.peer_closed) Close(c);
      return;
    }
    Advance(c);
  }

  /// Feeds what arrived to the request reader and acts on its state.
  void Advance(Conn& c) {
    if (c.phase != Phase::kHead && c.phase != Phase::kBody) return;
    if (c.in.empty() && c.phase == Phase::kHead && c.idle) {
      if (c.peer_closed) Close(c);
      return;
    }
    if (c.phase == Phase::kHead && c.idle) {
      c.idle = false;  // a pipelined request already in the buffer
      c.since = Clock::now();
      c.deadline = c.since + Duration(options_.header_timeout);
    }
    const RequestReader::State state = c.reader.Parse(c.in);
    Hold(c, c.in.size() + c.reader.body_bytes());
    if (state == RequestReader::State::kBody && c.phase == Phase::kHead) {
      c.phase = Phase::kBody;
      c.since = Clock::now();
      c.deadline = c.since + Duration(options_.body_timeout);
      if (c.reader.expects_continue()) {
        static const char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
        [[maybe_unused]] const ssize_t sent =
            ::send(c.fd, kContinue, sizeof kContinue - 1, MSG_NOSIGNAL | MSG_DONTWAIT);
      }
    }
    if (state == RequestReader::State::kError) {
      Response r = ErrorResponse(c.reader.error_status(), c.reader.error_message());
      r.close = true;
      return Respond(c, std::move(r));
    }
    if (state == RequestReader::State::kComplete) {
      Request req = c.reader.TakeRequest();
      Hold(c, c.in.size() + req.body.size());  // counted until the answer is ready
      return Dispatch(c, std::move(req));
    }
    if (buffered_ > buffer_budget_) {
      Response r = ErrorResponse(503, "the server holds too many request bodies; retry later");
      r.close = true;
      r.headers.emplace_back("Retry-After", "1");
      return Respond(c, std::move(r));
    }
    if (c.peer_closed) Close(c);  // the peer stopped sending before the request was complete
  }

  void Dispatch(Conn& c, Request req) {
    c.keep_alive = req.keep_alive;
    c.head_only = req.method == "HEAD";
    c.phase = Phase::kHandling;
    c.since = Clock::now();
    if (options_.log_requests) c.request_line = req.method + " " + req.target;
    if (stopping_) {
      Response r = ErrorResponse(503, "the server is shutting down");
      r.close = true;
      return Respond(c, std::move(r));
    }
    if (Router::IsHealth(req)) {
      // Answered here, on the event loop: health stays answerable when every handler is busy.
      return Respond(c, Guarded([&] { return router_.Health(req); }));
    }
    HandlerLane& lane = (req.method == "GET" || req.method == "HEAD") ? *reads_ : *writes_;
    if (!lane.TryPush(Task{c.id, std::move(req)})) {
      Response r = ErrorResponse(503, "server busy: too many requests waiting; retry later");
      r.headers.emplace_back("Retry-After", "1");
      Respond(c, std::move(r));
    }
  }

  void Respond(Conn& c, Response response) {
    Hold(c, c.in.size());
    if (options_.log_requests && !c.request_line.empty()) {
      impl_.Log(c.request_line + " → " + std::to_string(response.status));
    }
    const bool keep = c.keep_alive && !response.close && !stopping_ && !c.peer_closed &&
                      c.served + 1 < kMaxRequestsPerConnection;
    c.out = SerializeResponse(response, keep, c.head_only);
    c.out_pos = 0;
    c.close_after = !keep;
    c.phase = Phase::kWriting;
    c.since = Clock::now();
    c.deadline = c.since + Duration(options_.write_timeout);
    c.request_line.clear();
    Flush(c);
  }

  void Flush(Conn& c) {
    while (c.out_pos < c.out.size()) {
      const ssize_t n = ::send(c.fd, c.out.data() + c.out_pos, c.out.size() - c.out_pos,
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        c.out_pos += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
      return Close(c);
    }
    std::string().swap(c.out);
    c.out_pos = 0;
    ++c.served;
    const Clock::time_point now = Clock::now();
    if (c.close_after) {
      // Shut our side down, then read what the client still sends until it closes: closing
      // with unread input would reset the connection and the client might never see the answer.
      ::shutdown(c.fd, SHUT_WR);
      c.phase = Phase::kLinger;
      c.since = now;
      c.deadline = now + Duration(kLingerSeconds);
      c.in.clear();
      Hold(c, 0);
      return;
    }
    c.phase = Phase::kHead;
    c.idle = true;
    c.since = now;
    c.deadline = now + Duration(options_.keep_alive_timeout);
    if (!c.in.empty() || c.peer_closed) ready_.push_back(c.id);  // pipelined, or closed
  }

  /// Deadlines: a request not received in time is answered 408; idle, writing and lingering
  /// connections past theirs are closed.
  void Expire(Clock::time_point now) {
    for (auto it = conns_.begin(); it != conns_.end();) {
      Conn& c = *it->second;
      ++it;
      if (c.phase == Phase::kHandling || now < c.deadline) continue;
      if ((c.phase == Phase::kHead && !c.idle) || c.phase == Phase::kBody) {
        ++timed_out_;
        Response r = ErrorResponse(
            408, c.phase == Phase::kHead
                     ? "request head not received within " + Seconds3(options_.header_timeout)
                     : "request body not received within " + Seconds3(options_.body_timeout));
        r.close = true;
        Respond(c, std::move(r));  // may close c
      } else {
        Close(c);
      }
    }
  }

  static std::string Seconds3(double s) {
    std::ostringstream out;
    out << s << " s";
    return out.str();
  }

  void Hold(Conn& c, std::size_t bytes) {
    buffered_ = buffered_ - c.held + bytes;
    c.held = bytes;
  }

  void Close(Conn& c) {
    Hold(c, 0);
    ::close(c.fd);
    conns_.erase(c.id);  // destroys c
  }

  void LogRefusals() {
    if (evicted_ == logged_evicted_ && refused_ == logged_refused_ &&
        timed_out_ == logged_timed_out_) {
      return;
    }
    const Clock::time_point now = Clock::now();
    if (now < next_refusal_log_) return;
    next_refusal_log_ = now + std::chrono::seconds(10);
    impl_.Log("http: " + std::to_string(conns_.size()) + " connections open (limit " +
              std::to_string(options_.max_connections) + "); since the last report " +
              std::to_string(evicted_ - logged_evicted_) + " evicted, " +
              std::to_string(refused_ - logged_refused_) + " refused, " +
              std::to_string(timed_out_ - logged_timed_out_) + " timed out (408)");
    logged_evicted_ = evicted_;
    logged_refused_ = refused_;
    logged_timed_out_ = timed_out_;
  }

  ServerCore& impl_;
  const HttpServerOptions& options_;
  Router router_;
  http_internal::WireLimits limits_;
  std::size_t buffer_budget_;
  std::size_t buffered_ = 0;
  std::map<std::uint64_t, std::unique_ptr<Conn>> conns_;
  std::uint64_t last_id_ = 0;
  std::vector<std::uint64_t> ready_;
  std::mutex done_mutex_;
  std::vector<std::pair<std::uint64_t, Response>> done_;
  bool stopping_ = false;
  Clock::time_point accept_paused_until_{};
  std::uint64_t evicted_ = 0, refused_ = 0, timed_out_ = 0;
  std::uint64_t logged_evicted_ = 0, logged_refused_ = 0, logged_timed_out_ = 0;
  Clock::time_point next_refusal_log_{};
  // Last: destroyed (threads joined) before anything their tasks touch.
  std::unique_ptr<HandlerLane> reads_, writes_;
};

}  // namespace

HttpServer::HttpServer(HttpServerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  const HttpServerOptions& o = impl_->options;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(o.port);
  const int gai =
      ::getaddrinfo(o.host.empty() ? nullptr : o.host.c_str(), service.c_str(), &hints, &found);
  if (gai != 0) {
    throw std::runtime_error("cannot listen on " + o.host + ":" + service + ": " +
                             ::gai_strerror(gai));
  }
  std::string error = "no address";
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd =
        ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    // SO_REUSEADDR (restart while old connections are in TIME_WAIT), never SO_REUSEPORT (that
    // would let a second server share the port).
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, SOMAXCONN) != 0) {
      error = std::strerror(errno);
      ::close(fd);
      continue;
    }
    impl_->listen_fd = fd;
    break;
  }
  ::freeaddrinfo(found);
  if (impl_->listen_fd < 0) {
    throw std::runtime_error("cannot listen on " + o.host + ":" + service + ": " + error);
  }
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  ::getsockname(impl_->listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
  impl_->port = addr.ss_family == AF_INET6
                    ? ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port)
                    : ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_NONBLOCK | O_CLOEXEC) != 0) {
    ::close(impl_->listen_fd);
    throw std::runtime_error(std::string("cannot create a pipe: ") + std::strerror(errno));
  }
  impl_->wake_read = pipe_fds[0];
  impl_->wake_write = pipe_fds[1];
}

HttpServer::~HttpServer() {
  Stop();
  if (impl_->listen_fd >= 0) ::close(impl_->listen_fd);
  ::close(impl_->wake_read);
  ::close(impl_->wake_write);
}

int HttpServer::port() const { return impl_->port; }

void HttpServer::Run(JobService& service) {
  if (impl_->stop) return;
  EventLoop loop(*impl_, service);
  loop.Run();
}

void HttpServer::Stop() {
  impl_->stop = true;
  impl_->Wake();
}

}  // namespace gyrosyn::synthesis
