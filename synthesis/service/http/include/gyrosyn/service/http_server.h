// The HTTP/JSON face of the job service (`gyrosyn serve`, docs/service.md). It only maps requests
// onto a JobService (gyrosyn/service/job_service.h), which holds the jobs, the queue and the
// workers.
//
//   POST   /v1/jobs                  job (docs/formats.md keys) as JSON, or TOML with
//                                    Content-Type: application/toml → 201 {id, status, url}
//   GET    /v1/jobs                  {jobs: [status …]} in submission order
//   GET    /v1/jobs/{id}             status, progress, timings, error, result, artefacts
//   GET    /v1/jobs/{id}/{artefact}  one of JobArtefactNames()
//   DELETE /v1/jobs/{id}             cancel (200 cancelled, 202 still stopping, 409 finished)
//   GET    /v1/health                counts; never needs the token
// Every error is JSON {"error": "..."}: 400 bad job (the CLI's message) or malformed request,
// 401 token, 404 unknown route / job / artefact, 405 method, 408 request not received in time,
// 409, 413 body too large, 415 media type, 429 queue full, 431 head too large, 503 busy or
// shutting down, 500 internal error (that request only).
//
// Connections are served by one event loop (poll) that reads every request itself under
// deadlines, so a slow or stalled client holds a socket, never a thread:
//   - the request line and header fields must arrive within header_timeout of the connection
//     becoming ready for a request, the body within body_timeout after them, and a response
//     must be taken within write_timeout; an idle keep-alive connection is closed after
//     keep_alive_timeout;
//   - at most max_connections are open; a new connection beyond that evicts the one that has
//     waited longest for its request to arrive, or is answered 503 when all are busy;
//   - every body, Content-Length or chunked, is limited to max_body (413);
//   - GET /v1/health is answered on the event loop itself, the other routes by handler_threads
//     threads (a bounded queue; 503 when full), each request in its own try/catch: an exception
//     (bad_alloc included) answers that request 500/503 and nothing else.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "gyrosyn/service/job_service.h"

namespace gyrosyn::synthesis {

struct HttpServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                  ///< 0 = any free port (see HttpServer::port())
  std::string token;                ///< non-empty: /v1/jobs* need "Authorization: Bearer <token>"
  int max_body = 1 << 20;           ///< bytes; larger request bodies are answered 413
  double cancel_wait = 5.0;         ///< seconds DELETE waits for a running job to stop (then 202)
  int max_connections = 256;        ///< open connections at most
  double header_timeout = 10.0;     ///< s, request line + header fields
  double body_timeout = 30.0;       ///< s, the body after the head
  double write_timeout = 30.0;      ///< s, sending a response
  double keep_alive_timeout = 5.0;  ///< s, idle between two requests of a connection
  int handler_threads = 4;          ///< threads running the routes other than /v1/health
  bool log_requests = false;        ///< one line per request through `log`
  std::function<void(const std::string&)> log;

  /// Every value in range; *error names the option otherwise.
  bool IsValid(std::string* error) const;
};

class HttpServer {
 public:
  /// Binds and listens on host:port (done when this returns, before any JobService touches its
  /// jobs folder). Throws std::invalid_argument for invalid options, std::runtime_error when it
  /// cannot listen.
  explicit HttpServer(HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// The bound port (the chosen one when options.port was 0).
  int port() const;
  /// Serves `service` until Stop() (called from any thread, also before Run). On Stop it stops
  /// accepting, lets requests being handled finish and their answers go out (at most about
  /// 2 s), closes every connection and returns.
  void Run(JobService& service);
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gyrosyn::synthesis
