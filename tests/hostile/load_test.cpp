// Load one tenant puts on the server: quotas, requests that wait, a huge
// frame's encoding, viewers that read slowly. Each is bounded, and the
// API and other tenants' sessions go on meanwhile.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "hostile.hpp"
#include "ws_viewer.hpp"

namespace tessera::hostile {
namespace {

TEST_F(Hostile, QuotasOfAnApplicationAre429NamingTheQuota) {
    auto beta = client(beta_key_);
    std::vector<std::string> opened;
    // Queued sessions count as open ones do: waiting costs the server too.
    const std::string body =
        R"({"config":"1-window","scene":"sphere","width":32,"height":32,"wait":true})";
    for (int i = 0; i < 2; ++i) {
        const auto made = beta->send("POST", "/v1/sessions", body);
        ASSERT_EQ(made.status, 201) << made.body;
        opened.push_back(json::parse(made.body)["id"].get<std::string>());
    }
    const auto third = beta->send("POST", "/v1/sessions", body);
    EXPECT_EQ(third.status, 429) << third.body;
    EXPECT_THAT(message_of(third),
                HasSubstr("quota of sessions (--max-sessions-per-application 2)"));
    // Another application's quota is its own.
    auto alpha = client(alpha_key_);
    const auto other = alpha->send("POST", "/v1/sessions", body);
    EXPECT_EQ(other.status, 201) << other.body;
    for (const auto& id : opened) EXPECT_EQ(beta->send("DELETE", "/v1/sessions/" + id).status, 200);
    EXPECT_EQ(
        alpha->send("DELETE", "/v1/sessions/" + json::parse(other.body)["id"].get<std::string>())
            .status,
        200);
    // Room again once closed.
    const auto again = beta->send("POST", "/v1/sessions", body);
    EXPECT_EQ(again.status, 201) << again.body;
    EXPECT_EQ(
        beta->send("DELETE", "/v1/sessions/" + json::parse(again.body)["id"].get<std::string>())
            .status,
        200);

    const std::string reservation =
        R"({"pipes":1,"start":"2099-01-01T00:00:00Z","end":"2099-01-01T01:00:00Z"})";
    const auto first = beta->send("POST", "/v1/reservations", reservation);
    ASSERT_EQ(first.status, 201) << first.body;
    const auto second = beta->send("POST", "/v1/reservations", reservation);
    EXPECT_EQ(second.status, 429) << second.body;
    EXPECT_THAT(message_of(second),
                HasSubstr("quota of reservations (--max-reservations-per-application 1)"));
    EXPECT_EQ(
        beta->send("DELETE", "/v1/reservations/" + json::parse(first.body)["id"].get<std::string>())
            .status,
        200);
}

TEST_F(Hostile, ManyFrameRequestsOnAQueuedSessionLeaveTheApiAnswering) {
    // Both pipes held by alpha: beta's session waits in the queue, and a
    // frame request on it would wait for its first frame.
    auto alpha = client(alpha_key_);
    std::vector<std::string> holding;
    const std::string one = R"({"config":"1-window","scene":"sphere","width":32,"height":32})";
    for (int i = 0; i < 2; ++i) {
        const auto made = alpha->send("POST", "/v1/sessions", one);
        ASSERT_EQ(made.status, 201) << made.body;
        holding.push_back(json::parse(made.body)["id"]);
    }
    auto beta = client(beta_key_);
    auto queued_body = json::parse(one);
    queued_body["wait"] = true;
    const auto queued = beta->send("POST", "/v1/sessions", queued_body.dump());
    ASSERT_EQ(queued.status, 201) << queued.body;
    const std::string id = json::parse(queued.body)["id"];
    ASSERT_EQ(json::parse(queued.body)["state"], "queued");

    constexpr int requests = 24;
    std::vector<int> statuses(requests, 0);
    std::vector<std::thread> waiting;
    for (int i = 0; i < requests; ++i) {
        waiting.emplace_back([&, i] {
            auto as = client(beta_key_);
            statuses[i] =
                as->send("GET", "/v1/sessions/" + id + "/frame.png?timeout_ms=4000").status;
        });
    }
    // While they wait (or were refused), the rest of the API answers at
    // once: a loopback round trip takes a millisecond; 2 s leaves room for
    // a loaded 2-core machine and is far below the 4 s the waiters hold.
    std::this_thread::sleep_for(milliseconds(300));
    auto nobody = client("");
    for (int i = 0; i < 5; ++i) {
        const auto start = std::chrono::steady_clock::now();
        EXPECT_EQ(nobody->send("GET", "/healthz").status, 200);
        EXPECT_EQ(alpha->send("GET", "/v1/nodes").status, 200);
        EXPECT_LT(std::chrono::steady_clock::now() - start, milliseconds(2000));
    }
    for (auto& t : waiting) t.join();
    // At most the bound waited (504: no frame in time); the rest were
    // refused at once, told to come back.
    const auto refused = std::count(statuses.begin(), statuses.end(), 503);
    const auto timed_out = std::count(statuses.begin(), statuses.end(), 504);
    EXPECT_EQ(refused + timed_out, requests);
    EXPECT_GE(refused, requests - 8);
    for (const auto& held : holding)
        EXPECT_EQ(alpha->send("DELETE", "/v1/sessions/" + held).status, 200);
    EXPECT_EQ(beta->send("DELETE", "/v1/sessions/" + id).status, 200);
}

TEST_F(Hostile, ALargeFrameBeingEncodedStallsNeitherTheApiNorAnotherSession) {
    // Alpha's 8192^2 frame, the largest a client may pull, takes seconds to make a PNG of; beta's
    // small continuous session renders on the other agent meanwhile.
    auto alpha = client(alpha_key_);
    const auto large =
        alpha->send("POST", "/v1/sessions",
                    R"({"config":"1-window","scene":"sphere","width":8192,"height":8192})");
    ASSERT_EQ(large.status, 201) << large.body;
    const std::string big = json::parse(large.body)["id"];
    auto beta = client(beta_key_);
    const auto small = beta->send(
        "POST", "/v1/sessions",
        R"({"config":"1-window","scene":"sphere","width":64,"height":48,"continuous":true})");
    ASSERT_EQ(small.status, 201) << small.body;
    const std::string id = json::parse(small.body)["id"];
    const auto frames_done = [&] {
        const auto got = json::parse(beta->send("GET", "/v1/sessions/" + id).body);
        return std::stoull(got.value("frames_done", "0"));
    };
    ASSERT_TRUE(wait_until([&] { return frames_done() > 5; }, startup));

    using Clock = std::chrono::steady_clock;
    const auto seconds_since = [](Clock::time_point t) {
        return std::chrono::duration<double>(Clock::now() - t).count();
    };
    // Beta's rate before the pull, to set beside its rate during it.
    const auto rate_start = Clock::now();
    const auto rate_from = frames_done();
    std::this_thread::sleep_for(milliseconds(1000));
    const double rate_before = double(frames_done() - rate_from) / seconds_since(rate_start);

    int status = 0;
    std::size_t bytes = 0;
    std::atomic<bool> pulled{false};
    const auto pull_start = Clock::now();
    double pull_seconds = 0;
    std::thread pull([&] {
        auto as = client(alpha_key_);
        const auto png = as->send("GET", "/v1/sessions/" + big + "/frame.png");
        status = png.status;
        bytes = png.body.size();
        pull_seconds = seconds_since(pull_start);
        pulled = true;
    });
    // While the PNG is made: the API answers at once (a loopback round
    // trip; 1 s leaves room for a loaded machine and is far below the
    // seconds the encoding takes) and beta's frames go on.
    auto nobody = client("");
    const auto before = frames_done();
    std::vector<double> healthz_ms;
    while (!pulled || healthz_ms.size() < 10) {
        const auto start = Clock::now();
        EXPECT_EQ(nobody->send("GET", "/healthz").status, 200);
        healthz_ms.push_back(1000 * seconds_since(start));
        EXPECT_LT(healthz_ms.back(), 1000.0);
        std::this_thread::sleep_for(milliseconds(100));
    }
    const double rate_during = double(frames_done() - before) / seconds_since(pull_start);
    EXPECT_GT(frames_done(), before);
    pull.join();
    std::sort(healthz_ms.begin(), healthz_ms.end());
    std::cout << "a PNG of 8192x8192 (" << (bytes >> 20) << " MiB) in " << pull_seconds
              << " s; /healthz meanwhile: " << healthz_ms.size() << " calls, median "
              << healthz_ms[healthz_ms.size() / 2] << " ms, max " << healthz_ms.back()
              << " ms; the other session " << rate_before << " frames/s before, " << rate_during
              << " frames/s during\n";
    EXPECT_EQ(status, 200);
    EXPECT_GT(bytes, 1000u);
    const auto info = json::parse(beta->send("GET", "/v1/sessions/" + id).body);
    EXPECT_EQ(info["state"], "running") << info.dump();
    EXPECT_EQ(alpha->send("DELETE", "/v1/sessions/" + big).status, 200);
    EXPECT_EQ(beta->send("DELETE", "/v1/sessions/" + id).status, 200);
}

// Viewers that stop reading (their kernel buffers a few KiB): the server
// holds at most the frame being written to each and the newest one
// waiting, never a queue of frames, while a viewer that reads gets its
// frames on.
TEST_F(Hostile, ViewersThatStopReadingCostBoundedMemory) {
    auto alpha = client(alpha_key_);
    const auto made = alpha->send(
        "POST", "/v1/sessions",
        R"({"config":"1-window","scene":"sphere","width":2048,"height":2048,"continuous":true})");
    ASSERT_EQ(made.status, 201) << made.body;
    const std::string id = json::parse(made.body)["id"];
    const std::string target = "/v1/sessions/" + id + "/ws?access_token=" + alpha_key_;
    integration::WsViewer reader(server_->port(), target);
    std::size_t largest = 0;
    for (int i = 0; i < 10; ++i) largest = std::max(largest, reader.next().image.size());
    const std::size_t before = integration::rss_bytes(server_->pid());

    constexpr int stalled_count = 8;
    std::vector<std::unique_ptr<integration::WsViewer>> stalled;
    for (int i = 0; i < stalled_count; ++i) {
        // A still format each, so that no two hold the same frames: each
        // is a feed of its own, its frames files of their own.
        stalled.push_back(std::make_unique<integration::WsViewer>(
            server_->port(), target + "&still=jpeg:" + std::to_string(90 + i), 4096));
    }
    // Unacknowledged, each is sent a frame a second (the ack timeout):
    // were frames queued, each would hold one more every second.
    std::size_t early = before;  // the peak of the first half
    std::size_t peak = before;
    int read = 0;
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < milliseconds(15000)) {
        largest = std::max(largest, reader.next().image.size());
        ++read;
        const std::size_t now = integration::rss_bytes(server_->pid());
        peak = std::max(peak, now);
        if (std::chrono::steady_clock::now() - start < milliseconds(7500)) early = peak;
    }
    stalled.clear();
    EXPECT_GE(read, 15) << "the reading viewer was held up";
    std::cout << "viewers that stopped reading: " << stalled_count << ", frames of up to "
              << (largest >> 10) << " KiB; server RSS " << (before >> 20) << " MiB before, "
              << (early >> 20) << " MiB at the peak of the first 7.5 s, " << (peak >> 20)
              << " MiB at the peak of 15 s\n";
    RecordProperty("rss_before_kib", int(before >> 10));
    RecordProperty("rss_peak_kib", int(peak >> 10));
    // Held by then, the most it holds: in 7.5 s every viewer was offered
    // frames enough to hold all it may. A queue would grow by a frame a
    // viewer every second, 240 MiB more here by the end; two frames a
    // viewer of slack for the allocator's arenas, which grow late.
    EXPECT_LT(peak - early, stalled_count * 2 * largest)
        << "RSS " << (early >> 20) << " MiB after 7.5 s, " << (peak >> 20) << " MiB after 15 s";
    // Per viewer at most five frames: its feed's latest file in the broker
    // and in the feed, the feed's message of it, the message being written
    // to the viewer and the one waiting for it; and, above that, the
    // encoders' decoded images and the allocator's arenas (64 MiB).
    const std::size_t bound = stalled_count * 5 * largest + (std::size_t(64) << 20);
    EXPECT_LT(peak - before, bound) << "RSS " << (before >> 20) << " MiB before, " << (peak >> 20)
                                    << " MiB at its peak; frames of " << (largest >> 10) << " KiB";
    EXPECT_EQ(alpha->send("DELETE", "/v1/sessions/" + id).status, 200);
}

}  // namespace
}  // namespace tessera::hostile
