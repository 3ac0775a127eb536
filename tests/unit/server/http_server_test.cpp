#include "tessera/server/http_server.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "tessera/server/http_client.hpp"

namespace tessera::server {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::StartsWith;

HttpResponse echo(const HttpRequest& request, const RequestContext& context) {
    return {200,
            "text/plain",
            {{"Peer-Seen", context.peer.empty() ? "no" : "yes"}},
            request.method + " " + request.target + " " + request.body};
}

TEST(HttpServer, ListensOnAFreePortAndNamesIt) {
    ApiCounters counters;
    HttpServer server({}, echo, counters);
    EXPECT_NE(server.port(), 0);
    EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()));
}

TEST(HttpServer, PortTakenIsAnErrorNamingTheAddress) {
    ApiCounters counters;
    HttpServer first({}, echo, counters);
    HttpServerOptions options;
    options.port = first.port();
    try {
        HttpServer second(options, echo, counters);
        FAIL() << "bound a taken port";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(
            e.what(),
            StartsWith("http: cannot listen on 127.0.0.1:" + std::to_string(first.port()) + ": "));
    }
}

TEST(HttpServer, KeepsTheConnectionAliveAcrossRequests) {
    ApiCounters counters;
    HttpServer server({}, echo, counters);
    HttpClient client("127.0.0.1", server.port());
    const auto first = client.send("POST", "/a?x=1", "one");
    EXPECT_EQ(first.status, 200);
    EXPECT_EQ(first.body, "POST /a?x=1 one");
    EXPECT_EQ(header(first, "peer-seen"), "yes");
    const auto second = client.send("DELETE", "/b");
    EXPECT_EQ(second.body, "DELETE /b ");
    EXPECT_EQ(counters.by_status(), (std::map<int, std::uint64_t>{{200, 2}}));
}

TEST(HttpServer, ServesManyConnectionsAtOnce) {
    // Every handler waits until all clients' requests are in: with fewer
    // running at once than clients, none would answer before the bound.
    constexpr int clients = 8;
    std::mutex mutex;
    std::condition_variable all_in;
    int arrived = 0;
    ApiCounters counters;
    HttpServer server(
        {},
        [&](const HttpRequest&, const RequestContext&) {
            std::unique_lock lock(mutex);
            ++arrived;
            all_in.notify_all();
            const bool together =
                all_in.wait_for(lock, std::chrono::seconds(20), [&] { return arrived == clients; });
            return HttpResponse{200, "text/plain", {}, together ? "together" : "alone"};
        },
        counters);
    std::vector<std::string> bodies(clients);
    std::vector<std::thread> threads;
    for (int i = 0; i < clients; ++i) {
        threads.emplace_back([&, i] {
            HttpClient client("127.0.0.1", server.port());
            bodies[std::size_t(i)] = client.send("GET", "/wait").body;
        });
    }
    for (auto& t : threads) t.join();
    for (const auto& body : bodies) EXPECT_EQ(body, "together");
}

TEST(HttpServer, BodyOverTheLimitIsRefusedAndTheConnectionClosed) {
    HttpServerOptions options;
    options.body_limit = 16;
    ApiCounters counters;
    HttpServer server(options, echo, counters);
    HttpClient client("127.0.0.1", server.port());
    const auto response = client.send("POST", "/big", std::string(100, 'x'));
    EXPECT_EQ(response.status, 413);
    EXPECT_EQ(response.body,
              R"({"code":"invalid_argument","message":"body: over the limit of 16 bytes"})");
    EXPECT_EQ(header(response, "connection"), "close");
}

TEST(HttpServer, BytesThatAreNoHttpAreAnsweredAndTheConnectionClosed) {
    ApiCounters counters;
    HttpServer server({}, echo, counters);
    HttpClient client("127.0.0.1", server.port());
    client.send_raw("HELLO THERE\r\n\r\n");
    const std::string answer = client.receive_until_closed();
    EXPECT_THAT(answer, StartsWith("HTTP/1.1 400 Bad Request\r\n"));
    EXPECT_THAT(answer,
                HasSubstr(R"({"code":"invalid_argument","message":"request: not HTTP/1.1: )"));
    // Still serving others.
    HttpClient other("127.0.0.1", server.port());
    EXPECT_EQ(other.send("GET", "/").status, 200);
}

TEST(HttpServer, HandlerThatThrowsIsAnInternalError) {
    ApiCounters counters;
    HttpServer server(
        {},
        [](const HttpRequest&, const RequestContext&) -> HttpResponse {
            throw std::runtime_error("out of paper");
        },
        counters);
    HttpClient client("127.0.0.1", server.port());
    const auto response = client.send("GET", "/");
    EXPECT_EQ(response.status, 500);
    EXPECT_EQ(response.body, R"({"code":"internal","message":"out of paper"})");
    EXPECT_EQ(counters.by_status(), (std::map<int, std::uint64_t>{{500, 1}}));
}

TEST(HttpServer, IdleConnectionIsClosedAfterTheReadTimeout) {
    HttpServerOptions options;
    options.read_timeout = milliseconds(200);
    ApiCounters counters;
    HttpServer server(options, echo, counters);
    HttpClient client("127.0.0.1", server.port(), milliseconds(20000));
    EXPECT_EQ(client.send("GET", "/").status, 200);
    // Closed by the server without a word, well within the client's bound.
    EXPECT_EQ(client.receive_until_closed(), "");
}

TEST(HttpServer, ListenTextIsAHostAndAPort) {
    EXPECT_EQ(parse_listen("127.0.0.1:8080"),
              (std::pair<std::string, unsigned short>{"127.0.0.1", 8080}));
    EXPECT_EQ(parse_listen("0.0.0.0:0"), (std::pair<std::string, unsigned short>{"0.0.0.0", 0}));
    EXPECT_EQ(parse_listen("[::1]:80"), (std::pair<std::string, unsigned short>{"::1", 80}));
    for (const char* bad : {"8080", ":8080", "host:", "host:http", "host:65536", "host:-1"}) {
        EXPECT_THROW(parse_listen(bad), std::invalid_argument) << bad;
    }
    try {
        parse_listen("host:99999");
    } catch (const std::invalid_argument& e) {
        EXPECT_STREQ(e.what(), "--listen \"host:99999\": port \"99999\", expected 0 to 65535");
    }
}

}  // namespace
}  // namespace tessera::server
