// The head of an HTTP/1.x request (RFC 9112 §2–§6: the request line and the
// header fields, up to the blank line) parsed from the bytes a connection has
// received so far, for gist serve's server (web_server.h). A pure function
// over a buffer, so every refusal is testable without a socket.
//
//   HttpHeadParse p = ParseHttpHead(received, scanned, limits);
//   switch (p.outcome) {
//     case HttpHeadOutcome::kIncomplete: ...  // read more, then parse again
//     case HttpHeadOutcome::kRefused: ...     // answer p.status, p.message
//     case HttpHeadOutcome::kComplete: ...    // p.head; the body (if any,
//   }                                         // p.head.content_length bytes)
//                                             // starts at p.head_bytes
//
// Bodies are framed by Content-Length only: a request with Transfer-Encoding
// is refused with 501 (411 would be for a missing length; both headers at
// once, a request-smuggling shape, is 400).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gist::harness {

struct HttpHeadLimits {
  // Bytes of the request line (method, target, version); a longer one is
  // refused with 414 as soon as that many bytes arrived without a line end.
  size_t max_request_line_bytes = 8192;
  // Bytes of the whole head (request line, header fields, blank line); a
  // larger one is refused with 431.
  size_t max_head_bytes = 64 * 1024;
  // Header fields; more are refused with 431.
  int max_header_fields = 100;
};

struct HttpRequestHead {
  std::string method;  // as sent (methods are case-sensitive)
  // The path, percent-decoded ("/%2e%2e/x" → "/../x"; '+' kept), and the
  // query parameters in the order sent, keys and values percent-decoded with
  // '+' as a space. An absolute-form target (http://host/p?q) gives its path
  // and query; "*" gives the path "*".
  std::string path;
  std::vector<std::pair<std::string, std::string>> params;
  int minor_version = 1;  // HTTP/1.0 or HTTP/1.1
  // Header fields in order: names lower-cased, values without surrounding
  // spaces or tabs.
  std::vector<std::pair<std::string, std::string>> headers;
  // Bytes of the body that follows the head (0 without Content-Length). A
  // length of more than 18 digits reads as INT64_MAX (too large for any
  // body limit).
  int64_t content_length = 0;
  // The connection stays open after the answer: HTTP/1.1 unless
  // "Connection: close"; HTTP/1.0 only with "Connection: keep-alive".
  bool keep_alive = true;
  // "Expect: 100-continue": the client waits for a 100 before the body.
  bool expect_continue = false;

  // The first value of header `lower_case_name`, or "" when absent.
  std::string_view Header(std::string_view lower_case_name) const;
};

enum class HttpHeadOutcome {
  kIncomplete,  // no blank line yet, and nothing refused so far
  kComplete,    // head parsed; see head_bytes
  kRefused,     // status and message say why; the connection is to close
};

struct HttpHeadParse {
  HttpHeadOutcome outcome = HttpHeadOutcome::kIncomplete;
  HttpRequestHead head;   // kComplete
  size_t head_bytes = 0;  // kComplete: bytes of the head, blank line included
  // kIncomplete: the `scanned` to pass to the next call, once more bytes
  // have been appended to the same buffer.
  size_t scanned = 0;
  // kRefused: 400 (malformed), 414 (request line too long), 417 (an Expect
  // other than 100-continue), 431 (head too large, too many fields), 501
  // (Transfer-Encoding), 505 (an HTTP version other than 1.0 and 1.1).
  int status = 0;
  std::string message;  // kRefused: for the JSON error body
};

// Parses the head at the start of `received`. Empty lines before the request
// line are skipped (RFC 9112 §2.2). `scanned` is an earlier kIncomplete
// answer's `scanned` for a prefix of the same bytes (0: search from the
// start): passing it keeps a trickled head linear rather than quadratic.
// Cost: O(received.size() - scanned) (plus at most max_request_line_bytes)
// while incomplete, O(head) once complete.
HttpHeadParse ParseHttpHead(std::string_view received,
                            size_t scanned,
                            const HttpHeadLimits& limits);

// The percent-decoding of `s` ("%41" → "A"; a '%' not followed by two hex
// digits is kept as is), with '+' as a space when `plus_as_space` (query
// strings).
std::string PercentDecode(std::string_view s, bool plus_as_space);

}  // namespace gist::harness
