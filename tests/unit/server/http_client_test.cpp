#include "tessera/server/http_client.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>

#include "tessera/server/http_server.hpp"

namespace tessera::server {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::StartsWith;

TEST(HttpClient, ResponseCarriesStatusTypeHeadersAndBody) {
    ApiCounters counters;
    HttpServer server(
        {},
        [](const HttpRequest& request, const RequestContext&) {
            return HttpResponse{201, "image/png", {{"Tessera-Frame", "7"}}, request.body + "!"};
        },
        counters);
    HttpClient client("127.0.0.1", server.port());
    const auto response = client.send("PUT", "/x", "body");
    EXPECT_EQ(response.status, 201);
    EXPECT_EQ(response.content_type, "image/png");
    EXPECT_EQ(response.body, "body!");
    EXPECT_EQ(header(response, "tessera-frame"), "7");
    EXPECT_EQ(header(response, "Tessera-Frame"), "7");
    EXPECT_EQ(header(response, "X-None"), std::nullopt);
}

TEST(HttpClient, NoServerIsAnErrorNamingTheAddress) {
    unsigned short port = 0;
    {
        ApiCounters counters;
        HttpServer gone(
            {}, [](const HttpRequest&, const RequestContext&) { return HttpResponse{}; }, counters);
        port = gone.port();
    }
    try {
        HttpClient client("127.0.0.1", port);
        FAIL() << "connected to a closed port";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(),
                    StartsWith("http://127.0.0.1:" + std::to_string(port) + ": connect: "));
    }
}

TEST(HttpClient, ServerThatNeverAnswersTimesOut) {
    // Accepts (the kernel's backlog does) and never reads.
    boost::asio::io_context io;
    boost::asio::ip::tcp::acceptor silent(
        io, boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
    HttpClient client("127.0.0.1", silent.local_endpoint().port(), milliseconds(200));
    try {
        client.send("GET", "/");
        FAIL() << "a response from nobody";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr(": response: nothing within 200 ms"));
    }
}

}  // namespace
}  // namespace tessera::server
