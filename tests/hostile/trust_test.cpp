// Who may reach what: agents without the join token, strangers on the
// render clients' and reports' sockets, metrics, query tokens, what one
// application sees of another, descriptors and files of the server's own.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <functional>
#include <iostream>
#include <regex>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "hostile.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/v1/frame_transfer.pb.h"

namespace tessera::hostile {
namespace {

namespace v1 = tessera::v1;

// An agent without the join token fails the CurveZMQ handshake: it is never
// listed, whatever it sends, and the server serves on.
TEST_F(Hostile, AnAgentWithoutTheJoinTokenIsNeverListed) {
    const auto folder = *folder_ / "rogue";
    fs::create_directories(folder);
    const std::string endpoint = server_->endpoint();
    const auto started = std::chrono::steady_clock::now();
    Process rogue({TESSERA_BIN_DIR "/tessera-worker", "join", endpoint, "--join-token",
                   "not-the-token", "--name", "rogue", "--backend", "synthetic"},
                  folder / "rogue.out", folder / "rogue.err");
    Process honest({TESSERA_BIN_DIR "/tessera-worker", "join", endpoint, "--join-token", join_token,
                    "--name", "honest", "--backend", "synthetic"},
                   folder / "honest.out", folder / "honest.err");
    auto admin = client(admin_token);
    const auto names = [&] {
        std::set<std::string> out;
        const auto nodes = json::parse(admin->send("GET", "/v1/nodes").body);
        for (const auto& node : nodes["nodes"]) out.insert(node["name"].get<std::string>());
        return out;
    };
    ASSERT_TRUE(wait_until([&] { return names().count("honest") == 1; }, startup))
        << read_text(folder / "honest.err");
    // The honest agent, started with it, joined; the rogue had as long, and
    // a second more.
    std::this_thread::sleep_for(milliseconds(1000));
    EXPECT_EQ(names().count("rogue"), 0u) << "an agent without the token was listed";
    EXPECT_EQ(rogue.wait_for_exit(milliseconds(0)), std::nullopt)
        << "the rogue retries, unheard: " << read_text(folder / "rogue.err");
    std::cout << "rogue agent: not listed "
              << std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() -
                                                          started)
                     .count()
              << " ms after it started\n";
}

// A peer without a session's keys reaches neither a render client's inbox
// nor the server's report inbox, over TCP or through their local sockets:
// garbage and a forged final image (also a frame part of another session
// would be one) are never received, and the session renders on.
TEST_F(Hostile, MessagesFromStrangersToRenderClientsAndReportsAreNeverReceived) {
    auto alpha = client(alpha_key_);
    const auto made = alpha->send("POST", "/v1/sessions",
                                  R"({"config":"2D-2","scene":"sphere","width":64,"height":48})");
    ASSERT_EQ(made.status, 201) << made.body;
    const std::string id = json::parse(made.body)["id"];
    ASSERT_EQ(alpha->send("GET", "/v1/sessions/" + id + "/frame.png?timeout_ms=20000").status, 200);
    const std::string log = server_->log();
    std::vector<std::string> inboxes;
    const std::regex inbox_line(R"(inbox (tcp://127\.0\.0\.1:\d+))");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), inbox_line);
         it != std::sregex_iterator(); ++it) {
        inboxes.push_back((*it)[1].str());
    }
    std::smatch m;
    const std::regex report_line(R"(render clients report to (tcp://127\.0\.0\.1:\d+))");
    ASSERT_TRUE(std::regex_search(log, m, report_line)) << log;
    ASSERT_GE(inboxes.size(), 2u) << log;
    // The same host's local sockets: a stranger of the same user reaches
    // them (the folder is its user's) but has no password.
    std::vector<std::string> local;
    const std::regex local_line(R"((?:local inbox|on this host report to) (ipc://\S+))");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), local_line);
         it != std::sregex_iterator(); ++it) {
        local.push_back((*it)[1].str());
    }
    ASSERT_GE(local.size(), 3u) << "the server's and two render clients' local sockets\n" << log;

    // What the log says from here on is of this test's messages alone.
    const std::size_t before = log.size();
    v1::FinalImage forged;
    forged.mutable_frame()->set_session_id(id);
    forged.mutable_frame()->set_frame_number(1);
    forged.mutable_frame()->set_color_format(v1::COLOR_FORMAT_RGBA8);
    v1::Envelope envelope;
    envelope.mutable_header()->PackFrom(forged);
    zmq::context_t context{1};
    // Garbage and the forged image from a socket that `credentials` sets
    // up, then the image once more from one with no credentials at all.
    const auto strangers = [&](const std::string& endpoint,
                               const std::function<void(zmq::socket_t&)>& credentials) {
        zmq::socket_t push{context, zmq::socket_type::push};
        push.set(zmq::sockopt::linger, 1000);
        credentials(push);
        push.connect(endpoint);
        push.send(zmq::str_buffer("\xff\xfe not an envelope"));
        push.send(zmq::buffer(envelope.SerializeAsString()));
        zmq::socket_t null{context, zmq::socket_type::push};
        null.set(zmq::sockopt::linger, 1000);
        null.connect(endpoint);
        null.send(zmq::buffer(envelope.SerializeAsString()));
    };
    for (const auto& endpoint : {inboxes.back(), m[1].str()}) {
        strangers(endpoint, [](zmq::socket_t& push) {
            // Keys of its own, as a stranger or another session's peer has.
            const auto own = transport::make_curve_keys();
            push.set(zmq::sockopt::curve_serverkey, transport::make_curve_keys().public_key);
            push.set(zmq::sockopt::curve_publickey, own.public_key);
            push.set(zmq::sockopt::curve_secretkey, own.secret_key);
        });
    }
    for (const auto& endpoint : local) {
        strangers(endpoint, [](zmq::socket_t& push) {
            // A render client's user name (its public key is no secret)
            // with a password of its own.
            push.set(zmq::sockopt::plain_username, transport::make_curve_keys().public_key);
            push.set(zmq::sockopt::plain_password, std::string("guessed"));
        });
    }
    // The session renders on, on demand: its next frame is its own.
    const auto more = alpha->send("POST", "/v1/sessions/" + id + "/frames", R"({"count":1})");
    ASSERT_EQ(more.status, 200) << more.body;
    const auto next =
        alpha->send("GET", "/v1/sessions/" + id + "/frame.png?after=0&timeout_ms=20000");
    EXPECT_EQ(next.status, 200) << next.body;
    EXPECT_EQ(header(next, "Tessera-Frame"), "1");
    // Nothing of the strangers' came in: no message was even looked at.
    const auto after = server_->log().substr(before);
    EXPECT_EQ(after.find("dropped a message"), std::string::npos) << after;
    EXPECT_EQ(after.find("final image of frame 1,"), std::string::npos) << after;
    EXPECT_EQ(alpha->send("DELETE", "/v1/sessions/" + id).status, 200);
}

TEST_F(Hostile, MetricsNeedTheAdminOrTheMetricsToken) {
    EXPECT_EQ(client("")->send("GET", "/metrics").status, 401);
    EXPECT_EQ(client("tsk_not_a_key")->send("GET", "/metrics").status, 401);
    const auto tenant = client(alpha_key_)->send("GET", "/metrics");
    EXPECT_EQ(tenant.status, 403) << tenant.body;
    EXPECT_EQ(client(admin_token)->send("GET", "/metrics").status, 200);
    auto scraper = client(metrics_token);
    EXPECT_EQ(scraper->send("GET", "/metrics").status, 200);
    // The metrics token opens nothing else.
    EXPECT_EQ(scraper->send("GET", "/v1/sessions").status, 401);
    EXPECT_EQ(scraper->send("GET", "/v1/nodes").status, 401);
}

TEST_F(Hostile, AnAccessTokenInTheQueryIsTakenOnlyByTheStreams) {
    auto bare = client("");
    const auto listed = bare->send("GET", "/v1/sessions?access_token=" + alpha_key_);
    EXPECT_EQ(listed.status, 400) << listed.body;
    EXPECT_THAT(message_of(listed), HasSubstr("access_token: taken only by the stream routes"));
    const auto frame = bare->send("GET", "/v1/sessions/s1/frame.png?access_token=" + alpha_key_);
    EXPECT_EQ(frame.status, 400) << frame.body;
    // The streams still take it, as a browser has no other way: a session
    // that does not exist is the stream route's own answer.
    EXPECT_EQ(bare->send("GET", "/v1/sessions/s999/stream.mjpeg?access_token=" + alpha_key_).status,
              404);
}

TEST_F(Hostile, NodesShowAnApplicationNoSessionOfAnother) {
    auto alpha = client(alpha_key_);
    const auto made = alpha->send(
        "POST", "/v1/sessions", R"({"config":"1-window","scene":"sphere","width":32,"height":32})");
    ASSERT_EQ(made.status, 201) << made.body;
    const std::string id = json::parse(made.body)["id"];
    const auto holders = [](HttpClient& as) {
        std::vector<std::pair<std::string, std::string>> out;  // state, holder
        const auto nodes = json::parse(as.send("GET", "/v1/nodes").body);
        for (const auto& node : nodes["nodes"]) {
            for (const auto& pipe : node["pipes"]) out.emplace_back(pipe["state"], pipe["holder"]);
        }
        return out;
    };
    auto beta = client(beta_key_);
    const auto seen_by_beta = holders(*beta);
    EXPECT_THAT(seen_by_beta, ::testing::Contains(std::pair<std::string, std::string>("busy", "")));
    for (const auto& [state, holder] : seen_by_beta) EXPECT_NE(holder, id);
    EXPECT_THAT(holders(*alpha),
                ::testing::Contains(std::pair<std::string, std::string>("busy", id)));
    EXPECT_EQ(alpha->send("DELETE", "/v1/sessions/" + id).status, 200);
}

TEST_F(Hostile, LocalAgentsInheritNoDescriptorOfTheServer) {
    const auto agents = children_of(server_->pid());
    ASSERT_EQ(agents.size(), 2u);
    const auto server_sockets = sockets_of(server_->pid());
    ASSERT_FALSE(server_sockets.empty());
    for (const pid_t agent : agents) {
        for (const auto& socket : sockets_of(agent)) {
            EXPECT_EQ(server_sockets.count(socket), 0u)
                << "agent " << agent << " holds the server's " << socket;
        }
    }
}

TEST_F(Hostile, TheStateAndTheTokensAreTheServersUserAlone) {
    const auto mode = [](const fs::path& path) {
        struct stat st {};
        EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
        return st.st_mode & 0777;
    };
    EXPECT_EQ(mode(*folder_ / "state"), 0700u);
    EXPECT_EQ(mode(*folder_ / "state" / "tessera.db"), 0600u);
}

}  // namespace
}  // namespace tessera::hostile
