// A session's URL taken apart: host, port and session for the WebSocket,
// and every malformed URL refused with what was expected.
#include "view_url.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;

std::string refusal(const std::string& url) {
    try {
        parse_session_url(url);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "accepted";
}

TEST(SessionUrl, TakesApartHostPortAndSession) {
    const SessionUrl url = parse_session_url("http://127.0.0.1:8080/v1/sessions/s1");
    EXPECT_EQ(url.host, "127.0.0.1");
    EXPECT_EQ(url.port, 8080);
    EXPECT_EQ(url.session, "s1");
    EXPECT_EQ(url.websocket_target(), "/v1/sessions/s1/ws");
    EXPECT_EQ(url.origin(), "http://127.0.0.1:8080");
}

TEST(SessionUrl, AcceptsANameATrailingSlashAndNoPort) {
    const SessionUrl url = parse_session_url("http://render-farm.example/v1/sessions/s_12-b/");
    EXPECT_EQ(url.host, "render-farm.example");
    EXPECT_EQ(url.port, 80);
    EXPECT_EQ(url.session, "s_12-b");
}

TEST(SessionUrl, TakesAnIpv6AddressOutOfItsBrackets) {
    const SessionUrl url = parse_session_url("http://[::1]:9000/v1/sessions/s3");
    EXPECT_EQ(url.host, "::1");
    EXPECT_EQ(url.port, 9000);
    EXPECT_EQ(url.origin(), "http://[::1]:9000");
}

TEST(SessionUrl, RefusesAnotherSchemeSayingWhichForm) {
    EXPECT_EQ(refusal("ws://127.0.0.1:1/v1/sessions/s1"),
              "SESSION_URL: got \"ws://127.0.0.1:1/v1/sessions/s1\": no http:// scheme, expected "
              "http://HOST:PORT/v1/sessions/ID");
    EXPECT_THAT(refusal("https://h:1/v1/sessions/s1"), HasSubstr("plain HTTP only"));
}

TEST(SessionUrl, RefusesAPortOutOfRange) {
    EXPECT_THAT(refusal("http://h:70000/v1/sessions/s1"),
                HasSubstr("port 70000 is outside 1 to 65535"));
    EXPECT_THAT(refusal("http://h:0/v1/sessions/s1"), HasSubstr("port 0 is outside"));
}

TEST(SessionUrl, RefusesUrlsThatNameNoSession) {
    for (const char* url :
         {"http://h:1", "http://h:1/v1/sessions/", "http://h:1/v1/sessions/s1/ws",
          "http://h:1/v1/nodes/n1", "http://h:1/v1/sessions/s 1", "http://:1/v1/sessions/s1"}) {
        EXPECT_THAT(refusal(url), HasSubstr("not a session's URL")) << url;
    }
}

}  // namespace
}  // namespace tessera::cli
