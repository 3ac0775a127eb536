// The HTTP API end to end: a real tessera-server with `--listen` and local
// agents on the synthetic backend (windows drawn on the CPU, so frames are
// quick), driven by an HTTP client: every route of this slice, every error
// code reachable without applications, and the Connect path answering as
// the REST one.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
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
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string bin = TESSERA_BIN_DIR;
// The admin's bearer token of every server these tests start.
const std::string admin_token = "test-admin-token";

// Starting agents takes seconds on a loaded 2-core machine; 60 s bounds
// waits that normally end within 5.
constexpr milliseconds startup{60000};

// A PNG's width and height from its IHDR chunk, or 0, 0 for no PNG.
std::pair<std::uint32_t, std::uint32_t> png_size(const std::string& bytes) {
    if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 ||
        bytes.compare(12, 4, "IHDR") != 0) {
        return {0, 0};
    }
    auto be32 = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(bytes[at + i]);
        return v;
    };
    return {be32(16), be32(20)};
}

std::string base64_decoded(const std::string& text) {
    static const std::string alphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::uint32_t bits = 0;
    int count = 0;
    for (char c : text) {
        const auto at = alphabet.find(c);
        if (at == std::string::npos) continue;  // padding
        bits = bits << 6 | std::uint32_t(at);
        count += 6;
        if (count >= 8) {
            count -= 8;
            out += char((bits >> count) & 0xff);
        }
    }
    return out;
}

std::uint64_t frame_of(const HttpResponse& response) {
    const auto value = header(response, "Tessera-Frame");
    return value ? std::stoull(*value) : ~std::uint64_t{0};
}

class HttpApi : public ::testing::Test {
protected:
    void SetUp() override {
        ASSERT_NE(server_.port(), 0) << server_.log();
        client_ = server_.client(admin_token);
        ASSERT_TRUE(server_.wait_for_nodes(*client_, 1, startup))
            << client_->send("GET", "/v1/nodes").body << "\n"
            << server_.log();
    }

    HttpResponse send(const std::string& method, const std::string& target,
                      const std::string& body = {}) {
        return client_->send(method, target, body);
    }

    fs::path folder_ = test_folder();
    TestServer server_{
        folder_,
        {"--local-workers", "1", "--local-backend", "synthetic", "--admin-token", admin_token}};
    std::unique_ptr<HttpClient> client_;
};

const std::string sphere = R"({"config":"1-window","scene":"sphere","width":160,"height":128})";

TEST_F(HttpApi, HealthzAndNodes) {
    const auto health = send("GET", "/healthz");
    EXPECT_EQ(health.status, 200);
    EXPECT_EQ(health.body, R"({"status":"serving"})");
    const auto nodes = json::parse(send("GET", "/v1/nodes").body);
    ASSERT_EQ(nodes["nodes"].size(), 1u);
    const auto& node = nodes["nodes"][0];
    EXPECT_EQ(node["state"], "alive");
    ASSERT_EQ(node["pipes"].size(), 1u);
    EXPECT_EQ(node["pipes"][0]["state"], "free");
    EXPECT_EQ(node["pipes"][0]["holder"], "");
    EXPECT_EQ(node["pipes"][0]["backend"], "synthetic");
}

TEST_F(HttpApi, SessionFromASampleConfigRendersFramesOnDemand) {
    const auto created = send("POST", "/v1/sessions", sphere);
    ASSERT_EQ(created.status, 201) << created.body << server_.log();
    const auto session = json::parse(created.body);
    const std::string id = session["id"];
    EXPECT_THAT(session["state"].get<std::string>(), ::testing::AnyOf("starting", "running"));
    const std::string path = "/v1/sessions/" + id;

    const auto first = send("GET", path + "/frame.png");
    ASSERT_EQ(first.status, 200) << first.body << server_.log();
    EXPECT_EQ(first.content_type, "image/png");
    EXPECT_EQ(png_size(first.body), (std::pair<std::uint32_t, std::uint32_t>{160, 128}));
    const std::uint64_t n = frame_of(first);
    EXPECT_EQ(n, 0u);

    // Nothing changed: asking for a newer frame waits and gets none.
    const auto none = send("GET", path + "/frame.png?after=0&timeout_ms=300");
    EXPECT_EQ(none.status, 504);
    EXPECT_EQ(json::parse(none.body)["code"], "deadline_exceeded");

    const auto camera = send("PUT", path + "/camera", R"({"azimuth":30,"zoom":1.5})");
    ASSERT_EQ(camera.status, 200) << camera.body;
    const std::uint64_t shows = std::stoull(json::parse(camera.body)["frame"].get<std::string>());
    EXPECT_GT(shows, n);
    const auto newer = send("GET", path + "/frame.png?after=" + std::to_string(n));
    ASSERT_EQ(newer.status, 200) << newer.body;
    EXPECT_EQ(frame_of(newer), shows);
    EXPECT_EQ(png_size(newer.body), (std::pair<std::uint32_t, std::uint32_t>{160, 128}));
    EXPECT_NE(newer.body, first.body) << "the camera moved, the picture did not";

    const auto jpeg = send("GET", path + "/frame.jpg?quality=80");
    ASSERT_EQ(jpeg.status, 200) << jpeg.body;
    EXPECT_EQ(jpeg.content_type, "image/jpeg");
    EXPECT_EQ(jpeg.body.substr(0, 3), "\xff\xd8\xff");

    const auto stats = json::parse(send("GET", path + "/stats").body);
    EXPECT_EQ(stats["id"], id);
    EXPECT_EQ(stats["frames_done"], "2");
    ASSERT_EQ(stats["frames"].size(), 2u);
    EXPECT_GT(stats["frames"][1]["seconds"].get<double>(), 0);

    const auto nodes = json::parse(send("GET", "/v1/nodes").body);
    EXPECT_EQ(nodes["nodes"][0]["pipes"][0]["holder"], id);

    const auto metrics = send("GET", "/metrics");
    EXPECT_EQ(metrics.status, 200);
    EXPECT_THAT(metrics.body, HasSubstr("\ntessera_sessions{state=\"running\"} 1\n"));
    EXPECT_THAT(metrics.body, HasSubstr("\ntessera_frames_done_total 2\n"));
    EXPECT_THAT(metrics.body, HasSubstr("\ntessera_frame_seconds{session=\"" + id + "\"} "));
    EXPECT_THAT(metrics.body, HasSubstr("\ntessera_pipes{state=\"busy\"} 1\n"));
    EXPECT_THAT(metrics.body, HasSubstr("\ntessera_http_requests_total{code=\"504\"} 1\n"));

    const auto closed = send("DELETE", path);
    ASSERT_EQ(closed.status, 200);
    EXPECT_EQ(json::parse(closed.body)["state"], "closed");
    EXPECT_EQ(json::parse(send("GET", "/v1/nodes").body)["nodes"][0]["pipes"][0]["state"], "free");
    const auto listed = json::parse(send("GET", "/v1/sessions").body);
    ASSERT_EQ(listed["sessions"].size(), 1u);
    EXPECT_EQ(listed["sessions"][0]["state"], "closed");
}

TEST_F(HttpApi, ConnectPathAnswersAsTheRestPath) {
    const auto created = send("POST", "/tessera.v1.Sessions/CreateSession", sphere);
    // Success on the Connect path is 200, never 201.
    ASSERT_EQ(created.status, 200) << created.body;
    const std::string id = json::parse(created.body)["id"];
    ASSERT_EQ(send("GET", "/v1/sessions/" + id + "/frame.png").status, 200);
    ASSERT_EQ(send("DELETE", "/v1/sessions/" + id).status, 200);

    // A closed session's last frame stays: both forms give the same bytes.
    const auto rest = send("GET", "/v1/sessions/" + id + "/frame.png");
    const auto connect = send("POST", "/tessera.v1.Sessions/GetFrame", R"({"id":")" + id + R"("})");
    ASSERT_EQ(rest.status, 200);
    ASSERT_EQ(connect.status, 200) << connect.body;
    const auto frame = json::parse(connect.body);
    EXPECT_EQ(frame["frame"], std::to_string(frame_of(rest)));
    EXPECT_EQ(frame["content_type"], "image/png");
    EXPECT_EQ(base64_decoded(frame["image"]), rest.body);

    EXPECT_EQ(send("POST", "/tessera.v1.Sessions/GetSession", R"({"id":")" + id + R"("})").body,
              send("GET", "/v1/sessions/" + id).body);
    EXPECT_EQ(send("POST", "/tessera.v1.Sessions/ListSessions", "{}").body,
              send("GET", "/v1/sessions").body);
    EXPECT_EQ(send("POST", "/tessera.v1.Sessions/GetSession", R"({"id":"s99"})").body,
              send("GET", "/v1/sessions/s99").body);
}

TEST_F(HttpApi, EveryErrorCodeWithItsBody) {
    const auto unknown_session = send("GET", "/v1/sessions/s99");
    EXPECT_EQ(unknown_session.status, 404);
    EXPECT_EQ(unknown_session.body,
              R"({"code":"not_found","field":"id","message":"no session 's99'"})");
    const auto unknown_frame = send("GET", "/v1/sessions/s99/frame.png");
    EXPECT_EQ(unknown_frame.status, 404);
    EXPECT_EQ(unknown_frame.body,
              R"({"code":"not_found","field":"id","message":"no session 's99'"})");
    const auto unknown_route = send("GET", "/v2/everything");
    EXPECT_EQ(unknown_route.status, 404);
    EXPECT_EQ(unknown_route.body,
              R"({"code":"not_found","message":"no route GET /v2/everything"})");

    const auto wrong_method = send("POST", "/v1/nodes", "{}");
    EXPECT_EQ(wrong_method.status, 405);
    EXPECT_EQ(header(wrong_method, "Allow"), "GET");
    EXPECT_EQ(wrong_method.body,
              R"({"code":"unimplemented","message":"POST /v1/nodes: expected GET"})");

    const auto bad_json = send("POST", "/v1/sessions", R"({"config": 1-window})");
    EXPECT_EQ(bad_json.status, 400);
    EXPECT_THAT(bad_json.body,
                StartsWith(R"({"code":"invalid_argument","message":"body: not JSON: )"));
    const auto unknown_field =
        send("POST", "/v1/sessions", R"({"config":"1-window","scene":"sphere","size":3})");
    EXPECT_EQ(unknown_field.status, 400);
    EXPECT_EQ(
        unknown_field.body,
        R"({"code":"invalid_argument","field":"size","message":"size: unknown field of CreateSessionRequest"})");

    // The one pipe taken, a second session is refused with what it needs and
    // what there is.
    const auto created = send("POST", "/v1/sessions", sphere);
    ASSERT_EQ(created.status, 201) << created.body;
    const auto nodes = json::parse(send("GET", "/v1/nodes").body);
    const auto& node = nodes["nodes"][0];
    const auto taken = send("POST", "/v1/sessions", sphere);
    EXPECT_EQ(taken.status, 409);
    EXPECT_EQ(taken.body,
              R"({"code":"aborted","message":"config '': node 'node1' (1-window.eqc:7:9) )"
              R"(needs 1 pipe(s) on one agent: none has that many free; alive agents: ')" +
                  node["name"].get<std::string>() + "' on '" + node["host"].get<std::string>() +
                  R"(' with 0 free"})");
    // The refusal took nothing: the first session goes on.
    const std::string path = "/v1/sessions/" + json::parse(created.body)["id"].get<std::string>();
    EXPECT_EQ(send("GET", path + "/frame.png").status, 200);

    // A request the server cannot serve names its field, and changes nothing.
    const auto quality = send("GET", path + "/frame.jpg?quality=101");
    EXPECT_EQ(quality.status, 400);
    EXPECT_EQ(json::parse(quality.body)["field"], "quality") << quality.body;
    const auto far = send("PUT", path + "/camera", R"({"zoom":1e-300})");
    EXPECT_EQ(far.status, 400);
    EXPECT_EQ(json::parse(far.body)["field"], "zoom") << far.body;
    const auto turned = send("PUT", path + "/camera", R"({"azimuth":30})");
    ASSERT_EQ(turned.status, 200) << turned.body;
    const auto frame = json::parse(turned.body)["frame"].get<std::string>();
    const auto after =
        send("GET", path + "/frame.png?after=" + std::to_string(std::stoull(frame) - 1) +
                        "&timeout_ms=20000");
    EXPECT_EQ(after.status, 200) << "the refused camera failed the session: " << after.body;
}

TEST_F(HttpApi, InlineConfigAndSceneTextOpenASession) {
    const auto config = read_text(fs::path(TESSERA_SOURCE_DIR) / "configs/2D-2.eqc");
    const auto scene = read_text(fs::path(TESSERA_SOURCE_DIR) / "configs/scenes/sphere.json");
    // 2D-2 has two pipes; this server's one agent has one.
    json body{{"config_text", config}, {"scene_inline", scene}, {"width", 64}, {"height", 48}};
    const auto response = send("POST", "/v1/sessions", body.dump());
    EXPECT_EQ(response.status, 409) << response.body;
    body["config_text"] = read_text(fs::path(TESSERA_SOURCE_DIR) / "configs/1-window.eqc");
    const auto created = send("POST", "/v1/sessions", body.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const auto frame = send(
        "GET", "/v1/sessions/" + json::parse(created.body)["id"].get<std::string>() + "/frame.png");
    ASSERT_EQ(frame.status, 200) << frame.body;
    EXPECT_EQ(png_size(frame.body), (std::pair<std::uint32_t, std::uint32_t>{64, 48}));
}

// The gauge of frame requests waiting, from /metrics.
int frames_waiting(HttpClient& client) {
    const auto metrics = client.send("GET", "/metrics").body;
    const std::string name = "\ntessera_frame_requests_waiting ";
    const auto at = metrics.find(name);
    return at == std::string::npos ? -1 : std::stoi(metrics.substr(at + name.size()));
}

TEST_F(HttpApi, RequestsWaitingForFramesLeaveThreadsForTheRestOfTheApi) {
    const auto created = send("POST", "/v1/sessions", sphere);
    ASSERT_EQ(created.status, 201) << created.body;
    const std::string path = "/v1/sessions/" + json::parse(created.body)["id"].get<std::string>();
    ASSERT_EQ(send("GET", path + "/frame.png").status, 200);
    // The session rests: no newer frame comes, so each of these waits its
    // whole timeout, holding a handler thread. The server lets half of its
    // 16 wait.
    constexpr int most = 8;
    std::vector<int> statuses(most, 0);
    std::vector<std::thread> waiting;
    for (int i = 0; i < most; ++i) {
        waiting.emplace_back([&, i] {
            HttpClient other("127.0.0.1", server_.port());
            other.set_bearer(admin_token);
            statuses[i] = other.send("GET", path + "/frame.png?after=0&timeout_ms=8000").status;
        });
    }
    EXPECT_TRUE(wait_until([&] { return frames_waiting(*client_) == most; }, milliseconds(10000)))
        << frames_waiting(*client_);
    const auto refused = send("GET", path + "/frame.png?after=0&timeout_ms=8000");
    EXPECT_EQ(refused.status, 503) << refused.body;
    EXPECT_EQ(header(refused, "Retry-After"), "1");
    EXPECT_THAT(json::parse(refused.body)["message"].get<std::string>(),
                HasSubstr("frame requests and watches wait already"));
    // A frame request without `after` may wait too (for a session's first
    // frame), so it counts alike; everything else still answers.
    EXPECT_EQ(send("GET", path + "/frame.png").status, 503);
    EXPECT_EQ(send("GET", "/v1/sessions").status, 200);
    EXPECT_EQ(send("GET", "/v1/nodes").status, 200);
    for (auto& t : waiting) t.join();
    // Each waited its timeout and heard so: no frame newer than 0.
    for (const int status : statuses) EXPECT_EQ(status, 504);
    EXPECT_EQ(frames_waiting(*client_), 0);
}

TEST_F(HttpApi, SigtermEndsRequestsWaitingForAFrameAndTheServerExits) {
    const auto created = send("POST", "/v1/sessions", sphere);
    ASSERT_EQ(created.status, 201) << created.body;
    const std::string path = "/v1/sessions/" + json::parse(created.body)["id"].get<std::string>();
    ASSERT_EQ(send("GET", path + "/frame.png").status, 200);
    // Waits far longer than the server may take to stop.
    std::string outcome;
    std::thread waiting([&] {
        try {
            HttpClient other("127.0.0.1", server_.port());
            other.set_bearer(admin_token);
            outcome = std::to_string(
                other.send("GET", path + "/frame.png?after=0&timeout_ms=60000").status);
        } catch (const std::runtime_error& e) {
            outcome = e.what();
        }
    });
    // Long enough for the request to be waiting in the control loop on an
    // idle machine; on a busy one the request may come after SIGTERM, which
    // ends it the same way.
    std::this_thread::sleep_for(milliseconds(300));
    const auto status = server_.stop();
    waiting.join();
    ASSERT_TRUE(status.has_value()) << "still running 10 s after SIGTERM\n" << server_.log();
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << server_.log();
    // A 503 when the answer was written before the connection closed.
    EXPECT_THAT(outcome, ::testing::AnyOf("503", HasSubstr("end of stream"),
                                          HasSubstr("Connection reset"), HasSubstr("connect: ")))
        << outcome;
}

}  // namespace
}  // namespace tessera::integration
