// Frames streamed to viewers, end to end: a real server (synthetic local
// agent) and Boost.Beast clients. The WebSocket sends a full-size still
// frame at once, interactive half-size frames while the camera moves and a
// still again once it rests; bad messages are answered and the stream goes
// on; a viewer that reads nothing holds up no other; MJPEG parts carry
// their frame numbers; many viewers of one format share one feed. Acks
// pace a viewer (the next frame once the last is acknowledged, or after
// the ack timeout) and a continuous session (no faster than its viewer
// acknowledges, back to back again once nobody watches); many viewers of
// one session all get frames while the server's memory stays bounded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "process.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"
#include "ws_viewer.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using json = nlohmann::json;
using std::chrono::milliseconds;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using tessera::server::HttpClient;

const std::string token = "stream-test-admin";
constexpr milliseconds startup{60000};

using Frame = WsFrame;
using Viewer = WsViewer;

class Streams : public ::testing::Test {
protected:
    void SetUp() override {
        server_ = std::make_unique<TestServer>(
            folder_, std::vector<std::string>{"--local-workers", "2", "--local-backend",
                                              "synthetic", "--admin-token", token});
        port_ = server_->port();
        client_ = server_->client(token);
        ASSERT_TRUE(server_->wait_for_nodes(*client_, 2, startup)) << server_->log();
    }

    std::string open(const std::string& body) {
        const auto created = client_->send("POST", "/v1/sessions", body);
        EXPECT_EQ(created.status, 201) << created.body;
        return json::parse(created.body).value("id", "");
    }

    std::uint64_t frames_done(const std::string& id) {
        const auto got = client_->send("GET", "/v1/sessions/" + id);
        EXPECT_EQ(got.status, 200) << got.body;
        // A uint64 in protobuf's JSON: a string, left out while 0.
        return std::stoull(json::parse(got.body).value("frames_done", "0"));
    }

    std::string metrics() { return client_->send("GET", "/metrics").body; }

    std::size_t server_rss_bytes() const { return rss_bytes(server_->pid()); }

    fs::path folder_ = test_folder();
    std::unique_ptr<TestServer> server_;
    std::unique_ptr<HttpClient> client_;
    unsigned short port_ = 0;
};

TEST_F(Streams, WebSocketSendsStillsAtRestAndHalfSizeFramesWhileTheCameraMoves) {
    const std::string id = open(R"({"config":"2D-2","scene":"sphere","width":320,"height":240})");
    Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
    const Frame first = viewer.next();
    ASSERT_FALSE(first.text) << first.header;
    EXPECT_EQ(first.header["still"], true);
    EXPECT_EQ(first.header["width"], 320);
    EXPECT_EQ(first.header["height"], 240);
    EXPECT_EQ(first.header["format"], "jpeg");
    EXPECT_EQ(first.image.substr(0, 2), "\xff\xd8");

    // A drag: camera events closer together than the rest time, for a
    // second, so that the camera moves long enough for interactive frames
    // to be rendered and sent however loaded the machine.
    for (int i = 0; i < 20; ++i) {
        viewer.send(R"({"camera":{"azimuth":2}})");
        std::this_thread::sleep_for(milliseconds(50));
    }
    const Frame moving = viewer.next_where([](const json& h) { return h["still"] == false; });
    EXPECT_EQ(moving.header["width"], 160);
    EXPECT_EQ(moving.header["height"], 120);
    EXPECT_GE(moving.header["frame"].get<int>(), 1);
    // At rest again: the newest frame full size.
    const Frame rested = viewer.next_where([](const json& h) { return h["still"] == true; });
    EXPECT_EQ(rested.header["width"], 320);
    EXPECT_GE(rested.header["frame"].get<int>(), moving.header["frame"].get<int>());

    // A still as PNG when asked.
    viewer.send(R"({"quality":{"still":"png"}})");
    const Frame png = viewer.next_where([](const json& h) { return h["format"] == "png"; });
    EXPECT_EQ(png.image.substr(1, 3), "PNG");
}

TEST_F(Streams, BadMessagesAreAnsweredAndTheStreamGoesOn) {
    const std::string id = open(R"({"config":"1-window","scene":"sphere","width":96,"height":64})");
    Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
    (void)viewer.next();
    for (const char* bad :
         {"not json", "[1,2]", R"({"zoom":2})", R"({"camera":{"zoom":0}})",
          R"({"quality":{"still":"gif"}})", R"({"ack":"1"})", R"({"ack":123456789})"}) {
        viewer.send(bad);
        Frame answer = viewer.next();
        while (!answer.text) answer = viewer.next();
        EXPECT_TRUE(answer.header.contains("error")) << bad << ": " << answer.header;
    }
    viewer.send(R"({"camera":{"elevation":10}})");
    const Frame moved = viewer.next_where([](const json& h) { return h["frame"] >= 1; });
    EXPECT_GE(moved.header["frame"].get<int>(), 1);
}

TEST_F(Streams, StreamsAreRefusedWithoutAKeyForAnotherApplicationOrWithoutAnUpgrade) {
    const std::string id = open(R"({"config":"1-window","scene":"sphere","width":96,"height":64})");
    HttpClient plain("127.0.0.1", port_);
    EXPECT_EQ(plain.send("GET", "/v1/sessions/" + id + "/ws").status, 401);
    EXPECT_EQ(plain.send("GET", "/v1/sessions/" + id + "/ws?access_token=" + token).status, 400);
    EXPECT_EQ(plain.send("GET", "/v1/sessions/s99/stream.mjpeg?access_token=" + token).status, 404);
    const auto app = client_->send("POST", "/v1/applications", R"({"name":"other"})");
    const std::string key = json::parse(app.body)["api_key"];
    EXPECT_EQ(plain.send("GET", "/v1/sessions/" + id + "/stream.mjpeg?access_token=" + key).status,
              404);
}

TEST_F(Streams, AViewerThatReadsNothingHoldsUpNoOther) {
    const std::string id = open(
        R"({"config":"1-window","scene":"sphere","width":640,"height":480,"continuous":true})");
    const std::string target = "/v1/sessions/" + id + "/ws?access_token=" + token;
    Viewer stalled(port_, target);
    Viewer reader(port_, target);
    const auto first = reader.next().header["frame"].get<std::uint64_t>();
    std::uint64_t last = first;
    for (int i = 0; i < 40; ++i) last = reader.next().header["frame"].get<std::uint64_t>();
    // The reader saw 40 newer frames while the other read none.
    EXPECT_GE(last, first + 40);
    // Both viewers of the one format share one feed.
    EXPECT_THAT(metrics(), ::testing::HasSubstr("tessera_frame_feeds 1\n"));
}

TEST_F(Streams, AViewerGetsTheNextFrameOnceItAckedTheLastOrAfterTheAckTimeout) {
    const std::string id =
        open(R"({"config":"1-window","scene":"sphere","width":96,"height":64,"continuous":true})");
    Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
    const Frame first = viewer.next(false);
    const auto got_first = Clock::now();
    const Frame unacked = viewer.next(false);
    // The server holds the next frame for a second (the ack timeout) from
    // sending the first; this client read the first a little after that,
    // by at most the scheduling delay of a loaded machine, for which half
    // of the second is left.
    EXPECT_GE(Clock::now() - got_first, milliseconds(500));
    EXPECT_GT(unacked.header["frame"], first.header["frame"]);
    // Acknowledged, ten frames come much faster than the timeout's ten
    // seconds would bring them.
    viewer.ack(unacked);
    const auto acking = Clock::now();
    std::uint64_t last = unacked.header["frame"];
    for (int i = 0; i < 10; ++i) {
        const Frame frame = viewer.next();
        EXPECT_GT(frame.header["frame"].get<std::uint64_t>(), last);
        last = frame.header["frame"];
    }
    EXPECT_LT(Clock::now() - acking, milliseconds(5000));
    // A late ack, of a frame older than the one in flight, is no error.
    viewer.send(json{{"ack", first.header["frame"]}}.dump());
    EXPECT_FALSE(viewer.next().text);
}

TEST_F(Streams, AContinuousSessionRendersNoFasterThanItsViewerAcksAndBackToBackUnwatched) {
    const std::string id =
        open(R"({"config":"2D-2","scene":"sphere","width":320,"height":240,"continuous":true})");
    ASSERT_TRUE(wait_until([&] { return frames_done(id) >= 5; }, startup));
    const auto rate = [&](milliseconds window) {
        const auto from = frames_done(id);
        std::this_thread::sleep_for(window);
        return double(frames_done(id) - from) / (double(window.count()) / 1000);
    };
    const double unwatched = rate(milliseconds(1000));

    // A viewer that draws each frame for 200 ms before it acknowledges it.
    constexpr milliseconds drawing{200};
    std::uint64_t rendered = 0;
    int received = 0;
    {
        Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
        const auto slow_frame = [&] {
            const Frame frame = viewer.next(false);
            std::this_thread::sleep_for(drawing);
            viewer.ack(frame);
        };
        // Until the frames rendered before it came are drawn.
        for (int i = 0; i < 3; ++i) slow_frame();
        const auto from = frames_done(id);
        const auto start = Clock::now();
        while (Clock::now() - start < milliseconds(3000)) {
            slow_frame();
            ++received;
        }
        rendered = frames_done(id) - from;
    }
    RecordProperty("frames_drawn", received);
    RecordProperty("frames_rendered", int(rendered));
    // One frame rendered per frame drawn, give or take those on the way at
    // the window's two ends: at each, up to two past the one drawn.
    EXPECT_LE(rendered, std::uint64_t(received) + 4) << received << " frames drawn";
    EXPECT_GE(received, 3) << "a frame per 200 ms at most; far fewer is a stalled stream";

    // Nobody watches any more: back to back again.
    ASSERT_TRUE(
        wait_until([&] { return metrics().find("tessera_frame_feeds 0\n") != std::string::npos; },
                   milliseconds(10000)));
    const double after = rate(milliseconds(1000));
    const double paced = double(received) / 3;
    RecordProperty("unwatched_fps", std::to_string(unwatched));
    RecordProperty("after_leaving_fps", std::to_string(after));
    // Back to back a session renders many times the viewer's 5 frames a
    // second; twice is a margin for a loaded machine.
    EXPECT_GT(unwatched, 2 * paced) << unwatched << " frames/s unwatched";
    EXPECT_GT(after, 2 * paced) << after << " frames/s after the viewer left";
}

TEST_F(Streams, ViewersOutOfStepPaceTheSessionToTheFastestOfThemNotToTheirSum) {
    const std::string id =
        open(R"({"config":"2D-2","scene":"sphere","width":320,"height":240,"continuous":true})");
    ASSERT_TRUE(wait_until([&] { return frames_done(id) >= 5; }, startup));
    // Ten viewers that each draw a frame for 200 ms, started 20 ms apart
    // so that their acks come at ten different moments of each 200 ms.
    constexpr int viewers = 10;
    constexpr milliseconds drawing{200};
    std::atomic<bool> stop{false};
    std::vector<int> frames(viewers, 0);
    std::vector<std::string> errors(viewers);
    std::vector<std::thread> threads;
    for (int i = 0; i < viewers; ++i) {
        threads.emplace_back([&, i] {
            try {
                Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
                while (!stop) {
                    const Frame frame = viewer.next(false);
                    if (frame.text) continue;
                    std::this_thread::sleep_for(drawing);
                    viewer.ack(frame);
                    ++frames[i];
                }
            } catch (const std::exception& e) {
                errors[i] = e.what();
            }
        });
        std::this_thread::sleep_for(drawing / viewers);
    }
    // Until the frames rendered before they came are drawn.
    std::this_thread::sleep_for(3 * drawing);
    const auto from = frames_done(id);
    constexpr milliseconds window{3000};
    std::this_thread::sleep_for(window);
    const auto rendered = frames_done(id) - from;
    stop = true;
    // Each read of a viewer is bounded (30 s); frames keep coming.
    for (auto& thread : threads) thread.join();
    for (int i = 0; i < viewers; ++i)
        EXPECT_GT(frames[i], 0) << "viewer " << i << ": " << errors[i];
    RecordProperty("frames_rendered", int(rendered));
    // At the pace of one viewer: 15 frames in the window. Twice that is a
    // margin for the ends of the window and a loaded machine's jitter; a
    // frame for each viewer's ack would be ten times as many.
    EXPECT_LE(rendered, 2 * std::uint64_t(window / drawing)) << rendered << " frames rendered";
}

TEST_F(Streams, TwentyViewersOfOneSessionAllGetFramesInBoundedMemory) {
    const std::string id =
        open(R"({"config":"2D-2","scene":"sphere","width":640,"height":480,"continuous":true})");
    ASSERT_TRUE(wait_until([&] { return frames_done(id) >= 5; }, startup));
    const std::size_t before = server_rss_bytes();

    constexpr int viewers = 20;
    constexpr int wanted = 20;
    std::vector<int> frames(viewers, 0);
    std::vector<std::string> errors(viewers);
    std::atomic<int> done{0};
    std::vector<std::thread> threads;
    for (int i = 0; i < viewers; ++i) {
        threads.emplace_back([&, i] {
            try {
                Viewer viewer(port_, "/v1/sessions/" + id + "/ws?access_token=" + token);
                while (frames[i] < wanted) {
                    if (!viewer.next().text) ++frames[i];
                }
            } catch (const std::exception& e) {
                errors[i] = e.what();
            }
            ++done;
        });
    }
    // Sampled while the viewers watch; each read of a viewer is bounded
    // (30 s), so the threads end.
    std::size_t peak = before;
    while (done < viewers) {
        peak = std::max(peak, server_rss_bytes());
        std::this_thread::sleep_for(milliseconds(100));
    }
    for (auto& thread : threads) thread.join();
    for (int i = 0; i < viewers; ++i) {
        EXPECT_EQ(frames[i], wanted) << "viewer " << i << ": " << errors[i];
    }
    RecordProperty("rss_before_kib", int(before >> 10));
    RecordProperty("rss_peak_kib", int(peak >> 10));
    // Each viewer holds at most two frames (one in flight, one waiting) of
    // some 100 KB and its connection's buffers (a 64 KiB read limit): some
    // 10 MiB for twenty. A queue of frames would grow by megabytes a
    // second per viewer; 64 MiB leaves room for the allocator's arenas of
    // the handler threads.
    EXPECT_LT(peak - before, std::size_t(64) << 20)
        << "RSS " << (before >> 20) << " MiB before, " << (peak >> 20) << " MiB at its peak";
}

TEST_F(Streams, MjpegPartsCarryTheirFrameNumbers) {
    const std::string id =
        open(R"({"config":"1-window","scene":"sphere","width":96,"height":64,"continuous":true})");
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.expires_after(std::chrono::seconds(30));
    stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port_));
    const std::string request = "GET /v1/sessions/" + id +
                                "/stream.mjpeg?quality=70 HTTP/1.1\r\nHost: x\r\n"
                                "Authorization: Bearer " +
                                token + "\r\n\r\n";
    asio::write(stream, asio::buffer(request));
    std::string got;
    const std::regex part(
        R"(--tessera-frame\r\nContent-Type: image/jpeg\r\nContent-Length: (\d+)\r\nTessera-Frame: (\d+)\r\n\r\n)");
    std::vector<std::uint64_t> frames;
    char chunk[65536];
    while (frames.size() < 3) {
        const auto n = stream.read_some(asio::buffer(chunk));
        got.append(chunk, n);
        frames.clear();
        for (auto it = std::sregex_iterator(got.begin(), got.end(), part);
             it != std::sregex_iterator(); ++it) {
            frames.push_back(std::stoull((*it)[2].str()));
        }
    }
    EXPECT_THAT(got.substr(0, got.find("\r\n")), ::testing::StartsWith("HTTP/1.1 200"));
    EXPECT_THAT(got, ::testing::HasSubstr(
                         "Content-Type: multipart/x-mixed-replace; boundary=tessera-frame"));
    EXPECT_LT(frames[0], frames[1]);
    EXPECT_LT(frames[1], frames[2]);
}

}  // namespace
}  // namespace tessera::integration
