#include "http_request.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace gist::harness {
namespace {

HttpHeadParse Parse(std::string_view bytes, HttpHeadLimits limits = {}) {
  return ParseHttpHead(bytes, 0, limits);
}

// The request is refused with `status`, its message containing `part`.
void ExpectRefused(std::string_view bytes,
                   int status,
                   const std::string& part,
                   HttpHeadLimits limits = {}) {
  const HttpHeadParse p = Parse(bytes, limits);
  ASSERT_EQ(p.outcome, HttpHeadOutcome::kRefused) << bytes;
  EXPECT_EQ(p.status, status) << bytes;
  EXPECT_NE(p.message.find(part), std::string::npos) << p.message;
}

TEST(ParseHttpHead, ParsesRequestLinePathParamsAndFields) {
  const std::string req =
      "GET /api/search?q=basmati+rice&from=1.5%2C2&q=x&flag HTTP/1.1\r\n"
      "Host: 127.0.0.1\r\n"
      "X-Spaced:   value with spaces \t\r\n"
      "\r\n";
  const HttpHeadParse p = Parse(req);
  ASSERT_EQ(p.outcome, HttpHeadOutcome::kComplete) << p.message;
  EXPECT_EQ(p.head_bytes, req.size());
  EXPECT_EQ(p.head.method, "GET");
  EXPECT_EQ(p.head.path, "/api/search");
  using Params = std::vector<std::pair<std::string, std::string>>;
  // In the order sent, repeats kept.
  EXPECT_EQ(
      p.head.params,
      (Params{
          {"q", "basmati rice"}, {"from", "1.5,2"}, {"q", "x"}, {"flag", ""}}));
  EXPECT_EQ(p.head.minor_version, 1);
  EXPECT_EQ(p.head.Header("host"), "127.0.0.1");
  EXPECT_EQ(p.head.Header("x-spaced"), "value with spaces");
  EXPECT_EQ(p.head.Header("absent"), "");
  EXPECT_EQ(p.head.content_length, 0);
  EXPECT_TRUE(p.head.keep_alive);
  EXPECT_FALSE(p.head.expect_continue);
}

TEST(ParseHttpHead, DecodesThePathButKeepsPlus) {
  const HttpHeadParse p = Parse("GET /%2e%2e/a+b%zz HTTP/1.1\r\n\r\n");
  ASSERT_EQ(p.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(p.head.path, "/../a+b%zz");
  const HttpHeadParse absolute =
      Parse("GET http://example.test:8080/api/map?x=1 HTTP/1.1\r\n\r\n");
  ASSERT_EQ(absolute.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(absolute.head.path, "/api/map");
  ASSERT_EQ(absolute.head.params.size(), 1u);
  const HttpHeadParse bare = Parse("GET http://example.test HTTP/1.1\n\n");
  ASSERT_EQ(bare.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(bare.head.path, "/");
}

TEST(ParseHttpHead, TrickledHeadGivesTheSameAnswerByteByByte) {
  const std::string req =
      "\r\nPOST /api/localize HTTP/1.1\r\nContent-Length: 12\r\n"
      "Content-Type: application/json\r\n\r\n{\"frame\": 0}";
  const HttpHeadParse whole = Parse(req);
  ASSERT_EQ(whole.outcome, HttpHeadOutcome::kComplete);
  size_t scanned = 0;
  for (size_t n = 0; n < req.size(); ++n) {
    const HttpHeadParse p =
        ParseHttpHead(std::string_view(req).substr(0, n), scanned, {});
    if (p.outcome == HttpHeadOutcome::kComplete) {
      EXPECT_EQ(p.head_bytes, whole.head_bytes);
      EXPECT_EQ(n, whole.head_bytes);  // complete exactly at the blank line
      EXPECT_EQ(p.head.content_length, 12);
      EXPECT_EQ(p.head.Header("content-type"), "application/json");
      return;
    }
    ASSERT_EQ(p.outcome, HttpHeadOutcome::kIncomplete) << n;
    EXPECT_LE(p.scanned, n);
    scanned = p.scanned;
  }
  FAIL() << "never complete";
}

TEST(ParseHttpHead, PipelinedRequestsAreFramedOneAfterTheOther) {
  const std::string first = "GET /a HTTP/1.1\r\n\r\n";
  const std::string second = "GET /b HTTP/1.1\nConnection: close\n\n";
  const HttpHeadParse p = Parse(first + second);
  ASSERT_EQ(p.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(p.head_bytes, first.size());
  EXPECT_EQ(p.head.path, "/a");
  const HttpHeadParse q =
      Parse(std::string_view(first + second).substr(p.head_bytes));
  ASSERT_EQ(q.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(q.head.path, "/b");
  EXPECT_FALSE(q.head.keep_alive);
}

TEST(ParseHttpHead, ContentLengthMustBeOneNonNegativeInteger) {
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length: -5\r\n\r\n", 400, "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length: +5\r\n\r\n", 400, "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length: 5x\r\n\r\n", 400, "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length:\r\n\r\n", 400, "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length: 5, 6\r\n\r\n", 400, "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 6\r\n\r\n",
      400,
      "Content-Length");
  // The same length repeated is one length (RFC 9112 §6.3).
  const HttpHeadParse same =
      Parse("POST / HTTP/1.1\r\nContent-Length: 5, 5\r\n\r\n");
  ASSERT_EQ(same.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(same.head.content_length, 5);
  // Too many digits for any limit: read as the largest length.
  const HttpHeadParse huge = Parse(
      "POST / HTTP/1.1\r\nContent-Length: 123456789012345678901234\r\n\r\n");
  ASSERT_EQ(huge.outcome, HttpHeadOutcome::kComplete);
  EXPECT_EQ(huge.head.content_length, std::numeric_limits<int64_t>::max());
}

TEST(ParseHttpHead, TransferEncodingIsRefused) {
  ExpectRefused("POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n",
                501,
                "Content-Length");
  ExpectRefused(
      "POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 3\r\n"
      "\r\n",
      400,
      "both");
}

TEST(ParseHttpHead, SizeLimitsAreRefusedBeforeTheHeadEnds) {
  HttpHeadLimits limits;
  limits.max_request_line_bytes = 64;
  limits.max_head_bytes = 256;
  limits.max_header_fields = 3;
  // Without a line end yet: refused as soon as the line is too long.
  ExpectRefused("GET /" + std::string(100, 'x'), 414, "URI", limits);
  EXPECT_EQ(Parse("GET /" + std::string(50, 'x'), limits).outcome,
            HttpHeadOutcome::kIncomplete);
  ExpectRefused("GET /" + std::string(100, 'x') + " HTTP/1.1\r\n\r\n",
                414,
                "URI",
                limits);
  ExpectRefused("GET / HTTP/1.1\r\nX: " + std::string(300, 'x'),
                431,
                "too large",
                limits);
  ExpectRefused("GET / HTTP/1.1\r\nA: 1\r\nB: 2\r\nC: 3\r\nD: 4\r\n\r\n",
                431,
                "too many",
                limits);
}

TEST(ParseHttpHead, MalformedHeadsAreRefused) {
  ExpectRefused("GET /\r\n\r\n", 400, "request line");
  ExpectRefused("GET  / HTTP/1.1\r\n\r\n", 400, "request line");
  ExpectRefused("G(T / HTTP/1.1\r\n\r\n", 400, "method");
  ExpectRefused("GET noslash HTTP/1.1\r\n\r\n", 400, "target");
  ExpectRefused("GET / HTTP/1.1x\r\n\r\n", 400, "version");
  ExpectRefused("GET / HTTP/2.0\r\n\r\n", 505, "version");
  ExpectRefused("GET / HTTP/1.1\r\nX : y\r\n\r\n", 400, "header");
  ExpectRefused("GET / HTTP/1.1\r\nNoColon\r\n\r\n", 400, "header");
  ExpectRefused("GET / HTTP/1.1\r\nX: y\r\n folded\r\n\r\n", 400, "folded");
  constexpr char kNul[] = "GET / HTTP/1.1\r\nX: a\0b\r\n\r\n";
  ExpectRefused(std::string(kNul, sizeof(kNul) - 1), 400, "control");
  ExpectRefused("GET / HTTP/1.1\r\nX: a\rb\r\n\r\n", 400, "control");
  ExpectRefused("GET / HTTP/1.1\r\nExpect: magic\r\n\r\n", 417, "Expect");
  // Bytes above 0x7f in a field value are allowed (obs-text).
  EXPECT_EQ(Parse("GET / HTTP/1.1\r\nX: caf\xc3\xa9\r\n\r\n").outcome,
            HttpHeadOutcome::kComplete);
}

TEST(ParseHttpHead, KeepAliveAndExpectFollowTheVersion) {
  auto head = [](std::string_view bytes) { return Parse(bytes).head; };
  EXPECT_TRUE(head("GET / HTTP/1.1\r\n\r\n").keep_alive);
  EXPECT_FALSE(head("GET / HTTP/1.1\r\nConnection: Close\r\n\r\n").keep_alive);
  EXPECT_FALSE(head("GET / HTTP/1.1\r\nConnection: keep-alive, close\r\n\r\n")
                   .keep_alive);
  EXPECT_FALSE(head("GET / HTTP/1.0\r\n\r\n").keep_alive);
  EXPECT_TRUE(
      head("GET / HTTP/1.0\r\nConnection: Keep-Alive\r\n\r\n").keep_alive);
  EXPECT_TRUE(head("POST / HTTP/1.1\r\nExpect: 100-Continue\r\n"
                   "Content-Length: 3\r\n\r\n")
                  .expect_continue);
  // HTTP/1.0 has no 100 Continue: the field is ignored.
  EXPECT_FALSE(
      head("POST / HTTP/1.0\r\nExpect: 100-continue\r\n\r\n").expect_continue);
}

TEST(PercentDecode, DecodesValidEscapesOnly) {
  EXPECT_EQ(PercentDecode("a%20b%2Fc%", false), "a b/c%");
  EXPECT_EQ(PercentDecode("%4", false), "%4");
  EXPECT_EQ(PercentDecode("a+b", false), "a+b");
  EXPECT_EQ(PercentDecode("a+b", true), "a b");
  EXPECT_EQ(PercentDecode("%ff%FE", false), "\xff\xfe");
}

}  // namespace
}  // namespace gist::harness
