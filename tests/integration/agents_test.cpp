// tessera-server's inventory end to end: real server, real agents
// (`tessera-worker join`), the `tessera status` query, and the faults the
// server must survive.
#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <functional>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>
#include <zmq.hpp>

#include "process.hpp"
#include "session_client.hpp"
#include "tessera/server/http_client.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/v1/agent.pb.h"
#include "tessera/v1/service.pb.h"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;

std::unique_ptr<Process> join(const fs::path& folder, const std::string& endpoint,
                              const std::string& name, int pipes,
                              const std::string& token = join_token) {
    return std::make_unique<Process>(
        std::vector<std::string>{bin + "/tessera-worker", "join", endpoint, "--join-token", token,
                                 "--name", name, "--pipes", std::to_string(pipes)},
        folder / (name + ".out"), folder / (name + ".err"));
}

// The server's agents as /v1/nodes lists them, in the agent plane's terms.
v1::StatusReply status(const TestServer& server) {
    tessera::server::HttpClient client("127.0.0.1", server.port(), milliseconds(3000));
    client.set_bearer(admin_token);
    const auto response = client.send("GET", "/v1/nodes");
    v1::ListNodesResponse nodes;
    EXPECT_EQ(response.status, 200) << response.body;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(response.body, &nodes).ok())
        << response.body;
    v1::StatusReply reply;
    for (const auto& node : nodes.nodes()) {
        auto* agent = reply.add_agents();
        agent->set_agent_id(node.id());
        agent->set_name(node.name());
        agent->set_host(node.host());
        agent->set_state(node.state() == "alive" ? v1::AGENT_STATE_ALIVE : v1::AGENT_STATE_LOST);
        for (const auto& pipe : node.pipes()) {
            auto* p = agent->add_pipes();
            p->mutable_capability()->set_index(pipe.index());
            p->mutable_capability()->set_backend(pipe.backend() == "egl" ? v1::PIPE_BACKEND_EGL
                                                 : pipe.backend() == "osmesa"
                                                     ? v1::PIPE_BACKEND_OSMESA
                                                     : v1::PIPE_BACKEND_UNSPECIFIED);
            p->set_holder(pipe.holder());
        }
    }
    return reply;
}

const v1::AgentStatus* find(const v1::StatusReply& reply, const std::string& name) {
    for (const auto& agent : reply.agents()) {
        if (agent.name() == name) return &agent;
    }
    return nullptr;
}

bool in_state(const TestServer& server, const std::string& name, v1::AgentState state) {
    const auto reply = status(server);
    const auto* agent = find(reply, name);
    return agent && agent->state() == state;
}

}  // namespace

TEST(Agents, ServerWithLocalWorkersRegistersThemAll) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_FALSE(server.endpoint().empty());
    EXPECT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();
    const auto reply = status(server);
    for (const char* name : {"local-0", "local-1"}) {
        const auto* agent = find(reply, name);
        ASSERT_NE(agent, nullptr) << name;
        ASSERT_EQ(agent->pipes_size(), 1);
        EXPECT_EQ(agent->pipes(0).capability().backend(), v1::PIPE_BACKEND_EGL);
        EXPECT_TRUE(agent->pipes(0).holder().empty());
    }
}

TEST(Agents, WorkerJoinedByHandRegistersAndLeavesOnSigterm) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({}));
    ASSERT_FALSE(server.endpoint().empty());
    auto worker = join(folder, server.endpoint(), "by-hand", 2);
    ASSERT_TRUE(
        wait_until([&] { return in_state(server, "by-hand", v1::AGENT_STATE_ALIVE); }, startup))
        << server.log() << read_text(folder / "by-hand.err");
    EXPECT_EQ(find(status(server), "by-hand")->pipes_size(), 2);

    worker->signal(SIGTERM);
    const auto exit = worker->wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(exit) << "tessera-worker join did not stop on SIGTERM";
    EXPECT_TRUE(WIFEXITED(*exit) && WEXITSTATUS(*exit) == 0) << read_text(folder / "by-hand.err");
    // Its leave removes it: sooner than any heartbeat timeout.
    EXPECT_TRUE(wait_until([&] { return status(server).agents_size() == 0; }, milliseconds(2000)));
    EXPECT_THAT(server.log(), HasSubstr("'by-hand' (agent-1) left"));
}

TEST(Agents, KilledAgentIsLostWithinTheTimeoutWhileTheOtherStaysAlive) {
    const auto folder = test_folder();
    constexpr int timeout_ms = 1500;
    TestServer server(folder, with_tokens({"--heartbeat-interval-ms", "250",
                                           "--heartbeat-timeout-ms", std::to_string(timeout_ms)}));
    ASSERT_FALSE(server.endpoint().empty());
    auto victim = join(folder, server.endpoint(), "victim", 1);
    auto survivor = join(folder, server.endpoint(), "survivor", 1);
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();

    victim->signal(SIGKILL);
    victim->wait_for_exit(milliseconds(5000));
    // Lost after at most the timeout plus the server's 100 ms expiry period;
    // 3 s more leave room for the status queries on a loaded 2-core machine.
    EXPECT_TRUE(wait_until([&] { return in_state(server, "victim", v1::AGENT_STATE_LOST); },
                           milliseconds(timeout_ms + 3000)))
        << server.log();
    EXPECT_TRUE(in_state(server, "survivor", v1::AGENT_STATE_ALIVE));
    EXPECT_THAT(server.log(), HasSubstr("'victim' (agent-"));
    EXPECT_THAT(server.log(), HasSubstr("lost: no message for more than 1500 ms"));
}

TEST(Agents, DuplicateNameIsRefusedWhileAliveAndRebindsOnceLost) {
    const auto folder = test_folder();
    TestServer server(
        folder, with_tokens({"--heartbeat-interval-ms", "250", "--heartbeat-timeout-ms", "1500"}));
    ASSERT_FALSE(server.endpoint().empty());
    auto first = join(folder, server.endpoint(), "twin", 1);
    ASSERT_TRUE(
        wait_until([&] { return in_state(server, "twin", v1::AGENT_STATE_ALIVE); }, startup))
        << server.log();
    const std::string first_id = find(status(server), "twin")->agent_id();

    auto second = std::make_unique<Process>(
        std::vector<std::string>{bin + "/tessera-worker", "join", server.endpoint(), "--join-token",
                                 join_token, "--name", "twin", "--pipes", "3"},
        folder / "second.out", folder / "second.err");
    ASSERT_TRUE(wait_until(
        [&] { return server.log().find("register refused") != std::string::npos; }, startup));
    EXPECT_THAT(server.log(), HasSubstr("agent name 'twin' is taken by " + first_id));
    EXPECT_EQ(find(status(server), "twin")->pipes_size(), 1) << "the first one keeps it";

    // Once the first is lost, the second's retries take the name over.
    first->signal(SIGKILL);
    EXPECT_TRUE(wait_until(
        [&] {
            const auto reply = status(server);
            const auto* twin = find(reply, "twin");
            return twin && twin->state() == v1::AGENT_STATE_ALIVE && twin->pipes_size() == 3;
        },
        milliseconds(10000)))
        << server.log() << read_text(folder / "second.err");
    EXPECT_EQ(status(server).agents_size(), 1);
    EXPECT_THAT(server.log(), HasSubstr("'twin' was lost as " + first_id));
}

TEST(Agents, MalformedAndOversizedMessagesAreLoggedAndTheServerKeepsServing) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({}));
    ASSERT_FALSE(server.endpoint().empty());

    // A broken agent: it holds the join token, and sends what no agent should.
    zmq::context_t context{1};
    zmq::socket_t peer{context, zmq::socket_type::dealer};
    peer.set(zmq::sockopt::linger, 0);
    const auto keys = transport::join_keys(join_token);
    transport::make_curve_client(peer, keys.agent, keys.server.public_key);
    peer.connect(server.endpoint());
    peer.send(zmq::str_buffer("\xff\xfe garbage that is no protobuf"));
    peer.send(zmq::str_buffer("one"), zmq::send_flags::sndmore);
    peer.send(zmq::str_buffer("two"));
    peer.send(zmq::buffer(std::string(8 << 20, 'x')));
    v1::AgentMessage foreign;
    foreign.set_protocol_version(9);
    foreign.mutable_registration()->set_name("from-the-future");
    peer.send(zmq::buffer(foreign.SerializeAsString()));

    // The foreign version is answered with the reason.
    zmq::pollitem_t items[] = {{peer.handle(), 0, ZMQ_POLLIN, 0}};
    ASSERT_EQ(zmq::poll(items, 1, milliseconds(5000)), 1) << server.log();
    zmq::message_t answer;
    ASSERT_TRUE(peer.recv(answer));
    v1::AgentMessage refused;
    ASSERT_TRUE(refused.ParseFromString(answer.to_string()));
    EXPECT_EQ(refused.refused().code(), v1::REFUSAL_CODE_PROTOCOL_VERSION);
    EXPECT_THAT(refused.refused().reason(), HasSubstr("protocol version 9"));

    EXPECT_EQ(status(server).agents_size(), 0) << "the server still answers";
    const auto log = server.log();
    EXPECT_THAT(log, HasSubstr("malformed message: 30 bytes that are no tessera.v1.AgentMessage, "
                               "starting fffe20"));
    EXPECT_THAT(log, HasSubstr("malformed message: 2 parts (6 bytes), expected 1"));
    EXPECT_THAT(log, HasSubstr("oversized message: 8388608 bytes, expected at most 4194304"));
    EXPECT_THAT(log, HasSubstr("protocol version 9 is not spoken here"));
    EXPECT_EQ(server.wait_for_exit(milliseconds(0)), std::nullopt) << "still running";
}

TEST(Agents, ServerSigtermStopsItsLocalWorkers) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_FALSE(server.endpoint().empty());
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();
    const auto workers = children_of(server.pid());
    ASSERT_EQ(workers.size(), 2u);

    server.kill(SIGTERM);
    const auto exit = server.wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(exit) << "tessera-server did not stop on SIGTERM";
    EXPECT_TRUE(WIFEXITED(*exit) && WEXITSTATUS(*exit) == 0) << server.log();
    for (pid_t worker : workers) {
        // The server reaped them before it exited: no such process is left.
        EXPECT_NE(kill(worker, 0), 0) << "local worker " << worker << " outlived its server";
    }
    EXPECT_THAT(server.log(), HasSubstr("local worker local-0"));
    EXPECT_THAT(server.log(), HasSubstr("exited with status 0"));
}

TEST(Agents, AgentRegistersAgainWithARestartedServer) {
    const auto folder = test_folder();
    TestServer first(folder, with_tokens({}), "first");
    ASSERT_FALSE(first.endpoint().empty());
    auto worker = join(folder, first.endpoint(), "faithful", 1);
    ASSERT_TRUE(
        wait_until([&] { return in_state(first, "faithful", v1::AGENT_STATE_ALIVE); }, startup))
        << first.log();

    first.kill(SIGKILL);
    first.wait_for_exit(milliseconds(5000));
    TestServer second(folder, with_tokens({"--workers", first.endpoint()}), "second");
    ASSERT_EQ(second.endpoint(), first.endpoint()) << second.log();
    EXPECT_TRUE(wait_until([&] { return in_state(second, "faithful", v1::AGENT_STATE_ALIVE); },
                           milliseconds(10000)))
        << second.log() << read_text(folder / "faithful.err");
}

// `tessera status` as a user runs it: the table and the JSON.
TEST(Status, CommandPrintsAgentsAndPipes) {
    const auto folder = test_folder();
    TestServer server(folder, with_tokens({"--local-workers", "2"}));
    ASSERT_FALSE(server.endpoint().empty());
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();

    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    Process table({bin + "/tessera", "status", "--url", url, "--api-key", admin_token},
                  folder / "table.out", folder / "table.err");
    auto exit = table.wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(exit && WIFEXITED(*exit) && WEXITSTATUS(*exit) == 0)
        << read_text(folder / "table.err");
    const auto text = read_text(folder / "table.out");
    EXPECT_THAT(text, HasSubstr("2 node(s) at " + url));
    EXPECT_THAT(text, ::testing::ContainsRegex("local-0 +agent-[0-9]+ +host [^ ]+ +alive"));
    EXPECT_THAT(text, ::testing::ContainsRegex("local-1 +agent-[0-9]+ +host [^ ]+ +alive"));
    EXPECT_THAT(text, HasSubstr("  pipe 0 egl"));
    EXPECT_THAT(text, HasSubstr(" free"));

    Process json({bin + "/tessera", "status", "--url", url, "--api-key", admin_token, "--json"},
                 folder / "json.out", folder / "json.err");
    exit = json.wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(exit && WIFEXITED(*exit) && WEXITSTATUS(*exit) == 0)
        << read_text(folder / "json.err");
    v1::ListNodesResponse reply;
    ASSERT_TRUE(
        google::protobuf::util::JsonStringToMessage(read_text(folder / "json.out"), &reply).ok())
        << read_text(folder / "json.out");
    ASSERT_EQ(reply.nodes_size(), 2);
    EXPECT_EQ(reply.nodes(0).state(), "alive");
    EXPECT_EQ(reply.nodes(1).pipes_size(), 1);
}

TEST(Status, CommandNamesAServerThatDoesNotAnswer) {
    const auto folder = test_folder();
    // Port 1 of loopback: nothing listens there.
    Process status_command({bin + "/tessera", "status", "--url", "http://127.0.0.1:1", "--api-key",
                            admin_token, "--timeout-ms", "300"},
                           folder / "status.out", folder / "status.err");
    const auto exit = status_command.wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(exit);
    EXPECT_TRUE(WIFEXITED(*exit) && WEXITSTATUS(*exit) == 1);
    EXPECT_THAT(read_text(folder / "status.err"), HasSubstr("127.0.0.1:1"));
}

}  // namespace tessera::integration
