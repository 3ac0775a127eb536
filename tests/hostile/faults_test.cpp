// Faults of the machine beneath the server, on servers of their own: a
// full disk, connections beyond the bound.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <string>

#include "hostile.hpp"

namespace tessera::hostile {
namespace {

// A server of its own whose files may not grow past a small size, as a
// full disk would have it: writes are refused with 503 while reads and the
// API go on, and they work again once there is room, without a restart.
TEST(HostileStore, AFullDiskRefusesWritesServesReadsAndRecovers) {
    const auto folder = test_folder();
    rlimit before{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &before), 0);
    // The database, its schema and a few commits fit; a few dozen more
    // commits of the write-ahead log do not.
    rlimit small = before;
    small.rlim_cur = 160 << 10;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    TestServer server(folder,
                      {"--admin-token", admin_token, "--data", (folder / "state").string()});
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &before), 0);  // the server keeps the small one
    auto admin = server.client(admin_token);
    HttpResponse refused;
    int made = 0;
    for (int i = 0; i < 400 && refused.status != 503; ++i) {
        const auto response = admin->send("POST", "/v1/applications",
                                          json{{"name", "app" + std::to_string(i)}}.dump());
        if (response.status == 201) {
            ++made;
        } else {
            refused = response;
        }
    }
    ASSERT_EQ(refused.status, 503) << refused.body << "\n" << server.log();
    EXPECT_EQ(header(refused, "Retry-After"), "1");
    EXPECT_THAT(message_of(refused), HasSubstr("the state store cannot be written"));
    // Reads and the API go on; a session, which could not be kept, is not opened.
    EXPECT_EQ(server.client("")->send("GET", "/healthz").status, 200);
    const auto listed = admin->send("GET", "/v1/applications");
    ASSERT_EQ(listed.status, 200);
    EXPECT_EQ(json::parse(listed.body)["applications"].size(), std::size_t(made))
        << "the refused application is nowhere";
    const auto session =
        admin->send("POST", "/v1/sessions", R"({"config":"1-window","scene":"sphere"})");
    EXPECT_EQ(session.status, 503) << session.body;

    // Room again: the next write lands, with no restart.
    rlimit room = small;
    room.rlim_cur = before.rlim_cur;
    ASSERT_EQ(prlimit(server.pid(), RLIMIT_FSIZE, &room, nullptr), 0);
    const auto again = admin->send("POST", "/v1/applications", R"({"name":"after"})");
    EXPECT_EQ(again.status, 201) << again.body;
    EXPECT_FALSE(server.stop().value_or(-1) & 0x7f) << "the server stops on its own, not killed";
    // And it was kept: the store has every application made.
    TestServer restarted(test_folder_again(folder),
                         {"--admin-token", admin_token, "--data", (folder / "state").string()});
    const auto kept = restarted.client(admin_token)->send("GET", "/v1/applications");
    EXPECT_EQ(json::parse(kept.body)["applications"].size(), std::size_t(made + 1)) << kept.body;
}

// A server of its own, as the bound is small.
TEST(HostileConnections, ConnectionsBeyondTheBoundAre503AndTheServerRecovers) {
    const auto folder = test_folder();
    TestServer server(folder, {"--admin-token", admin_token, "--max-connections", "4"});
    std::vector<std::unique_ptr<HttpClient>> held;
    for (int i = 0; i < 4; ++i) {
        held.push_back(server.client(""));
        ASSERT_EQ(held.back()->send("GET", "/healthz").status, 200);
    }
    auto fifth = server.client("");
    fifth->send_raw("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
    const std::string answer = fifth->receive_until_closed();
    EXPECT_THAT(answer, HasSubstr("HTTP/1.1 503"));
    EXPECT_THAT(answer, HasSubstr("Retry-After: 1"));
    held.pop_back();
    // The closed connection's slot comes back once the server sees it close.
    EXPECT_TRUE(wait_until(
        [&] {
            try {
                return server.client("")->send("GET", "/healthz").status == 200;
            } catch (const std::exception&) {
                return false;
            }
        },
        milliseconds(10000)));
}

}  // namespace
}  // namespace tessera::hostile
