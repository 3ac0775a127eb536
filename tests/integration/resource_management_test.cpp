// The server as a resource manager, end to end: a real tessera-server with
// its state under --data, two real agents (synthetic backend) joined from
// outside, and two applications with their own API keys. Every error code of
// authentication, applications isolated from each other, reservations that
// conflict and withhold pipes, sessions queued until their pipes free, and a
// restart after kill -9 that keeps every key, reservation and session.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "process.hpp"
#include "tessera/server/http_client.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using std::chrono::milliseconds;
using tessera::server::header;
using tessera::server::HttpClient;
using tessera::server::HttpResponse;
using ::testing::HasSubstr;

const std::string bin = TESSERA_BIN_DIR;
const std::string admin_token = "resource-test-admin";
const std::string join_token = "resource-test-join-token";
// Agents start in well under 5 s; a loaded 2-core machine may take longer.
constexpr milliseconds startup{60000};

// The server, its HTTP port read from its first lines, and the agents that
// join it from outside, so that they outlive a killed server and register
// with the next one on the same port.
class Cluster {
public:
    explicit Cluster(int agents) : folder_(test_folder()), workers_(free_port()) {
        start_server();
        for (int i = 1; i <= agents; ++i) {
            const std::string name = fmt::format("w{}", i);
            agents_.push_back(std::make_unique<Process>(
                std::vector<std::string>{bin + "/tessera-worker", "join",
                                         "tcp://127.0.0.1:" + std::to_string(workers_),
                                         "--join-token", join_token, "--name", name, "--pipes", "1",
                                         "--backend", "synthetic"},
                folder_ / (name + ".out"), folder_ / (name + ".err")));
        }
    }

    void start_server() {
        ++starts_;
        const auto out = folder_ / ("server" + std::to_string(starts_) + ".out");
        server_.reset();
        server_ = std::make_unique<Process>(
            std::vector<std::string>{
                bin + "/tessera-server", "--workers", "tcp://127.0.0.1:" + std::to_string(workers_),
                "--listen", "127.0.0.1:0", "--data", (folder_ / "data").string(), "--admin-token",
                admin_token, "--join-token", join_token, "--max-queued", "1",
                // Far above the default 0.8 s, which a loaded machine's
                // agents may exceed: this test loses no agent.
                "--heartbeat-timeout-ms", "30000"},
            out, log());
        const std::string prefix = "\nhttp: http://127.0.0.1:";
        port_ = 0;
        EXPECT_TRUE(wait_until(
            [&] {
                const auto text = read_text(out);
                const auto at = text.find(prefix);
                return at != std::string::npos && text.find('\n', at + 1) != std::string::npos;
            },
            milliseconds(10000)))
            << read_text(log());
        const auto text = read_text(out);
        if (const auto at = text.find(prefix); at != std::string::npos) {
            port_ = static_cast<unsigned short>(std::stoi(text.substr(at + prefix.size())));
        }
    }

    void kill_server() {
        server_->signal(SIGKILL);
        EXPECT_TRUE(server_->wait_for_exit(milliseconds(10000)));
    }

    // A client with `token` as its bearer (empty: none).
    std::unique_ptr<HttpClient> client(const std::string& token) const {
        auto out = std::make_unique<HttpClient>("127.0.0.1", port_);
        out->set_bearer(token);
        return out;
    }

    fs::path log() const { return folder_ / ("server" + std::to_string(starts_) + ".err"); }
    const fs::path& folder() const { return folder_; }

private:
    fs::path folder_;
    int workers_;
    int starts_ = 0;
    unsigned short port_ = 0;
    std::unique_ptr<Process> server_;
    std::vector<std::unique_ptr<Process>> agents_;
};

int alive_nodes(HttpClient& client) {
    const auto response = client.send("GET", "/v1/nodes");
    if (response.status != 200) return -1;
    int alive = 0;
    const auto nodes = json::parse(response.body);
    for (const auto& node : nodes["nodes"]) alive += node["state"] == "alive";
    return alive;
}

std::string state_of(HttpClient& client, const std::string& id) {
    const auto response = client.send("GET", "/v1/sessions/" + id);
    return response.status == 200 ? json::parse(response.body)["state"].get<std::string>()
                                  : std::to_string(response.status);
}

std::string rfc3339(std::chrono::system_clock::time_point time) {
    const std::time_t t = std::chrono::system_clock::to_time_t(time);
    std::tm utc{};
    gmtime_r(&t, &utc);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return text;
}

const std::string one_window = R"({"config":"1-window","scene":"sphere","width":96,"height":64})";

class ResourceManagement : public ::testing::Test {
protected:
    void SetUp() override {
        admin_ = cluster_.client(admin_token);
        ASSERT_TRUE(wait_until([&] { return alive_nodes(*admin_) == 2; }, startup))
            << read_text(cluster_.log());
        a_ = application("viz-lab");
        b_ = application("physics");
    }

    // A new application's client.
    std::unique_ptr<HttpClient> application(const std::string& name) {
        const auto created = admin_->send("POST", "/v1/applications", json{{"name", name}}.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        const auto body = json::parse(created.body);
        keys_[name] = body.value("api_key", "");
        return cluster_.client(keys_[name]);
    }

    Cluster cluster_{2};
    std::unique_ptr<HttpClient> admin_;
    std::unique_ptr<HttpClient> a_;
    std::unique_ptr<HttpClient> b_;
    std::map<std::string, std::string> keys_;
};

TEST_F(ResourceManagement, EveryAuthenticationErrorHasItsCode) {
    auto nobody = cluster_.client("");
    const auto missing = nobody->send("GET", "/v1/sessions");
    EXPECT_EQ(missing.status, 401);
    EXPECT_EQ(json::parse(missing.body)["code"], "unauthenticated");
    // Health stays open; the metrics, which count every tenant's work, do not.
    EXPECT_EQ(nobody->send("GET", "/healthz").status, 200);
    EXPECT_EQ(nobody->send("GET", "/metrics").status, 401);
    EXPECT_EQ(a_->send("GET", "/metrics").status, 403);
    EXPECT_EQ(admin_->send("GET", "/metrics").status, 200);
    auto wrong = cluster_.client("tsk_0000");
    EXPECT_EQ(wrong->send("GET", "/v1/nodes").status, 401);
    EXPECT_EQ(wrong->send("POST", "/tessera.v1.Sessions/ListSessions", "{}").status, 401);

    const auto by_application = a_->send("POST", "/v1/applications", R"({"name":"mine"})");
    EXPECT_EQ(by_application.status, 403);
    EXPECT_EQ(json::parse(by_application.body)["code"], "permission_denied");
    EXPECT_EQ(a_->send("GET", "/v1/applications").status, 403);
    const auto taken = admin_->send("POST", "/v1/applications", R"({"name":"viz-lab"})");
    EXPECT_EQ(taken.status, 409);
    EXPECT_EQ(json::parse(taken.body)["code"], "already_exists");
    const auto bad_name = admin_->send("POST", "/v1/applications", R"({"name":"a b"})");
    EXPECT_EQ(bad_name.status, 400);
    EXPECT_EQ(json::parse(bad_name.body)["field"], "name");

    // Keys are shown once and kept only as hashes.
    const auto listed = json::parse(admin_->send("GET", "/v1/applications").body);
    ASSERT_EQ(listed["applications"].size(), 2u);
    for (const auto& application : listed["applications"]) {
        EXPECT_EQ(application["api_key"], "");
    }
}

TEST_F(ResourceManagement, ApplicationsSeeAndChangeOnlyTheirOwn) {
    const auto created = a_->send("POST", "/v1/sessions", one_window);
    ASSERT_EQ(created.status, 201) << created.body;
    const std::string id = json::parse(created.body)["id"];
    const auto reserved =
        a_->send("POST", "/v1/reservations",
                 json{{"pipes", 1},
                      {"end", rfc3339(std::chrono::system_clock::now() + std::chrono::hours(1))}}
                     .dump());
    ASSERT_EQ(reserved.status, 201) << reserved.body;
    const std::string reservation = json::parse(reserved.body)["id"];

    // To another application they do not exist.
    for (const auto& [method, path] : std::vector<std::pair<std::string, std::string>>{
             {"GET", "/v1/sessions/" + id},
             {"DELETE", "/v1/sessions/" + id},
             {"GET", "/v1/sessions/" + id + "/frame.png"},
             {"GET", "/v1/sessions/" + id + "/stats"},
             {"DELETE", "/v1/reservations/" + reservation}}) {
        const auto response = b_->send(method, path);
        EXPECT_EQ(response.status, 404) << method << " " << path << ": " << response.body;
    }
    EXPECT_EQ(b_->send("PUT", "/v1/sessions/" + id + "/camera", R"({"azimuth":10})").status, 404);
    EXPECT_EQ(json::parse(b_->send("GET", "/v1/sessions").body)["sessions"].size(), 0u);
    EXPECT_EQ(json::parse(b_->send("GET", "/v1/reservations").body)["reservations"].size(), 0u);
    // Its owner and the admin see them.
    EXPECT_EQ(json::parse(a_->send("GET", "/v1/sessions").body)["sessions"].size(), 1u);
    const auto seen = json::parse(admin_->send("GET", "/v1/sessions/" + id).body);
    EXPECT_EQ(seen["application"], "a1");
    EXPECT_EQ(a_->send("GET", "/v1/sessions/" + id + "/frame.png").status, 200);
    EXPECT_EQ(a_->send("DELETE", "/v1/reservations/" + reservation).status, 200);
    EXPECT_EQ(a_->send("DELETE", "/v1/sessions/" + id).status, 200);
}

TEST_F(ResourceManagement, ReservationsConflictWithholdPipesAndQueueWaitingSessions) {
    const auto end = rfc3339(std::chrono::system_clock::now() + std::chrono::hours(1));
    const auto reserved =
        a_->send("POST", "/v1/reservations", json{{"pipe_ids", {"w2/0"}}, {"end", end}}.dump());
    ASSERT_EQ(reserved.status, 201) << reserved.body;
    const std::string r1 = json::parse(reserved.body)["id"];
    EXPECT_EQ(json::parse(reserved.body)["state"], "active");

    // The same pipe at an overlapping time, and more pipes than there are
    // beside it, conflict, naming the reservation.
    const auto same =
        b_->send("POST", "/v1/reservations", json{{"pipe_ids", {"w2/0"}}, {"end", end}}.dump());
    EXPECT_EQ(same.status, 409);
    EXPECT_THAT(json::parse(same.body)["message"].get<std::string>(), HasSubstr(r1));
    const auto two = b_->send("POST", "/v1/reservations", json{{"pipes", 2}, {"end", end}}.dump());
    EXPECT_EQ(two.status, 409);
    EXPECT_THAT(json::parse(two.body)["message"].get<std::string>(), HasSubstr(r1));
    const auto backwards = b_->send(
        "POST", "/v1/reservations",
        json{{"pipes", 1}, {"start", end}, {"end", rfc3339(std::chrono::system_clock::now())}}
            .dump());
    EXPECT_EQ(backwards.status, 400);
    EXPECT_EQ(json::parse(backwards.body)["field"], "end");

    // B may not take the reserved pipe: a two-pipe config is refused, a
    // one-pipe one lands on w1.
    const auto wide = b_->send("POST", "/v1/sessions",
                               R"({"config":"2D-2","scene":"sphere","width":96,"height":64})");
    EXPECT_EQ(wide.status, 409) << wide.body;
    EXPECT_EQ(json::parse(wide.body)["code"], "aborted");
    const auto narrow = b_->send("POST", "/v1/sessions", one_window);
    ASSERT_EQ(narrow.status, 201) << narrow.body;
    const std::string on_w1 = json::parse(narrow.body)["id"];
    // Nothing left for B: refused, or queued when it asks to wait.
    EXPECT_EQ(b_->send("POST", "/v1/sessions", one_window).status, 409);
    const std::string waiting_request =
        R"({"config":"1-window","scene":"sphere","width":96,"height":64,"wait":true})";
    const auto waiting = b_->send("POST", "/v1/sessions", waiting_request);
    ASSERT_EQ(waiting.status, 201) << waiting.body;
    const std::string queued = json::parse(waiting.body)["id"];
    EXPECT_EQ(json::parse(waiting.body)["state"], "queued");
    // One waits already, the most this server queues.
    const auto full = b_->send("POST", "/v1/sessions", waiting_request);
    EXPECT_EQ(full.status, 429) << full.body;
    EXPECT_EQ(json::parse(full.body)["code"], "resource_exhausted");

    // A runs on its reservation.
    auto on_reservation = json::parse(one_window);
    on_reservation["reservation"] = r1;
    const auto own = a_->send("POST", "/v1/sessions", on_reservation.dump());
    ASSERT_EQ(own.status, 201) << own.body;
    const std::string on_r1 = json::parse(own.body)["id"];
    EXPECT_EQ(json::parse(own.body)["reservation"], r1);
    const auto listed = json::parse(a_->send("GET", "/v1/reservations").body);
    EXPECT_EQ(listed["reservations"][0]["sessions"], json::array({on_r1}));

    // A's session ends, but w2 is still reserved for A: B's stays queued.
    EXPECT_EQ(a_->send("DELETE", "/v1/sessions/" + on_r1).status, 200);
    EXPECT_EQ(state_of(*b_, queued), "queued");
    // The reservation gone, B's queued session starts on w2.
    EXPECT_EQ(a_->send("DELETE", "/v1/reservations/" + r1).status, 200);
    EXPECT_TRUE(wait_until([&] { return state_of(*b_, queued) == "running"; }, startup))
        << state_of(*b_, queued) << "\n"
        << read_text(cluster_.log());
    EXPECT_EQ(b_->send("GET", "/v1/sessions/" + queued + "/frame.png?timeout_ms=20000").status,
              200);
    EXPECT_EQ(state_of(*b_, on_w1), "running");
}

std::uint64_t frames_of(HttpClient& client, const std::string& id) {
    const auto response = client.send("GET", "/v1/sessions/" + id);
    if (response.status != 200) return 0;
    // The JSON mapping writes 64-bit counts as strings, and leaves out 0.
    const auto body = json::parse(response.body);
    return body.contains("frames_done") ? std::stoull(body["frames_done"].get<std::string>()) : 0;
}

TEST_F(ResourceManagement, SessionsThatShareTheirPipesTakeTurnsOnThem) {
    // One pipe held by a session that does not share, the other by one
    // that does: a third session gets a pipe only if it shares too.
    const auto alone = b_->send("POST", "/v1/sessions", one_window);
    ASSERT_EQ(alone.status, 201) << alone.body;
    auto shared = json::parse(one_window);
    shared["share_pipes"] = true;
    shared["continuous"] = true;
    const auto first = a_->send("POST", "/v1/sessions", shared.dump());
    ASSERT_EQ(first.status, 201) << first.body;
    const std::string s1 = json::parse(first.body)["id"];
    EXPECT_EQ(json::parse(first.body)["share_pipes"], true);
    EXPECT_EQ(b_->send("POST", "/v1/sessions", one_window).status, 409);
    const auto second = b_->send("POST", "/v1/sessions", shared.dump());
    ASSERT_EQ(second.status, 201) << second.body;
    const std::string s2 = json::parse(second.body)["id"];

    const auto nodes = json::parse(admin_->send("GET", "/v1/nodes").body);
    std::vector<json> pipes;
    for (const auto& node : nodes["nodes"]) {
        for (const auto& pipe : node["pipes"]) {
            if (pipe.value("holder", "") == s1) pipes.push_back(pipe);
        }
    }
    ASSERT_EQ(pipes.size(), 1u) << nodes.dump();
    EXPECT_EQ(pipes[0]["sharers"], json::array({s2}));

    ASSERT_TRUE(wait_until([&] { return frames_of(*b_, s2) > 10; }, startup))
        << state_of(*b_, s2) << "\n"
        << read_text(cluster_.log());
    // Both continuous on one pipe, frame by frame in turn: over the same
    // window both finish as many frames, up to those that finished between
    // reading one count and the other (a few at these sizes; 10 % of the
    // window's frames bounds it with room).
    const auto a1 = frames_of(*a_, s1), b1 = frames_of(*b_, s2);
    std::this_thread::sleep_for(milliseconds(1500));
    const auto a2 = frames_of(*a_, s1), b2 = frames_of(*b_, s2);
    const double d1 = double(a2 - a1), d2 = double(b2 - b1);
    EXPECT_GT(d1, 5);
    EXPECT_GT(d2, 5);
    EXPECT_LE(std::abs(d1 - d2), 0.1 * (d1 + d2) + 4) << d1 << " and " << d2 << " frames";

    // The holder leaves: the sharer holds the pipe and renders on alone.
    EXPECT_EQ(a_->send("DELETE", "/v1/sessions/" + s1).status, 200);
    const auto after = frames_of(*b_, s2);
    EXPECT_TRUE(wait_until([&] { return frames_of(*b_, s2) > after + 10; }, startup));
    const auto later = json::parse(admin_->send("GET", "/v1/nodes").body);
    bool held = false;
    for (const auto& node : later["nodes"]) {
        for (const auto& pipe : node["pipes"]) held = held || pipe.value("holder", "") == s2;
    }
    EXPECT_TRUE(held) << later.dump();
}

TEST_F(ResourceManagement, RestartAfterKill9KeepsKeysReservationsAndSessions) {
    const auto reserved =
        a_->send("POST", "/v1/reservations",
                 json{{"pipe_ids", {"w1/0"}},
                      {"end", rfc3339(std::chrono::system_clock::now() + std::chrono::hours(1))}}
                     .dump());
    ASSERT_EQ(reserved.status, 201) << reserved.body;
    // On w1 alone, before the kill and after.
    auto on_reservation = json::parse(one_window);
    on_reservation["reservation"] = json::parse(reserved.body)["id"];
    const auto created = a_->send("POST", "/v1/sessions", on_reservation.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const std::string id = json::parse(created.body)["id"];
    // Running and its first frame done, a camera change makes frame 1.
    ASSERT_EQ(a_->send("GET", "/v1/sessions/" + id + "/frame.png?timeout_ms=20000").status, 200);
    const auto moved =
        a_->send("PUT", "/v1/sessions/" + id + "/camera", R"({"azimuth":40,"zoom":1.5})");
    ASSERT_EQ(moved.status, 200) << moved.body;
    ASSERT_EQ(json::parse(moved.body)["frame"], "1");
    const auto before =
        a_->send("GET", "/v1/sessions/" + id + "/frame.png?after=0&timeout_ms=20000");
    ASSERT_EQ(before.status, 200) << before.body;
    const auto queued =
        b_->send("POST", "/v1/sessions",
                 R"({"config":"2D-2","scene":"sphere","width":96,"height":64,"wait":true})");
    ASSERT_EQ(queued.status, 201) << queued.body;
    const std::string waiting = json::parse(queued.body)["id"];
    // A camera is written once a second, not once a move: the kill comes
    // after that second has passed, with room for a loaded machine.
    std::this_thread::sleep_for(milliseconds(2500));

    cluster_.kill_server();
    cluster_.start_server();
    auto a = cluster_.client(keys_["viz-lab"]);
    auto admin = cluster_.client(admin_token);
    ASSERT_TRUE(wait_until([&] { return alive_nodes(*admin) == 2; }, startup))
        << read_text(cluster_.log());

    // The same keys, reservation and sessions; the session resumed on the
    // agents as they registered again, with the camera it had.
    EXPECT_EQ(json::parse(admin->send("GET", "/v1/applications").body)["applications"].size(), 2u);
    const auto reservations = json::parse(a->send("GET", "/v1/reservations").body);
    ASSERT_EQ(reservations["reservations"].size(), 1u);
    EXPECT_EQ(reservations["reservations"][0]["pipe_ids"], json::array({"w1/0"}));
    EXPECT_TRUE(wait_until([&] { return state_of(*a, id) == "running"; }, startup))
        << state_of(*a, id) << "\n"
        << read_text(cluster_.log());
    const auto after = a->send("GET", "/v1/sessions/" + id + "/frame.png?timeout_ms=20000");
    ASSERT_EQ(after.status, 200) << after.body;
    // The synthetic backend draws a pure function of the camera.
    EXPECT_EQ(after.body, before.body);
    EXPECT_EQ(state_of(*cluster_.client(keys_["physics"]), waiting), "queued");
    // A new session does not reuse an id.
    const auto next = cluster_.client(keys_["physics"])->send("POST", "/v1/sessions", one_window);
    ASSERT_EQ(next.status, 201) << next.body;
    EXPECT_NE(json::parse(next.body)["id"], id);
    EXPECT_NE(json::parse(next.body)["id"], waiting);
}

}  // namespace
}  // namespace tessera::integration
