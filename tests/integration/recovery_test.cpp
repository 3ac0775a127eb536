// Sessions through a lost agent, end to end: a real server and real
// agents, one of them killed (SIGKILL) while it renders part of a session.
// Under the replace policy (the default) the session is placed again on a
// free pipe and its frames go on, the same image as before the fault;
// without a free pipe, or under the degrade policy, it goes on without the
// lost nodes, the others drawing their part; where they cannot, or under
// the fail policy, it fails saying why; the other sessions go on either
// way.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "process.hpp"
#include "recovery_client.hpp"
#include "session_client.hpp"
#include "tessera/v1/service.pb.h"
#include "tessera/v1/session.pb.h"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(Recovery, LostAgentIsReplacedByAFreeOneAndTheFramesGoOnAsBefore) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a", "b", "c"});
    ASSERT_EQ(running.size(), 3u);
    // Placement takes agents in registration order: 2D-2 gets two of them,
    // the third stays free.
    const std::string id = submit(server, folder, "2D-2.eqc", "sphere.json");
    ASSERT_FALSE(id.empty());
    const Pixels before = read_png(fetch(server, folder, id, "before"));
    ASSERT_EQ(before.width, 320);
    EXPECT_EQ(session_info(server, id).session.on_lost_agent(), v1::LOST_AGENT_POLICY_REPLACE)
        << "replace is the default";

    const std::string victim = holder_of(server, id);
    ASSERT_FALSE(victim.empty());
    running[std::size_t(victim[0] - 'a')]->signal(SIGKILL);

    const auto info = resumed(server, id);
    ASSERT_EQ(info.state(), "running") << info.error();
    ASSERT_EQ(info.events_size(), 3) << info.DebugString();
    EXPECT_EQ(info.events(0).kind(), v1::SESSION_EVENT_KIND_AGENT_LOST);
    EXPECT_EQ(info.events(0).node(), victim);
    EXPECT_THAT(info.events(0).detail(), HasSubstr("lost"));
    EXPECT_EQ(info.events(1).kind(), v1::SESSION_EVENT_KIND_REPLACED);
    EXPECT_EQ(info.events(1).node(), victim);
    EXPECT_EQ(info.events(2).kind(), v1::SESSION_EVENT_KIND_RESUMED);
    // Frame 0 was done before the fault: the next one issued is frame 1.
    EXPECT_EQ(info.events(1).frame(), 1u);
    EXPECT_EQ(holder_of(server, id).empty(), false);
    const auto listed = api<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        if (node.name() == victim) continue;
        EXPECT_EQ(node.pipes(0).holder(), id) << node.name() << ": the survivor and the free one";
    }

    // `tessera sessions` tells it too.
    ASSERT_EQ(run(tessera_command(server, {"sessions"}), folder, "sessions"), 0);
    EXPECT_THAT(read_text(folder / "sessions.out"), HasSubstr("agent_lost  frame 1  " + victim));
    EXPECT_THAT(read_text(folder / "sessions.out"), HasSubstr("resumed  frame 1"));

    // The next frame has the number after the last one shown, and the
    // same decomposition of the same scene draws the same image.
    const Pixels after = next_frame(server, folder, id);
    EXPECT_TRUE(after.rgba == before.rgba) << "PSNR " << psnr(after, before) << " dB";
}

TEST(Recovery, LostAgentWithoutAFreePipeDegradesItsSessionToTheSameImageAndOtherSessionsGoOn) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a", "b", "c"});
    ASSERT_EQ(running.size(), 3u);
    // 2D-2 gets two agents, 1-window the third: no pipe is left free.
    const std::string id = submit(server, folder, "2D-2.eqc", "sphere.json");
    const Pixels before = read_png(fetch(server, folder, id, "before"));
    const std::string survivor = submit(server, folder, "1-window.eqc", "sphere.json");
    fetch(server, folder, survivor, "survivor");

    const std::string victim = holder_of(server, id);
    ASSERT_FALSE(victim.empty());
    running[std::size_t(victim[0] - 'a')]->signal(SIGKILL);

    const auto info = resumed(server, id);
    ASSERT_EQ(info.state(), "running") << info.error();
    ASSERT_EQ(info.events_size(), 3) << info.DebugString();
    EXPECT_EQ(info.events(0).kind(), v1::SESSION_EVENT_KIND_AGENT_LOST);
    EXPECT_EQ(info.events(1).kind(), v1::SESSION_EVENT_KIND_DEGRADED);
    EXPECT_EQ(info.events(1).node(), victim);
    // The one child left draws the whole window.
    EXPECT_THAT(info.events(1).detail(), HasSubstr("the 1 children left draw viewports [0 0 1 1]"));
    EXPECT_EQ(info.events(2).kind(), v1::SESSION_EVENT_KIND_RESUMED);
    EXPECT_EQ(info.events(1).frame(), 1u);
    ASSERT_EQ(run(tessera_command(server, {"sessions"}), folder, "sessions"), 0);
    EXPECT_THAT(read_text(folder / "sessions.out"), HasSubstr("degraded  frame 1  " + victim));

    // One window draws what two did, the next frame number: the image of
    // one window, bit for bit.
    const Pixels after = next_frame(server, folder, id);
    const Pixels one_window = read_png(render_in_place(folder, "1-window.eqc", "sphere.json"));
    EXPECT_TRUE(after.rgba == one_window.rgba) << "PSNR " << psnr(after, one_window) << " dB";
    // Two tiles' frusta differ from the whole window's in their last bits:
    // one color value of the picture before is a level off.
    EXPECT_GT(psnr(after, before), 90.);
    render_one_more(server, survivor);
    EXPECT_THAT(frame_after(server, folder, survivor, 0, "survivor-after"), HasSubstr("frame 1 "));
}

TEST(Recovery, UnderTheDegradePolicyALostDestinationMovesAndTheDataRangesAreSharedOut) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    // Placement takes agents in registration order: node1, which holds
    // the destination channel, goes to a, which registers first; one of
    // the others stays free.
    auto running = agents(server, folder, {"a"});
    for (auto& agent : agents(server, folder, {"b", "c", "d"})) running.push_back(std::move(agent));
    ASSERT_EQ(running.size(), 4u);
    const std::string id =
        submit(server, folder, "DB-3-ds.eqc", "sphere.json", {"--on-lost-agent", "degrade"});
    ASSERT_FALSE(id.empty());
    const Pixels before = read_png(fetch(server, folder, id, "before"));
    EXPECT_EQ(session_info(server, id).session.on_lost_agent(), v1::LOST_AGENT_POLICY_DEGRADE);
    EXPECT_THAT(session_info(server, id).session.config_text(), HasSubstr("\"node1\""));
    running[0]->signal(SIGKILL);

    const auto info = resumed(server, id);
    ASSERT_EQ(info.state(), "running") << info.error();
    ASSERT_EQ(info.events_size(), 3) << info.DebugString();
    EXPECT_EQ(info.events(1).kind(), v1::SESSION_EVENT_KIND_DEGRADED);
    EXPECT_EQ(info.events(1).node(), "a");
    EXPECT_THAT(info.events(1).detail(), HasSubstr("ranges [0 0.5], [0.5 1]"));
    EXPECT_THAT(info.events(1).detail(),
                HasSubstr("moved from channel \"channel1\" of lost node node1 to channel "
                          "\"channel2\""));
    // Degraded, not replaced: two of the three alive agents run it, one
    // stays free.
    int holders = 0;
    const auto listed = api<v1::ListNodesResponse>(server, "GET", "/v1/nodes");
    for (const auto& node : listed.nodes()) {
        holders += node.pipes(0).holder() == id;
    }
    EXPECT_EQ(holders, 2);
    // The config it runs now, as the API shows it: without the lost node.
    EXPECT_THAT(info.config_text(), Not(HasSubstr("\"node1\"")));
    EXPECT_THAT(info.config_text(), HasSubstr("\"channel2\""));

    // Two ranges composite to the image that three did.
    const Pixels after = next_frame(server, folder, id);
    EXPECT_TRUE(after.rgba == before.rgba) << "PSNR " << psnr(after, before) << " dB";
}

TEST(Recovery, ALostAgentWhosePartCannotBeDrawnByOthersFailsItsSessionSayingWhy) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a", "b"});
    ASSERT_EQ(running.size(), 2u);
    // eye.eqc: each node draws one eye, which no other channel draws.
    const std::string id = submit(server, folder, "eye.eqc", "sphere.json");
    ASSERT_FALSE(id.empty());
    fetch(server, folder, id, "before");
    running[1]->signal(SIGKILL);

    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.state() == "failed"; },
                           milliseconds(20000)))
        << server.log();
    const auto failed = session_info(server, id).session;
    EXPECT_THAT(failed.error(), HasSubstr("agent 'b'"));
    EXPECT_THAT(failed.error(), HasSubstr("no free pipe to place it again"));
    EXPECT_THAT(failed.error(), HasSubstr("cannot go on without the agent's nodes: compound 0."));
    EXPECT_THAT(failed.error(), HasSubstr("is lost and has neither a range nor a viewport"));
    EXPECT_EQ(holder_of(server, id), "") << "its pipes are freed";
    // A frame of the failed session is refused with the reason.
    EXPECT_EQ(run(tessera_command(server, {"frame", id, "-o", (folder / "never.png").string(),
                                           "--after", "0", "--timeout-ms", "2000"}),
                  folder, "never"),
              1);
    EXPECT_THAT(read_text(folder / "never.err"), HasSubstr("lost"));
}

// Every session's render client is a process of its own, a child of its
// agent: a crash in one (SIGSEGV, as a fault in a scene's pipeline or a
// driver ends it) ends that session's part only. The agent says so and the
// session's policy applies: placed again, here on the same agent, whose
// pipe is free again; the other session on the agent never notices.
TEST(Recovery, ACrashedRenderClientEndsItsOwnSessionsPartOnlyAndIsPlacedAgain) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto agent = join(server, folder, "a", 2);
    ASSERT_TRUE(wait_until([&] { return alive(server) == 1; }, startup)) << server.log();
    const std::string first = submit(server, folder, "1-window.eqc", "sphere.json");
    const Pixels before = read_png(fetch(server, folder, first, "first"));
    const std::string second = submit(server, folder, "1-window.eqc", "sphere.json");
    fetch(server, folder, second, "second");
    // One render client process per session, and a spare a pipe started
    // ahead (once the sessions' render clients are ready); the agent takes
    // the oldest spare, so the oldest process is the first session's.
    std::vector<pid_t> clients;
    ASSERT_TRUE(wait_until(
        [&] {
            clients = children_of(agent->pid());
            return clients.size() == 4;
        },
        startup))
        << clients.size() << " render client processes";
    ASSERT_EQ(kill(clients.front(), SIGSEGV), 0);

    const auto info = resumed(server, first);
    ASSERT_EQ(info.state(), "running") << info.error();
    ASSERT_EQ(info.events_size(), 3) << info.DebugString();
    EXPECT_EQ(info.events(0).kind(), v1::SESSION_EVENT_KIND_CRASHED);
    EXPECT_EQ(info.events(0).node(), "a");
    EXPECT_THAT(info.events(0).detail(), HasSubstr("killed by signal 11 (Segmentation fault)"));
    EXPECT_EQ(info.events(1).kind(), v1::SESSION_EVENT_KIND_REPLACED);
    EXPECT_EQ(info.events(2).kind(), v1::SESSION_EVENT_KIND_RESUMED);
    EXPECT_FALSE(agent->wait_for_exit(milliseconds(0))) << "the agent lives on";
    EXPECT_EQ(alive(server), 1);
    EXPECT_EQ(session_info(server, second).session.events_size(), 0)
        << "the other session on the agent never noticed";
    render_one_more(server, second);
    EXPECT_THAT(frame_after(server, folder, second, 0, "second-after"), HasSubstr("frame 1 "));
    const Pixels after = next_frame(server, folder, first);
    EXPECT_TRUE(after.rgba == before.rgba) << "PSNR " << psnr(after, before) << " dB";
}

// A fault that comes back each time the render client starts (a scene that
// crashes its pipeline) is not placed again for ever.
TEST(Recovery, ARenderClientThatKeepsCrashingFailsItsSessionAtTheThirdCrash) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto agent = join(server, folder, "a");
    ASSERT_TRUE(wait_until([&] { return alive(server) == 1; }, startup)) << server.log();
    const std::string id = submit(server, folder, "1-window.eqc", "sphere.json");
    fetch(server, folder, id, "before");
    for (int crash = 1; crash <= 3; ++crash) {
        std::vector<pid_t> clients;
        ASSERT_TRUE(wait_until(
            [&] {
                clients = children_of(agent->pid());
                // Its render client and the spare.
                return session_info(server, id).session.state() == "running" && clients.size() == 2;
            },
            milliseconds(20000)))
            << "crash " << crash << "\n"
            << server.log();
        ASSERT_EQ(kill(clients.front(), SIGSEGV), 0);
        ASSERT_TRUE(wait_until(
            [&] {
                const auto ks = kinds(session_info(server, id).session);
                return std::count(ks.begin(), ks.end(), v1::SESSION_EVENT_KIND_CRASHED) == crash;
            },
            milliseconds(20000)))
            << server.log();
    }
    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.state() == "failed"; },
                           milliseconds(20000)))
        << server.log();
    EXPECT_THAT(session_info(server, id).session.error(),
                HasSubstr("its render clients crashed or hung 3 times"));
    EXPECT_FALSE(agent->wait_for_exit(milliseconds(0))) << "the agent lives on";
}

// A render client that hangs (stopped, as a deadlock in a scene's pipeline
// would leave it) on an agent that still heartbeats: its frame is overdue
// past the frame timeout, and the session's render clients start again;
// the agent kills the hung one once its grace to stop ran out.
TEST(Recovery, AHungRenderClientIsStartedAgainOnceAFrameIsOverdue) {
    const auto folder = test_folder();
    auto flags = losing_agents_fast();
    // Far beyond a 320x256 frame of the sphere here, which takes tens of
    // milliseconds, so only the hang is overdue.
    flags.insert(flags.end(), {"--frame-timeout-ms", "2000"});
    TestServer server(folder, flags);
    const auto agent = join(server, folder, "a");
    ASSERT_TRUE(wait_until([&] { return alive(server) == 1; }, startup)) << server.log();
    const std::string id = submit(server, folder, "1-window.eqc", "sphere.json", {"--continuous"});
    const Pixels before = read_png(fetch(server, folder, id, "before"));
    const auto clients = children_of(agent->pid());
    ASSERT_EQ(clients.size(), 2u) << "its render client, and the spare";
    ASSERT_EQ(kill(clients.front(), SIGSTOP), 0);

    const auto info = resumed(server, id);
    ASSERT_EQ(info.state(), "running") << info.error();
    ASSERT_GE(info.events_size(), 3) << info.DebugString();
    EXPECT_EQ(info.events(0).kind(), v1::SESSION_EVENT_KIND_FRAME_TIMED_OUT);
    EXPECT_EQ(info.events(0).node(), "a");
    EXPECT_THAT(info.events(0).detail(),
                HasSubstr("no report within 2000 ms from the render client(s) on 'a'"));
    EXPECT_EQ(info.events(1).kind(), v1::SESSION_EVENT_KIND_REPLACED);
    EXPECT_FALSE(agent->wait_for_exit(milliseconds(0))) << "the agent lives on";
    EXPECT_TRUE(wait_until([&] { return kill(clients.front(), 0) != 0; }, milliseconds(15000)))
        << "the hung render client is killed past its grace";
    const auto last = session_info(server, id).session.events(2).frame();
    EXPECT_THAT(frame_after(server, folder, id, int(last) - 1, "after"), HasSubstr("frame "));
    const Pixels after = read_png(folder / "after.png");
    EXPECT_TRUE(after.rgba == before.rgba) << "PSNR " << psnr(after, before) << " dB";
}

TEST(Recovery, UnderTheFailPolicyALostAgentFailsItsSessionThoughAPipeIsFree) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a", "b", "c"});
    ASSERT_EQ(running.size(), 3u);
    const std::string id =
        submit(server, folder, "2D-2.eqc", "sphere.json", {"--on-lost-agent", "fail"});
    ASSERT_FALSE(id.empty());
    fetch(server, folder, id, "before");
    EXPECT_EQ(session_info(server, id).session.on_lost_agent(), v1::LOST_AGENT_POLICY_FAIL);

    const std::string victim = holder_of(server, id);
    ASSERT_FALSE(victim.empty());
    running[std::size_t(victim[0] - 'a')]->signal(SIGKILL);

    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.state() == "failed"; },
                           milliseconds(20000)))
        << server.log();
    const auto failed = session_info(server, id).session;
    EXPECT_THAT(failed.error(), HasSubstr("agent '" + victim + "'"));
    EXPECT_THAT(failed.error(), ::testing::Not(HasSubstr("place")));
    ASSERT_EQ(failed.events_size(), 1);
    EXPECT_EQ(failed.events(0).kind(), v1::SESSION_EVENT_KIND_AGENT_LOST);
    EXPECT_EQ(holder_of(server, id), "") << "its pipes are freed";
}

// A policy the API does not know is refused naming the field; nothing is
// placed.
TEST(Recovery, UnknownPolicyIsRefusedNamingTheField) {
    const auto folder = test_folder();
    TestServer server(folder,
                      with_tokens({"--local-workers", "1", "--local-backend", "synthetic"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 1; }, startup)) << server.log();
    server::HttpClient client("127.0.0.1", server.port());
    client.set_bearer(admin_token);
    const auto response = client.send(
        "POST", "/v1/sessions", R"({"config": "1-window", "scene": "sphere", "on_lost_agent": 7})");
    EXPECT_EQ(response.status, 400) << response.body;
    EXPECT_THAT(response.body, HasSubstr("on_lost_agent"));
}

// Unset in the request, the policy is the config's: Equalizer's
// `robustness OFF` fails, the request's own policy wins over it.
TEST(Recovery, ConfigRobustnessOffMeansFailUnlessTheRequestSaysOtherwise) {
    const auto folder = test_folder();
    TestServer server(folder,
                      with_tokens({"--local-workers", "2", "--local-backend", "synthetic"}));
    ASSERT_TRUE(wait_until([&] { return alive(server) == 2; }, startup)) << server.log();
    std::string text = read_text(source / "configs" / "1-window.eqc");
    const std::string config = "    config\n    {\n";
    ASSERT_NE(text.find(config), std::string::npos);
    text.insert(text.find(config) + config.size(), "        attributes { robustness OFF }\n");
    v1::CreateSessionRequest request;
    request.set_config_text(text);
    request.set_scene("sphere");
    request.set_width(64);
    request.set_height(64);
    auto body = [&](v1::LostAgentPolicy policy) {
        request.set_on_lost_agent(policy);
        std::string json;
        EXPECT_TRUE(google::protobuf::util::MessageToJsonString(request, &json).ok());
        return json;
    };
    const auto by_config =
        api<v1::Session>(server, "POST", "/v1/sessions", body(v1::LOST_AGENT_POLICY_UNSPECIFIED));
    EXPECT_EQ(by_config.on_lost_agent(), v1::LOST_AGENT_POLICY_FAIL);
    const auto by_request =
        api<v1::Session>(server, "POST", "/v1/sessions", body(v1::LOST_AGENT_POLICY_REPLACE));
    EXPECT_EQ(by_request.on_lost_agent(), v1::LOST_AGENT_POLICY_REPLACE);
}

}  // namespace
}  // namespace tessera::integration
