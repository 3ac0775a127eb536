// Sessions render on demand: a real tessera-server with a local agent on the
// synthetic backend. A session whose camera did not change renders no new
// frame and leaves the server and its agent idle; a camera move renders
// exactly one frame; a continuous session, measured the same way, does use
// the CPU, so the measurement is shown to see work when there is some.
//
// The synthetic backend draws on the CPU in the render client itself, so
// every frame costs the measured processes CPU time that the measurement
// must see, while the GL driver's own thread pools (llvmpipe under EGL) stay
// out of the picture: what is measured is the frame loop of the server,
// the agent and its render clients, which is what on-demand rendering is
// about, and the test stays quick on a loaded two-core machine.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "process.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using std::chrono::milliseconds;
using tessera::server::header;
using tessera::server::HttpClient;
using tessera::server::HttpResponse;

const std::string bin = TESSERA_BIN_DIR;
// The admin's bearer token of the server this test starts.
const std::string admin_token = "test-admin-token";

// Starting agents takes seconds on a loaded 2-core machine; 60 s bounds
// waits that normally end within 5.
constexpr milliseconds startup{60000};

// How long an idle session is watched. Heartbeats (every 500 ms) and the
// 100 ms poll timeouts of the control loop, the agent and each render
// client's inbox wake the processes some 40 times a second, tens of
// microseconds each: about 0.1 % of one core. /proc counts CPU time in
// ticks of 10 ms, so each of the two processes' figures may be one tick
// off at each end of the window; over 3 s that is up to 40 ms, 1.3 % of one
// core. Below 2 % of one core over the window is then idle, with room for a
// scheduler on a loaded machine; one spinning thread would show as 100 %.
constexpr milliseconds window{3000};
constexpr double idle_share_of_one_core = 0.02;
// A continuous session keeps a render client drawing and the server
// planning frame after frame: 50 to 130 % of one core measured here, 10 %
// at the least while two cores had a load of 19 besides. That the same
// bound the idle session stays under is crossed shows the bound tells work
// from idleness.
constexpr double busy_share_of_one_core = idle_share_of_one_core;

// A process's user + system CPU seconds from /proc/PID/stat, all its threads
// together (the render clients are threads of the agent).
double own_cpu_seconds(pid_t pid) {
    const auto path = "/proc/" + std::to_string(pid) + "/stat";
    const std::string text = read_text(path);
    // The command name in parentheses may hold spaces; fields follow the
    // last ')'.
    const auto close = text.rfind(')');
    if (close == std::string::npos) {
        throw std::runtime_error(path + ": expected 'PID (COMM) STATE ...', got '" + text + "'");
    }
    std::istringstream fields(text.substr(close + 1));
    std::vector<std::string> values{std::istream_iterator<std::string>(fields), {}};
    // Fields 14 and 15 (utime, stime); the state, field 3, is values[0].
    if (values.size() < 13) {
        throw std::runtime_error(path + ": " + std::to_string(values.size()) +
                                 " fields after the command, expected at least 13");
    }
    const double ticks = std::stod(values[11]) + std::stod(values[12]);
    return ticks / double(sysconf(_SC_CLK_TCK));
}

struct TreeCpu {
    double seconds = 0;
    int processes = 0;
};

// The CPU seconds of a process and every descendant alive now.
TreeCpu tree_cpu(pid_t root) {
    TreeCpu out;
    std::vector<pid_t> todo{root};
    while (!todo.empty()) {
        const pid_t pid = todo.back();
        todo.pop_back();
        out.seconds += own_cpu_seconds(pid);
        ++out.processes;
        for (pid_t child : children_of(pid)) todo.push_back(child);
    }
    return out;
}

class OnDemand : public ::testing::Test {
protected:
    void SetUp() override {
        ASSERT_NE(server_.port(), 0) << server_.log();
        client_ = server_.client(admin_token);
        ASSERT_TRUE(server_.wait_for_nodes(*client_, 1, startup))
            << send("GET", "/v1/nodes").body << "\n"
            << server_.log();
    }

    HttpResponse send(const std::string& method, const std::string& target,
                      const std::string& body = {}) {
        return client_->send(method, target, body);
    }

    std::string frames_done(const std::string& id) {
        const auto response = send("GET", "/v1/sessions/" + id);
        if (response.status != 200) return "GET /v1/sessions/" + id + ": " + response.body;
        return json::parse(response.body)["frames_done"];
    }

    // Opens a session and waits for its first frame; its id.
    std::string open(bool continuous) {
        json body{{"config", "1-window"},
                  {"scene", "sphere"},
                  {"width", 160},
                  {"height", 128},
                  {"continuous", continuous}};
        const auto created = send("POST", "/v1/sessions", body.dump());
        EXPECT_EQ(created.status, 201) << created.body << server_.log();
        if (created.status != 201) return {};
        const std::string id = json::parse(created.body)["id"];
        const auto first = send("GET", "/v1/sessions/" + id + "/frame.png");
        EXPECT_EQ(first.status, 200) << first.body << server_.log();
        return id;
    }

    // The server's and its agent's CPU time over the window, as a share of
    // one core; nothing is asked of the server meanwhile.
    // Until the spare render clients the agent starts once a session is
    // ready have loaded their libraries (half a second of CPU each here).
    void settle() {
        EXPECT_TRUE(wait_until(
            [&] {
                const auto start = tree_cpu(server_.pid());
                std::this_thread::sleep_for(std::chrono::milliseconds(200));
                return tree_cpu(server_.pid()).seconds - start.seconds <
                       idle_share_of_one_core * 0.2;
            },
            std::chrono::milliseconds(10000)))
            << "the server and its agent never went quiet";
    }

    double share_of_one_core_over_window(int sessions) {
        const auto before = tree_cpu(server_.pid());
        EXPECT_EQ(before.processes, 2 + sessions + pipes)
            << "expected the server, its one agent, a render client per session and a spare "
               "per pipe";
        const auto start = std::chrono::steady_clock::now();
        std::this_thread::sleep_for(window);
        const auto after = tree_cpu(server_.pid());
        const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
        EXPECT_EQ(after.processes, before.processes);
        return (after.seconds - before.seconds) / elapsed.count();
    }

    fs::path folder_ = test_folder();
    // Two pipes on one local agent.
    static constexpr int pipes = 2;
    TestServer server_{folder_,
                       {"--local-workers", "1", "--local-pipes", std::to_string(pipes),
                        "--local-backend", "synthetic", "--admin-token", admin_token}};
    std::unique_ptr<HttpClient> client_;
};

TEST_F(OnDemand, AnUnchangedSessionRendersNothingAndIdlesUntilItsCameraMoves) {
    const std::string id = open(false);
    ASSERT_FALSE(id.empty());
    ASSERT_TRUE(wait_until([&] { return frames_done(id) == "1"; }, startup))
        << frames_done(id) << server_.log();

    settle();
    const double idle = share_of_one_core_over_window(1);
    EXPECT_EQ(frames_done(id), "1") << "an unchanged session rendered frames";
    EXPECT_LT(idle, idle_share_of_one_core) << server_.log();
    std::cout << "idle on-demand session: " << idle * 100 << " % of one core over "
              << window.count() << " ms\n";

    const auto camera = send("PUT", "/v1/sessions/" + id + "/camera", R"({"azimuth":30})");
    ASSERT_EQ(camera.status, 200) << camera.body;
    EXPECT_EQ(json::parse(camera.body)["frame"], "1");
    const auto moved = send("GET", "/v1/sessions/" + id + "/frame.png?after=0");
    ASSERT_EQ(moved.status, 200) << moved.body;
    EXPECT_EQ(header(moved, "Tessera-Frame"), "1");
    ASSERT_TRUE(wait_until([&] { return frames_done(id) == "2"; }, startup)) << frames_done(id);
    // One camera move, one frame: none follows it.
    const auto none = send("GET", "/v1/sessions/" + id + "/frame.png?after=1&timeout_ms=500");
    EXPECT_EQ(none.status, 504) << "frame " << header(none, "Tessera-Frame").value_or("?");
    EXPECT_EQ(frames_done(id), "2");

    const std::string busy_id = open(true);
    ASSERT_FALSE(busy_id.empty());
    const std::uint64_t busy_before = std::stoull(frames_done(busy_id));
    const double busy = share_of_one_core_over_window(2);
    EXPECT_GT(std::stoull(frames_done(busy_id)), busy_before + 10)
        << "a continuous session rendered few frames";
    EXPECT_GT(busy, busy_share_of_one_core) << "the measurement does not see the frame loop";
    std::cout << "with a continuous session: " << busy * 100 << " % of one core over "
              << window.count() << " ms\n";
    // The continuous session did not wake the on-demand one.
    EXPECT_EQ(frames_done(id), "2");
}

// A PNG's width and height, from its IHDR chunk (bytes 16 to 23).
std::pair<int, int> png_size(const std::string& png) {
    if (png.size() < 24 || png.compare(1, 3, "PNG") != 0) return {0, 0};
    auto word = [&](std::size_t at) {
        int v = 0;
        for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(png[at + i]);
        return v;
    };
    return {word(16), word(20)};
}

// A camera move draws a frame at the session's interactive quality (half
// the resolution here); once the camera rests, one still at full quality
// follows by itself, and then nothing.
TEST_F(OnDemand, ACameraMoveDrawsAnInteractiveFrameAndTheRestOneStill) {
    json body{{"config", "2D-2"},
              {"scene", "sphere"},
              {"width", 160},
              {"height", 128},
              {"interactive", {{"resolution_scale", 0.5}, {"still_after_ms", 200}}}};
    const auto created = send("POST", "/v1/sessions", body.dump());
    ASSERT_EQ(created.status, 201) << created.body << server_.log();
    const std::string id = json::parse(created.body)["id"];
    const auto first = send("GET", "/v1/sessions/" + id + "/frame.png");
    ASSERT_EQ(first.status, 200) << first.body << server_.log();
    EXPECT_EQ(png_size(first.body), (std::pair{160, 128})) << "no move yet: full quality";

    const auto camera = send("PUT", "/v1/sessions/" + id + "/camera", R"({"azimuth":30})");
    ASSERT_EQ(camera.status, 200) << camera.body;
    const auto moving = send("GET", "/v1/sessions/" + id + "/frame.png?after=0");
    ASSERT_EQ(moving.status, 200) << moving.body;
    EXPECT_EQ(header(moving, "Tessera-Frame"), "1");
    EXPECT_EQ(png_size(moving.body), (std::pair{80, 64})) << "drawn at half resolution";

    const auto still = send("GET", "/v1/sessions/" + id + "/frame.png?after=1");
    ASSERT_EQ(still.status, 200) << still.body << server_.log();
    EXPECT_EQ(header(still, "Tessera-Frame"), "2");
    EXPECT_EQ(png_size(still.body), (std::pair{160, 128})) << "the still, at full quality";
    const auto none = send("GET", "/v1/sessions/" + id + "/frame.png?after=2&timeout_ms=500");
    EXPECT_EQ(none.status, 504) << "one still; frame "
                                << header(none, "Tessera-Frame").value_or("?");

    ASSERT_TRUE(wait_until([&] { return frames_done(id) == "3"; }, startup)) << frames_done(id);
    const auto stats = send("GET", "/v1/sessions/" + id + "/stats");
    ASSERT_EQ(stats.status, 200) << stats.body;
    const auto frames = json::parse(stats.body)["frames"];
    ASSERT_EQ(frames.size(), 3u) << stats.body;
    EXPECT_FALSE(frames[0].value("interactive", false));
    EXPECT_TRUE(frames[1].value("interactive", false));
    EXPECT_FALSE(frames[2].value("interactive", false));
}

}  // namespace
}  // namespace tessera::integration
