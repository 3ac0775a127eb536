#include "tessera/server/control_server.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>
#include <zmq.hpp>

#include "tessera/server/api_error.hpp"
#include "tessera/server/frame_broker.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/transport/curve.hpp"

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string join_token = "control-server-test-join-token";

// Options of a server that agents join with the test's token.
ControlServerOptions test_options() {
    ControlServerOptions options;
    options.join_token = join_token;
    return options;
}

// The server's loop on its own thread, stopped and joined with the test.
class Serving {
public:
    explicit Serving(ControlServerOptions options) : server_(std::move(options)) {
        thread_ = std::thread([this] { server_.run([this] { return !stop_.load(); }); });
    }
    ~Serving() {
        stop_.store(true);
        thread_.join();
    }
    const std::string& endpoint() const { return server_.endpoint(); }
    ControlLink operator_link() const { return server_.operator_link(); }

private:
    ControlServer server_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

// A socket to the server, driven by hand: an agent's, with the keys of the
// join token, unless other keys are given; or the operator's, over the
// server's inproc link as the HTTP side speaks.
class Peer {
public:
    explicit Peer(const std::string& endpoint)
        : Peer(endpoint, transport::join_keys(join_token).agent,
               transport::join_keys(join_token).server.public_key) {}
    Peer(const std::string& endpoint, const transport::CurveKeys& own,
         const std::string& server_public_key)
        : own_(std::make_unique<zmq::context_t>(1)), socket_(*own_, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        transport::make_curve_client(socket_, own, server_public_key);
        socket_.connect(endpoint);
    }
    explicit Peer(const ControlLink& link) : socket_(*link.context, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        socket_.connect(link.endpoint);
    }
    void send(const std::string& bytes) { socket_.send(zmq::buffer(bytes)); }
    void send(const v1::AgentMessage& message) { send(encode(message)); }
    zmq::socket_t& socket() { return socket_; }

    // The server's answer; a failure after 5 s, far beyond a loopback round trip.
    v1::AgentMessage receive() {
        zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
        v1::AgentMessage message;
        if (zmq::poll(items, 1, milliseconds(5000)) == 0) {
            ADD_FAILURE() << "no answer within 5 s";
            return message;
        }
        zmq::message_t part;
        (void)socket_.recv(part);
        EXPECT_TRUE(message.ParseFromString(part.to_string()));
        return message;
    }

private:
    std::unique_ptr<zmq::context_t> own_;  // none for the operator's
    zmq::socket_t socket_;
};

// The server's agents, as its operator (the HTTP side) asks for them.
v1::StatusReply query_status(const Serving& serving) {
    Peer operator_peer(serving.operator_link());
    auto request = envelope();
    request.mutable_status_request();
    operator_peer.send(request);
    return operator_peer.receive().status_reply();
}

v1::AgentMessage registration(const std::string& name) {
    auto message = envelope();
    message.mutable_registration()->set_name(name);
    message.mutable_registration()->set_host("vm");
    message.mutable_registration()->add_pipes()->set_index(0);
    return message;
}

TEST(ControlServer, BindsAFreePortAndNamesIt) {
    ControlServer server(test_options());
    EXPECT_THAT(server.endpoint(), StartsWith("tcp://127.0.0.1:"));
    EXPECT_NE(server.endpoint(), "tcp://127.0.0.1:0");
}

TEST(ControlServer, BindFailureNamesTheEndpoint) {
    ControlServer first(test_options());
    auto options = test_options();
    options.endpoint = first.endpoint();
    try {
        ControlServer second(options);
        FAIL() << "bound a port that is taken";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("cannot bind '" + first.endpoint() + "'"));
    }
}

TEST(ControlServer, RegisterIsAnsweredWithTheIdAndHeartbeatInterval) {
    auto options = test_options();
    options.heartbeat_interval = milliseconds(250);
    Serving serving(options);
    Peer peer(serving.endpoint());
    peer.send(registration("a"));
    const auto answer = peer.receive();
    ASSERT_TRUE(answer.has_registered()) << answer.DebugString();
    EXPECT_EQ(answer.registered().agent_id(), "agent-1");
    EXPECT_EQ(answer.registered().heartbeat_interval_ms(), 250u);
    EXPECT_EQ(answer.protocol_version(), protocol_version);

    const auto status = query_status(serving);
    ASSERT_EQ(status.agents_size(), 1);
    EXPECT_EQ(status.agents(0).name(), "a");
    EXPECT_EQ(status.agents(0).state(), v1::AGENT_STATE_ALIVE);
}

TEST(ControlServer, InvalidRegistrationIsRefusedWithItsFault) {
    Serving serving(test_options());
    Peer peer(serving.endpoint());
    auto message = registration("a");
    message.mutable_registration()->clear_pipes();
    peer.send(message);
    const auto answer = peer.receive();
    EXPECT_EQ(answer.refused().code(), v1::REFUSAL_CODE_INVALID_REGISTRATION);
    EXPECT_THAT(answer.refused().reason(), HasSubstr("no pipes"));
}

TEST(ControlServer, HeartbeatOfAnUnknownAgentAsksForARegister) {
    Serving serving(test_options());
    Peer peer(serving.endpoint());
    auto heartbeat = envelope();
    heartbeat.mutable_heartbeat()->set_agent_id("agent-41");
    peer.send(heartbeat);
    const auto answer = peer.receive();
    EXPECT_EQ(answer.refused().code(), v1::REFUSAL_CODE_UNKNOWN_AGENT);
    EXPECT_THAT(answer.refused().reason(), HasSubstr("'agent-41'"));
}

TEST(ControlServer, RequestsNamingNoSessionAreRefusedAsNotFound) {
    Serving serving(test_options());
    // The operator's requests, as the HTTP side sends them.
    Peer peer(serving.operator_link());
    auto camera = envelope();
    camera.mutable_set_camera()->set_session_id("s7");
    camera.mutable_set_camera()->set_azimuth(10);
    peer.send(camera);
    auto answer = peer.receive();
    EXPECT_EQ(answer.refused().code(), v1::REFUSAL_CODE_NOT_FOUND);
    EXPECT_EQ(answer.refused().reason(), "no session 's7'");
    // Frames come from the broker the loop hands them to.
    try {
        FrameQuery query;
        query.session = "s7";
        (void)serving.operator_link().frames->wait(query, Caller{true, {}},
                                                   std::chrono::milliseconds(0));
        ADD_FAILURE() << "a frame of no session";
    } catch (const ApiError& e) {
        EXPECT_EQ(e.code(), ApiCode::not_found);
        EXPECT_STREQ(e.what(), "no session 's7'");
    }
}

TEST(ControlServer, SessionWithoutFreePipesIsRefusedAsPipesBusy) {
    Serving serving(test_options());
    // The operator's requests, as the HTTP side sends them.
    Peer peer(serving.operator_link());
    auto open = envelope();
    open.mutable_open_session()->set_config_name("1-window.eqc");
    open.mutable_open_session()->set_config_text(
        "server { config { appNode { pipe { window { channel { name \"c\" } } } } "
        "compound { channel \"c\" } } }");
    open.mutable_open_session()->set_scene_json(R"({"meshes":[{"shape":"sphere"}]})");
    peer.send(open);
    const auto answer = peer.receive();
    EXPECT_EQ(answer.refused().code(), v1::REFUSAL_CODE_PIPES_BUSY) << answer.refused().reason();
    EXPECT_THAT(answer.refused().reason(), HasSubstr("needs 1 pipe(s)"));
}

TEST(ControlServer, AnotherVersionIsRefusedWithTheReason) {
    Serving serving(test_options());
    Peer peer(serving.endpoint());
    auto message = registration("a");
    message.set_protocol_version(protocol_version + 1);
    peer.send(message);
    const auto answer = peer.receive();
    EXPECT_EQ(answer.refused().code(), v1::REFUSAL_CODE_PROTOCOL_VERSION);
    EXPECT_THAT(answer.refused().reason(), HasSubstr("this server speaks version 1"));
}

TEST(ControlServer, GarbageMultipartAndOversizedAreDroppedAndItKeepsServing) {
    auto options = test_options();
    options.max_message_bytes = 1024;
    Serving serving(options);
    Peer peer(serving.endpoint());
    peer.send("\x08\xff\xff garbage");
    peer.socket().send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
    peer.socket().send(zmq::str_buffer("b"));
    peer.send(std::string(4096, '\x01'));
    peer.send(registration("still-here"));
    const auto answer = peer.receive();
    EXPECT_TRUE(answer.has_registered()) << "the first answer is to the valid register";
}

TEST(ControlServer, SilentAgentIsLostAfterTheTimeout) {
    auto options = test_options();
    options.heartbeat_interval = milliseconds(50);
    options.heartbeat_timeout = milliseconds(200);
    Serving serving(options);
    Peer peer(serving.endpoint());
    peer.send(registration("quiet"));
    ASSERT_TRUE(peer.receive().has_registered());
    // Real time here: 200 ms of silence plus the loop's 100 ms expiry
    // period; polled for 5 s so that a loaded machine does not fail it.
    bool lost = false;
    for (int i = 0; i < 100 && !lost; ++i) {
        std::this_thread::sleep_for(milliseconds(50));
        const auto status = query_status(serving);
        lost = status.agents_size() == 1 && status.agents(0).state() == v1::AGENT_STATE_LOST;
    }
    EXPECT_TRUE(lost);
}

// No answer within this means none comes: a loopback round trip and a
// CURVE handshake take milliseconds.
bool answers_within(Peer& peer, milliseconds wait) {
    zmq::pollitem_t items[] = {{peer.socket().handle(), 0, ZMQ_POLLIN, 0}};
    return zmq::poll(items, 1, wait) > 0;
}

TEST(ControlServer, APeerWithoutTheJoinTokenIsNeverHeardNorListed) {
    Serving serving(test_options());
    // Keys of another token, and keys of none: the handshake fails.
    Peer stranger(serving.endpoint(), transport::join_keys("another token").agent,
                  transport::join_keys(join_token).server.public_key);
    stranger.send(registration("rogue"));
    Peer guesser(serving.endpoint(), transport::make_curve_keys(),
                 transport::join_keys(join_token).server.public_key);
    guesser.send(registration("rogue-2"));
    EXPECT_FALSE(answers_within(stranger, milliseconds(1000)));
    EXPECT_FALSE(answers_within(guesser, milliseconds(100)));
    EXPECT_EQ(query_status(serving).agents_size(), 0);
    // An agent with the token still joins.
    Peer agent(serving.endpoint());
    agent.send(registration("good"));
    EXPECT_TRUE(agent.receive().has_registered());
}

TEST(ControlServer, AnAgentIsNoOperatorAndTheOperatorNoAgent) {
    Serving serving(test_options());
    Peer agent(serving.endpoint());
    auto status = envelope();
    status.mutable_status_request();
    agent.send(status);
    auto create = envelope();
    create.mutable_create_application()->set_name("mine");
    agent.send(create);
    EXPECT_FALSE(answers_within(agent, milliseconds(1000)))
        << "an agent's request of the operator's was answered";
    Peer operator_peer(serving.operator_link());
    operator_peer.send(registration("posing"));
    EXPECT_FALSE(answers_within(operator_peer, milliseconds(500)));
    EXPECT_EQ(query_status(serving).agents_size(), 0);
}

TEST(ControlServer, WildcardEndpointsAreReachedOnLoopback) {
    EXPECT_EQ(connectable("tcp://0.0.0.0:5555"), "tcp://127.0.0.1:5555");
    EXPECT_EQ(connectable("tcp://*:5555"), "tcp://127.0.0.1:5555");
    EXPECT_EQ(connectable("tcp://10.0.0.2:5555"), "tcp://10.0.0.2:5555");
}

}  // namespace
}  // namespace tessera::server
