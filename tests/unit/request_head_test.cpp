// Request heads checked by server/http/request_head.h before cpp-httplib reads them.
#include "http/request_head.h"

#include <gtest/gtest.h>

namespace stipple::server::http {
namespace {

TEST(RequestHead, FindsTheEndOfTheHeadOnlyOnceTheBlankLineArrived) {
  EXPECT_EQ(find_head_end("GET / HTTP/1.1\r\nHost: a\r\n"), 0u);
  std::string head = "GET / HTTP/1.1\r\nHost: a\r\n\r\n";
  EXPECT_EQ(find_head_end(head + "GET /next"), head.size());
  EXPECT_EQ(find_head_end("\r\nGET / HTTP/1.1\n\n"), 18u);  // leading empty line, bare LFs
}

TEST(RequestHead, ForwardsAWellFormedHeadWithOneContentLengthAndNoRange) {
  RequestHead h = parse_request_head(
      "POST /v1/jobs HTTP/1.1\r\nHost: a\r\nContent-Length: 12\r\nRange: bytes=0-1\r\n"
      "Stipple-Range: bytes=5-\r\n\r\n");
  ASSERT_EQ(h.status, 0) << h.detail;
  EXPECT_EQ(h.method, "POST");
  EXPECT_EQ(h.framing, BodyFraming::Length);
  EXPECT_EQ(h.content_length, 12u);
  EXPECT_EQ(h.range, "bytes=0-1");
  EXPECT_EQ(h.forwarded, "POST /v1/jobs HTTP/1.1\r\nHost: a\r\nContent-Length: 12\r\n\r\n");
  EXPECT_EQ(parse_request_head("GET / HTTP/1.1\nHost: a\n\n").forwarded,
            "GET / HTTP/1.1\r\nHost: a\r\n\r\n");
}

TEST(RequestHead, TellsChunkedAndEmptyBodies) {
  EXPECT_EQ(parse_request_head("POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n").framing,
            BodyFraming::Chunked);
  EXPECT_EQ(parse_request_head("POST / HTTP/1.1\r\nContent-Length: 0\r\n\r\n").framing,
            BodyFraming::None);
  EXPECT_EQ(parse_request_head("POST / HTTP/1.1\r\n\r\n").framing, BodyFraming::None);
  EXPECT_EQ(parse_request_head("POST / HTTP/1.1\r\nContent-Length: 7, 7\r\n\r\n").content_length,
            7u);
}

TEST(RequestHead, RejectsAmbiguousOrInvalidBodyFraming) {
  for (const char* fields :
       {"Content-Length: -1", "Content-Length: 1e3", "Content-Length: ", "Content-Length: 5, 6",
        "Content-Length: 5\r\nContent-Length: 6", "Content-Length: 99999999999999999999",
        "Transfer-Encoding: gzip", "Transfer-Encoding: chunked\r\nContent-Length: 5",
        "Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked"}) {
    RequestHead h = parse_request_head(std::string("POST / HTTP/1.1\r\n") + fields + "\r\n\r\n");
    EXPECT_EQ(h.status, 400) << fields;
    EXPECT_FALSE(h.detail.empty()) << fields;
  }
}

TEST(RequestHead, RejectsMalformedLines) {
  for (const char* head :
       {"GET /\r\n\r\n", "GET  / HTTP/1.1\r\n\r\n", "GET / HTTP/2.0\r\n\r\n",
        "G(T / HTTP/1.1\r\n\r\n", "GET / HTTP/1.1\r\nNo colon\r\n\r\n",
        "GET / HTTP/1.1\r\nA: b\r\n folded\r\n\r\n", "GET / HTTP/1.1\r\nBad Name: x\r\n\r\n"}) {
    EXPECT_EQ(parse_request_head(head).status, 400) << head;
  }
}

TEST(RequestHead, BoundsHeadSizeFieldCountAndLineLength) {
  HeadLimits lim;
  lim.max_fields = 3;
  std::string head = "GET / HTTP/1.1\r\n";
  for (int i = 0; i < 4; ++i) head += "X-" + std::to_string(i) + ": 1\r\n";
  EXPECT_EQ(parse_request_head(head + "\r\n", lim).status, 431);
  EXPECT_EQ(
      parse_request_head("GET / HTTP/1.1\r\nX: " + std::string(9000, 'a') + "\r\n\r\n").status,
      431);
  EXPECT_EQ(parse_request_head("GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n\r\n").status, 414);
  lim = HeadLimits{};
  lim.max_head_bytes = 64;
  EXPECT_EQ(
      parse_request_head("GET / HTTP/1.1\r\nX: " + std::string(60, 'a') + "\r\n\r\n", lim).status,
      431);
}

}  // namespace
}  // namespace stipple::server::http
