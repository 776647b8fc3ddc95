#include "http_request.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace gist::harness {
namespace {

bool IsTokenChar(char c) {
  if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
      (c >= '0' && c <= '9'))
    return true;
  return std::strchr("!#$%&'*+-.^_`|~", c) != nullptr && c != '\0';
}

bool IsToken(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), IsTokenChar);
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t'))
    s.remove_suffix(1);
  return s;
}

// Calls f on each comma-separated element of a field value, trimmed.
template <typename F>
void ForEachElement(std::string_view value, F f) {
  for (;;) {
    const size_t comma = value.find(',');
    f(Trim(value.substr(0, comma)));
    if (comma == std::string_view::npos) return;
    value.remove_prefix(comma + 1);
  }
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

HttpHeadParse Refuse(int status, std::string message) {
  HttpHeadParse p;
  p.outcome = HttpHeadOutcome::kRefused;
  p.status = status;
  p.message = std::move(message);
  return p;
}

// Where the head starts: after any empty lines. `*incomplete` when the
// received bytes end inside that run of empty lines.
size_t SkipEmptyLines(std::string_view r, bool* incomplete) {
  size_t i = 0;
  *incomplete = false;
  while (i < r.size()) {
    if (r[i] == '\n') {
      ++i;
    } else if (r[i] == '\r') {
      if (i + 1 == r.size()) {
        *incomplete = true;
        return i;
      }
      if (r[i + 1] != '\n') return i;  // a stray CR: the line parse refuses it
      i += 2;
    } else {
      return i;
    }
  }
  *incomplete = true;
  return i;
}

// The end of the head (just past its blank line) searching for line ends
// from `from`, or npos; *resume is where a later search may start.
size_t FindHeadEnd(std::string_view r, size_t from, size_t* resume) {
  size_t i = from;
  while (i < r.size()) {
    const void* nl = std::memchr(r.data() + i, '\n', r.size() - i);
    if (!nl) break;
    i = static_cast<size_t>(static_cast<const char*>(nl) - r.data());
    if (i + 1 < r.size() && r[i + 1] == '\n') return i + 2;
    if (i + 2 < r.size() && r[i + 1] == '\r' && r[i + 2] == '\n') return i + 3;
    if (i + 1 == r.size() || (i + 2 == r.size() && r[i + 1] == '\r')) {
      *resume = i;  // the line end is at the edge of what arrived
      return std::string_view::npos;
    }
    ++i;
  }
  *resume = r.size();
  return std::string_view::npos;
}

// Path and query of a request target, decoded into `head`; false when it
// is not a target.
bool ParseTarget(std::string_view target, HttpRequestHead* head) {
  // (assign(1, c): GCC 12 warns falsely on assigning a literal here.)
  if (target == "*") {
    head->path.assign(1, '*');
    return true;
  }
  const std::string scheme = Lower(target.substr(0, 8));
  if (scheme.starts_with("http://") || scheme.starts_with("https://")) {
    // Absolute form: the authority is dropped, the path is "/" if none.
    target.remove_prefix(target.find("//") + 2);
    target.remove_prefix(std::min(target.find_first_of("/?"), target.size()));
    if (target.empty() || target.front() == '?') head->path.assign(1, '/');
  } else if (target.empty() || target.front() != '/') {
    return false;
  }
  const size_t q = target.find('?');
  if (head->path.empty())
    head->path = PercentDecode(target.substr(0, q), /*plus_as_space=*/false);
  if (q == std::string_view::npos) return true;
  std::string_view query = target.substr(q + 1);
  for (;;) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (!pair.empty()) {
      const size_t eq = pair.find('=');
      head->params.emplace_back(
          PercentDecode(pair.substr(0, eq), /*plus_as_space=*/true),
          eq == std::string_view::npos
              ? std::string()
              : PercentDecode(pair.substr(eq + 1), /*plus_as_space=*/true));
    }
    if (amp == std::string_view::npos) return true;
    query.remove_prefix(amp + 1);
  }
}

// `value` as a Content-Length: digits only; more than 18 of them read as
// INT64_MAX. False when it is not a length (empty, a sign, anything else).
bool ParseLength(std::string_view value, int64_t* length) {
  if (value.empty()) return false;
  int64_t n = 0;
  for (size_t i = 0; i < value.size(); ++i) {
    const char c = value[i];
    if (c < '0' || c > '9') return false;
    if (i == 18) n = std::numeric_limits<int64_t>::max();
    if (i < 18) n = n * 10 + (c - '0');
  }
  *length = n;
  return true;
}

// The request line and the fields of a complete head (`lines` without its
// blank line).
HttpHeadParse ParseLines(std::string_view lines, const HttpHeadLimits& limits) {
  HttpHeadParse p;
  HttpRequestHead& head = p.head;
  bool first = true;
  bool has_length = false;
  bool has_transfer_encoding = false;
  bool says_close = false;
  bool says_keep_alive = false;
  std::string_view length_text;
  while (!lines.empty()) {
    const size_t nl = lines.find('\n');
    std::string_view line = lines.substr(0, nl);
    lines.remove_prefix(nl == std::string_view::npos ? lines.size() : nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) return Refuse(400, "malformed request: an empty line");
    for (const char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && u != '\t') || u == 0x7f)
        return Refuse(400, "malformed request: a control character");
    }
    if (first) {
      first = false;
      const size_t sp1 = line.find(' ');
      const size_t sp2 = sp1 == std::string_view::npos
                             ? std::string_view::npos
                             : line.find(' ', sp1 + 1);
      if (sp2 == std::string_view::npos ||
          line.find(' ', sp2 + 1) != std::string_view::npos)
        return Refuse(400, "malformed request line");
      const std::string_view method = line.substr(0, sp1);
      const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
      const std::string_view version = line.substr(sp2 + 1);
      if (!IsToken(method)) return Refuse(400, "malformed request method");
      if (version == "HTTP/1.1") {
        head.minor_version = 1;
      } else if (version == "HTTP/1.0") {
        head.minor_version = 0;
      } else if (version.size() == 8 && version.starts_with("HTTP/") &&
                 version[6] == '.' && version[5] >= '0' && version[5] <= '9' &&
                 version[7] >= '0' && version[7] <= '9') {
        return Refuse(505, "HTTP version not supported (1.0 and 1.1 are)");
      } else {
        return Refuse(400, "malformed HTTP version");
      }
      head.method = std::string(method);
      if (target.find('\t') != std::string_view::npos ||
          !ParseTarget(target, &head))
        return Refuse(400, "malformed request target");
      continue;
    }
    if (line.front() == ' ' || line.front() == '\t')
      return Refuse(400, "malformed header: folded line");
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos || !IsToken(line.substr(0, colon)))
      return Refuse(400, "malformed header field");
    if (static_cast<int>(head.headers.size()) >= limits.max_header_fields)
      return Refuse(431, "too many header fields");
    head.headers.emplace_back(Lower(line.substr(0, colon)),
                              std::string(Trim(line.substr(colon + 1))));
  }

  for (const auto& [name, value] : head.headers) {
    if (name == "content-length") {
      bool ok = true;
      ForEachElement(value, [&](std::string_view element) {
        int64_t n = 0;
        if (!ParseLength(element, &n) ||
            (has_length && element != length_text)) {
          ok = false;
          return;
        }
        has_length = true;
        length_text = element;
        head.content_length = n;
      });
      if (!ok)
        return Refuse(400,
                      "malformed Content-Length: " + value.substr(0, 32) +
                          " (must be one non-negative integer)");
    } else if (name == "transfer-encoding") {
      has_transfer_encoding = true;
    } else if (name == "connection") {
      ForEachElement(value, [&](std::string_view element) {
        const std::string token = Lower(element);
        says_close |= token == "close";
        says_keep_alive |= token == "keep-alive";
      });
    } else if (name == "expect" && head.minor_version == 1) {
      if (Lower(value) != "100-continue")
        return Refuse(417, "unsupported Expect: " + value.substr(0, 32));
      head.expect_continue = true;
    }
  }
  // "close" wins over "keep-alive" (RFC 9112 §9.3).
  head.keep_alive = !says_close && (head.minor_version == 1 || says_keep_alive);
  if (has_transfer_encoding && has_length)
    return Refuse(400, "both Content-Length and Transfer-Encoding");
  if (has_transfer_encoding)
    return Refuse(501,
                  "Transfer-Encoding is not supported: send the body with a "
                  "Content-Length");
  p.outcome = HttpHeadOutcome::kComplete;
  return p;
}

}  // namespace

std::string_view HttpRequestHead::Header(
    std::string_view lower_case_name) const {
  for (const auto& [name, value] : headers)
    if (name == lower_case_name) return value;
  return {};
}

HttpHeadParse ParseHttpHead(std::string_view received,
                            size_t scanned,
                            const HttpHeadLimits& limits) {
  bool only_empty_lines = false;
  const size_t start = SkipEmptyLines(received, &only_empty_lines);
  HttpHeadParse incomplete;
  if (only_empty_lines) {
    if (received.size() > limits.max_head_bytes)
      return Refuse(431, "request head too large");
    return incomplete;
  }
  size_t resume = 0;
  const size_t end = FindHeadEnd(received, std::max(start, scanned), &resume);
  if (end == std::string_view::npos) {
    if (received.size() > limits.max_head_bytes)
      return Refuse(431, "request head too large");
    const size_t line_bytes =
        std::min(received.size() - start, limits.max_request_line_bytes + 1);
    if (line_bytes > limits.max_request_line_bytes &&
        std::memchr(received.data() + start, '\n', line_bytes) == nullptr)
      return Refuse(414, "request URI too long");
    incomplete.scanned = resume;
    return incomplete;
  }
  if (end > limits.max_head_bytes) return Refuse(431, "request head too large");
  std::string_view lines = received.substr(start, end - start);
  // The request line on its own must fit its limit too.
  const size_t first_nl = lines.find('\n');
  if (first_nl > limits.max_request_line_bytes)
    return Refuse(414, "request URI too long");
  // Drop the blank line that ends the head.
  lines.remove_suffix(lines.ends_with("\r\n") ? 2 : 1);
  HttpHeadParse p = ParseLines(lines, limits);
  if (p.outcome == HttpHeadOutcome::kComplete) p.head_bytes = end;
  return p;
}

std::string PercentDecode(std::string_view s, bool plus_as_space) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '%' && i + 2 < s.size() && HexValue(s[i + 1]) >= 0 &&
        HexValue(s[i + 2]) >= 0) {
      out.push_back(
          static_cast<char>(HexValue(s[i + 1]) * 16 + HexValue(s[i + 2])));
      i += 2;
    } else if (c == '+' && plus_as_space) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace gist::harness
