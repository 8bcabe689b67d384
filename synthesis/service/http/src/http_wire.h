// Internal to gyrosyn::service_http: HTTP/1.1 requests read incrementally from a byte buffer under
// hard limits, and responses written as bytes (RFC 9112). No sockets here; the event loop in
// http_server.cpp feeds a RequestReader whatever arrived and acts on its state.
//
// Limits (WireLimits): request line ≤ 8 KiB (else 414), request line + header fields ≤ 16 KiB
// and ≤ 100 fields (else 431), body ≤ max_body bytes whether sent with Content-Length or chunked
// (else 413, decided from Content-Length before the body is read, or as soon as the decoded
// chunks pass the limit). Refused outright (400): obsolete line folding, Content-Length together
// with Transfer-Encoding, conflicting Content-Lengths, malformed chunk framing, control
// characters in header values; a transfer coding other than chunked is 501, an HTTP version
// other than 1.0/1.1 is 505.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gyrosyn::synthesis::http_internal {

struct WireLimits {
  std::size_t max_request_line = 8192;
  std::size_t max_head = 16384;  ///< request line + header fields; also bounds chunked trailers
  std::size_t max_header_fields = 100;
  std::size_t max_body = 1 << 20;
};

struct Request {
  std::string method;  ///< as sent (methods are case-sensitive)
  std::string target;  ///< the raw request target
  std::string path;    ///< percent-decoded path, without query and fragment
  int minor_version = 1;
  std::vector<std::pair<std::string, std::string>> headers;  ///< names in lower case
  std::string body;                                          ///< de-chunked
  bool keep_alive = true;

  /// The value of the first field `lower_name`, or null.
  const std::string* Header(std::string_view lower_name) const;
};

class RequestReader {
 public:
  enum class State {
    kHead,      ///< reading the request line and header fields
    kBody,      ///< head complete, reading the body
    kComplete,  ///< a whole request is ready (TakeRequest)
    kError,     ///< the request is refused: error_status(), error_message()
  };

  explicit RequestReader(WireLimits limits) : limits_(limits) {}

  /// Parses what it can from the front of `in` and removes the bytes it used (bytes of a
  /// following pipelined request stay in `in`). Call again when more bytes arrived.
  State Parse(std::string& in);
  State state() const { return state_; }
  /// The head asked for "Expect: 100-continue" and a body follows.
  bool expects_continue() const { return expect_continue_; }
  /// Bytes of body held so far (for the server's memory budget).
  std::size_t body_bytes() const { return request_.body.size(); }
  int error_status() const { return error_status_; }
  const std::string& error_message() const { return error_message_; }
  /// The complete request; the reader is ready for the next one.
  Request TakeRequest();

 private:
  enum class Body { kNone, kLength, kChunkSize, kChunkData, kChunkEnd, kTrailers };
  State Fail(int status, std::string message);
  State ParseHead(std::string_view head);
  State ParseChunked(std::string& in);

  WireLimits limits_;
  State state_ = State::kHead;
  Body body_ = Body::kNone;
  Request request_;
  std::size_t scan_from_ = 0;  ///< where to continue looking for the end of the head
  std::size_t remaining_ = 0;  ///< body bytes still expected (Content-Length / current chunk)
  std::size_t trailer_bytes_ = 0;
  bool expect_continue_ = false;
  int error_status_ = 0;
  std::string error_message_;
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra fields
  bool close = false;  ///< close the connection after this response
};

const char* ReasonPhrase(int status);
/// Status line, Content-Type, Content-Length, Connection and the extra fields, then the body
/// (omitted for HEAD).
std::string SerializeResponse(const Response& response, bool keep_alive, bool head_only);

/// A Content-Type value split into "type/subtype" (lower case) and its parameters (names lower
/// case, values unquoted). nullopt when it is not a media type.
struct MediaType {
  std::string type;
  std::vector<std::pair<std::string, std::string>> parameters;
};
std::optional<MediaType> ParseMediaType(std::string_view value);

/// The credentials of "Authorization: Bearer <token>" (the scheme is case-insensitive, RFC 9110
/// §11.1); nullopt for another scheme or a malformed value.
std::optional<std::string> BearerToken(std::string_view authorization);

/// Case-insensitive ASCII comparison.
bool EqualsIgnoreCase(std::string_view a, std::string_view b);

}  // namespace gyrosyn::synthesis::http_internal
