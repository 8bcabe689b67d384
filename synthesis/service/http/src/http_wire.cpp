#include "http_wire.h"

#include <algorithm>
#include <cctype>
#include <cstdint>

namespace gyrosyn::synthesis::http_internal {
namespace {

bool IsTokenChar(unsigned char c) {
  if (std::isalnum(c)) return true;
  switch (c) {
    case '!':
    case '#':
    case '$':
    case '%':
    case '&':
    case '\'':
    case '*':
    case '+':
    case '-':
    case '.':
    case '^':
    case '_':
    case '`':
    case '|':
    case '~':
      return true;
    default:
      return false;
  }
}

bool IsToken(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return IsTokenChar(static_cast<unsigned char>(c));
  });
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Splits a comma-separated field value into trimmed, non-empty elements.
std::vector<std::string_view> ListElements(std::string_view value) {
  std::vector<std::string_view> out;
  while (true) {
    const auto comma = value.find(',');
    const std::string_view item = Trim(value.substr(0, comma));
    if (!item.empty()) out.push_back(item);
    if (comma == std::string_view::npos) break;
    value.remove_prefix(comma + 1);
  }
  return out;
}

/// The line [from, newline) without a trailing CR.
std::string_view LineAt(const std::string& in, std::size_t from, std::size_t newline) {
  std::string_view line(in.data() + from, newline - from);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

}  // namespace

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

const std::string* Request::Header(std::string_view lower_name) const {
  for (const auto& [name, value] : headers) {
    if (name == lower_name) return &value;
  }
  return nullptr;
}

RequestReader::State RequestReader::Fail(int status, std::string message) {
  state_ = State::kError;
  error_status_ = status;
  error_message_ = std::move(message);
  return state_;
}

RequestReader::State RequestReader::Parse(std::string& in) {
  if (state_ == State::kHead) {
    // Find the empty line that ends the head, one line at a time (scan_from_ = the start of the
    // first line not yet seen, so every byte is looked at once).
    std::size_t head_end = std::string::npos;
    while (head_end == std::string::npos) {
      const std::size_t newline = in.find('\n', scan_from_);
      if (newline == std::string::npos) {
        if (scan_from_ == 0 && in.size() > limits_.max_request_line) {
          return Fail(414, "request line longer than " + std::to_string(limits_.max_request_line) +
                               " bytes");
        }
        if (in.size() > limits_.max_head) {
          return Fail(431,
                      "request head longer than " + std::to_string(limits_.max_head) + " bytes");
        }
        return state_;
      }
      const std::string_view line = LineAt(in, scan_from_, newline);
      if (line.empty()) {
        if (scan_from_ == 0) {  // empty lines before the request line are ignored (RFC 9112 §2.2)
          in.erase(0, newline + 1);
          continue;
        }
        head_end = newline + 1;
        break;
      }
      if (scan_from_ == 0 && newline > limits_.max_request_line) {
        return Fail(
            414, "request line longer than " + std::to_string(limits_.max_request_line) + " bytes");
      }
      if (newline + 1 > limits_.max_head) {
        return Fail(431, "request head longer than " + std::to_string(limits_.max_head) + " bytes");
      }
      scan_from_ = newline + 1;
    }
    const std::string head = in.substr(0, head_end);
    in.erase(0, head_end);
    scan_from_ = 0;
    if (ParseHead(head) == State::kError) return state_;
  }
  if (state_ != State::kBody) return state_;
  if (body_ == Body::kLength) {
    if (in.size() < remaining_) return state_;
    request_.body = in.substr(0, remaining_);
    in.erase(0, remaining_);
    remaining_ = 0;
    state_ = State::kComplete;
    return state_;
  }
  return ParseChunked(in);
}

RequestReader::State RequestReader::ParseHead(std::string_view head) {
  std::vector<std::string_view> lines;
  while (!head.empty()) {
    const auto newline = head.find('\n');
    std::string_view line = head.substr(0, newline);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\r') != std::string_view::npos) return Fail(400, "stray CR in the request head");
    if (!line.empty()) lines.push_back(line);
    if (newline == std::string_view::npos) break;
    head.remove_prefix(newline + 1);
  }
  if (lines.empty()) return Fail(400, "empty request");

  // --- request line: METHOD SP TARGET SP HTTP/1.x ---
  const std::string_view request_line = lines.front();
  const auto sp1 = request_line.find(' ');
  const auto sp2 = sp1 == std::string_view::npos ? sp1 : request_line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || request_line.find(' ', sp2 + 1) != std::string_view::npos) {
    return Fail(400, "malformed request line (expected METHOD TARGET HTTP/1.1)");
  }
  const std::string_view method = request_line.substr(0, sp1);
  const std::string_view target = request_line.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = request_line.substr(sp2 + 1);
  if (!IsToken(method) || method.size() > 32) return Fail(400, "malformed request method");
  if (version == "HTTP/1.1") {
    request_.minor_version = 1;
  } else if (version == "HTTP/1.0") {
    request_.minor_version = 0;
  } else if (version.size() == 8 && version.substr(0, 5) == "HTTP/" && std::isdigit(version[5]) &&
             version[6] == '.' && std::isdigit(version[7])) {
    return Fail(505, "HTTP version " + std::string(version) + " is not supported (use HTTP/1.1)");
  } else {
    return Fail(400, "malformed HTTP version");
  }
  if (target.empty()) return Fail(400, "empty request target");
  for (char c : target) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f) return Fail(400, "control character in the request target");
  }
  request_.method = std::string(method);
  request_.target = std::string(target);
  std::string_view raw_path = target;
  if (raw_path.front() != '/') {
    // absolute-form (http://host/path), as proxies send it; anything else is not a path.
    const auto scheme = raw_path.find("://");
    if (scheme == std::string_view::npos) return Fail(400, "the request target must be a path");
    const auto slash = raw_path.find('/', scheme + 3);
    raw_path = slash == std::string_view::npos ? std::string_view("/") : raw_path.substr(slash);
  }
  raw_path = raw_path.substr(0, raw_path.find_first_of("?#"));
  std::string path;
  for (std::size_t i = 0; i < raw_path.size(); ++i) {
    if (raw_path[i] != '%') {
      path += raw_path[i];
      continue;
    }
    const int hi = i + 2 < raw_path.size() ? HexValue(raw_path[i + 1]) : -1;
    const int lo = i + 2 < raw_path.size() ? HexValue(raw_path[i + 2]) : -1;
    if (hi < 0 || lo < 0) return Fail(400, "malformed percent-encoding in the request path");
    const char decoded = static_cast<char>(hi * 16 + lo);
    if (decoded == '\0') return Fail(400, "NUL byte in the request path");
    path += decoded;
    i += 2;
  }
  request_.path = std::move(path);

  // --- header fields ---
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const std::string_view line = lines[k];
    if (line.front() == ' ' || line.front() == '\t') {
      return Fail(400, "obsolete line folding in the header fields");
    }
    const auto colon = line.find(':');
    if (colon == std::string_view::npos || !IsToken(line.substr(0, colon))) {
      return Fail(400, "malformed header field");
    }
    const std::string_view value = Trim(line.substr(colon + 1));
    for (char c : value) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t') || u == 0x7f) {
        return Fail(400, "control character in a header field value");
      }
    }
    if (request_.headers.size() >= limits_.max_header_fields) {
      return Fail(431, "more than " + std::to_string(limits_.max_header_fields) + " header fields");
    }
    request_.headers.emplace_back(Lower(line.substr(0, colon)), std::string(value));
  }

  // --- connection, expectation, framing ---
  request_.keep_alive = request_.minor_version >= 1;
  std::string transfer_coding, content_length;
  bool have_te = false, have_cl = false;
  for (const auto& [name, value] : request_.headers) {
    if (name == "connection") {
      for (std::string_view option : ListElements(value)) {
        if (EqualsIgnoreCase(option, "close")) request_.keep_alive = false;
        if (EqualsIgnoreCase(option, "keep-alive") && request_.minor_version == 0) {
          request_.keep_alive = true;
        }
      }
    } else if (name == "transfer-encoding") {
      transfer_coding += (have_te ? "," : "") + value;
      have_te = true;
    } else if (name == "content-length") {
      content_length += (have_cl ? "," : "") + value;
      have_cl = true;
    } else if (name == "expect") {
      if (!EqualsIgnoreCase(Trim(value), "100-continue")) {
        return Fail(417, "unsupported expectation \"" + value + "\"");
      }
      expect_continue_ = true;
    }
  }
  if (have_te && have_cl) {
    return Fail(400, "a request may not have both Content-Length and Transfer-Encoding");
  }
  if (have_te) {
    const auto codings = ListElements(transfer_coding);
    if (codings.size() != 1 || !EqualsIgnoreCase(codings.front(), "chunked")) {
      return Fail(501,
                  "transfer coding \"" + transfer_coding + "\" is not supported (only chunked)");
    }
    body_ = Body::kChunkSize;
    state_ = State::kBody;
    return state_;
  }
  std::uint64_t length = 0;
  if (have_cl) {
    bool first = true;
    for (std::string_view item : ListElements(content_length)) {
      if (item.size() > 18 ||
          !std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return Fail(400, "malformed Content-Length");
      }
      std::uint64_t v = 0;
      for (char c : item) v = v * 10 + static_cast<std::uint64_t>(c - '0');
      if (!first && v != length) return Fail(400, "conflicting Content-Length values");
      length = v;
      first = false;
    }
    if (first) return Fail(400, "malformed Content-Length");
  }
  if (length > limits_.max_body) {
    return Fail(413, "request body too large: " + std::to_string(length) +
                         " bytes exceed the limit of " + std::to_string(limits_.max_body) +
                         " bytes");
  }
  if (length == 0) {
    expect_continue_ = false;
    body_ = Body::kNone;
    state_ = State::kComplete;
    return state_;
  }
  body_ = Body::kLength;
  remaining_ = static_cast<std::size_t>(length);
  state_ = State::kBody;
  return state_;
}

RequestReader::State RequestReader::ParseChunked(std::string& in) {
  std::size_t pos = 0;
  bool progress = true;
  while (progress && state_ == State::kBody) {
    progress = false;
    switch (body_) {
      case Body::kChunkSize: {
        const std::size_t newline = in.find('\n', pos);
        if (newline == std::string::npos) {
          if (in.size() - pos > 1024) return Fail(400, "chunk size line longer than 1024 bytes");
          break;
        }
        std::string_view line = LineAt(in, pos, newline);
        line = Trim(line.substr(0, line.find(';')));  // chunk extensions are ignored
        if (line.empty() || line.size() > 16 ||
            !std::all_of(line.begin(), line.end(), [](char c) { return HexValue(c) >= 0; })) {
          return Fail(400, "malformed chunk size");
        }
        std::uint64_t size = 0;
        for (char c : line) size = size * 16 + static_cast<std::uint64_t>(HexValue(c));
        if (size > limits_.max_body - request_.body.size()) {
          return Fail(413, "request body too large: the chunked body exceeds the limit of " +
                               std::to_string(limits_.max_body) + " bytes");
        }
        pos = newline + 1;
        remaining_ = static_cast<std::size_t>(size);
        body_ = size == 0 ? Body::kTrailers : Body::kChunkData;
        progress = true;
        break;
      }
      case Body::kChunkData: {
        const std::size_t n = std::min(remaining_, in.size() - pos);
        request_.body.append(in, pos, n);
        pos += n;
        remaining_ -= n;
        if (remaining_ == 0) {
          body_ = Body::kChunkEnd;
          progress = true;
        }
        break;
      }
      case Body::kChunkEnd:
        if (pos < in.size() && in[pos] == '\n') {
          pos += 1;
        } else if (pos + 1 < in.size() && in[pos] == '\r' && in[pos + 1] == '\n') {
          pos += 2;
        } else if (pos < in.size() && !(in[pos] == '\r' && pos + 1 == in.size())) {
          return Fail(400, "chunk data not followed by CRLF");
        } else {
          break;
        }
        body_ = Body::kChunkSize;
        progress = true;
        break;
      case Body::kTrailers: {
        const std::size_t newline = in.find('\n', pos);
        if (newline == std::string::npos) {
          if (trailer_bytes_ + (in.size() - pos) > limits_.max_head) {
            return Fail(431, "chunked trailer fields longer than " +
                                 std::to_string(limits_.max_head) + " bytes");
          }
          break;
        }
        trailer_bytes_ += newline + 1 - pos;
        if (trailer_bytes_ > limits_.max_head) {
          return Fail(431, "chunked trailer fields longer than " +
                               std::to_string(limits_.max_head) + " bytes");
        }
        const bool last = LineAt(in, pos, newline).empty();
        pos = newline + 1;
        if (last) {
          state_ = State::kComplete;
        } else {
          progress = true;  // a trailer field: ignored
        }
        break;
      }
      case Body::kNone:
      case Body::kLength:
        break;
    }
  }
  in.erase(0, pos);
  return state_;
}

Request RequestReader::TakeRequest() {
  Request out = std::move(request_);
  request_ = Request{};
  state_ = State::kHead;
  body_ = Body::kNone;
  scan_from_ = 0;
  remaining_ = 0;
  trailer_bytes_ = 0;
  expect_continue_ = false;
  return out;
}

const char* ReasonPhrase(int status) {
  switch (status) {
    case 100:
      return "Continue";
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 202:
      return "Accepted";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 409:
      return "Conflict";
    case 413:
      return "Content Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 417:
      return "Expectation Failed";
    case 429:
      return "Too Many Requests";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Status";
  }
}

std::string SerializeResponse(const Response& response, bool keep_alive, bool head_only) {
  std::string out =
      "HTTP/1.1 " + std::to_string(response.status) + " " + ReasonPhrase(response.status) + "\r\n";
  if (!response.content_type.empty()) out += "Content-Type: " + response.content_type + "\r\n";
  out += "Content-Length: " + std::to_string(response.body.size()) + "\r\n";
  out += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  out += "Cache-Control: no-store\r\n";
  for (const auto& [name, value] : response.headers) out += name + ": " + value + "\r\n";
  out += "\r\n";
  if (!head_only) out += response.body;
  return out;
}

std::optional<MediaType> ParseMediaType(std::string_view value) {
  MediaType out;
  std::size_t i = value.find(';');
  const std::string_view type = Trim(value.substr(0, i));
  const auto slash = type.find('/');
  if (slash == std::string_view::npos || !IsToken(type.substr(0, slash)) ||
      !IsToken(type.substr(slash + 1))) {
    return std::nullopt;
  }
  out.type = Lower(type);
  while (i != std::string_view::npos && i < value.size()) {
    ++i;  // past ';'
    while (i < value.size() && (value[i] == ' ' || value[i] == '\t')) ++i;
    if (i >= value.size()) break;
    const std::size_t eq = value.find('=', i);
    if (eq == std::string_view::npos) return std::nullopt;
    const std::string_view name = Trim(value.substr(i, eq - i));
    if (!IsToken(name)) return std::nullopt;
    std::string parameter;
    i = eq + 1;
    if (i < value.size() && value[i] == '"') {
      ++i;
      bool closed = false;
      while (i < value.size()) {
        const char c = value[i++];
        if (c == '\\' && i < value.size()) {
          parameter += value[i++];
        } else if (c == '"') {
          closed = true;
          break;
        } else {
          parameter += c;
        }
      }
      if (!closed) return std::nullopt;
      while (i < value.size() && (value[i] == ' ' || value[i] == '\t')) ++i;
      if (i < value.size() && value[i] != ';') return std::nullopt;
    } else {
      const std::size_t end = value.find(';', i);
      parameter = std::string(Trim(value.substr(i, end - i)));
      if (!IsToken(parameter)) return std::nullopt;
      i = end;
    }
    out.parameters.emplace_back(Lower(name), parameter);
  }
  return out;
}

std::optional<std::string> BearerToken(std::string_view authorization) {
  std::string_view v = Trim(authorization);
  const auto space = v.find_first_of(" \t");
  if (space == std::string_view::npos || !EqualsIgnoreCase(v.substr(0, space), "bearer")) {
    return std::nullopt;
  }
  const std::string_view token = Trim(v.substr(space));
  if (token.empty() || token.find_first_of(" \t") != std::string_view::npos) return std::nullopt;
  return std::string(token);
}

}  // namespace gyrosyn::synthesis::http_internal
