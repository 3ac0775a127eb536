// Where a session's own policy cannot go on, the other one does before it
// fails: under `degrade`, a session that lost every node it had (its only
// one, here) cannot go on without them, and is placed again on a free pipe,
// the same image as before; only without a free pipe too does it fail,
// saying both.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <string>

#include "process.hpp"
#include "recovery_client.hpp"
#include "session_client.hpp"
#include "tessera/v1/service.pb.h"
#include "tessera/v1/session.pb.h"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

namespace v1 = tessera::v1;
using std::chrono::milliseconds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(RecoveryFallback, UnderTheDegradePolicyASessionThatLostAllItsNodesIsPlacedAgain) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a", "b"});
    ASSERT_EQ(running.size(), 2u);
    const std::string id =
        submit(server, folder, "1-window.eqc", "sphere.json", {"--on-lost-agent", "degrade"});
    ASSERT_FALSE(id.empty());
    const Pixels before = read_png(fetch(server, folder, id, "before"));
    const std::string victim = holder_of(server, id);
    ASSERT_FALSE(victim.empty());
    running[std::size_t(victim[0] - 'a')]->signal(SIGKILL);

    const auto info = resumed(server, id);
    ASSERT_EQ(info.state(), "running") << info.error();
    EXPECT_THAT(kinds(info),
                ElementsAre(v1::SESSION_EVENT_KIND_AGENT_LOST, v1::SESSION_EVENT_KIND_REPLACED,
                            v1::SESSION_EVENT_KIND_RESUMED));
    EXPECT_EQ(info.events(1).node(), victim);
    EXPECT_EQ(info.on_lost_agent(), v1::LOST_AGENT_POLICY_DEGRADE) << "the policy stays";
    const std::string survivor = victim == "a" ? "b" : "a";
    EXPECT_EQ(holder_of(server, id), survivor);
    const Pixels after = next_frame(server, folder, id);
    EXPECT_TRUE(after.rgba == before.rgba) << "PSNR " << psnr(after, before) << " dB";
}

TEST(RecoveryFallback, WithoutAFreePipeEitherTheSessionFailsSayingWhyNeitherWorks) {
    const auto folder = test_folder();
    TestServer server(folder, losing_agents_fast());
    const auto running = agents(server, folder, {"a"});
    ASSERT_EQ(running.size(), 1u);
    const std::string id =
        submit(server, folder, "1-window.eqc", "sphere.json", {"--on-lost-agent", "degrade"});
    ASSERT_FALSE(id.empty());
    fetch(server, folder, id, "before");
    running[0]->signal(SIGKILL);

    ASSERT_TRUE(wait_until([&] { return session_info(server, id).session.state() == "failed"; },
                           milliseconds(20000)))
        << server.log();
    const auto failed = session_info(server, id).session;
    EXPECT_THAT(failed.error(), HasSubstr("agent 'a'"));
    EXPECT_THAT(failed.error(), HasSubstr("cannot go on without the agent's nodes"));
    EXPECT_THAT(failed.error(), HasSubstr("no free pipe to place it again"));
}

}  // namespace
}  // namespace tessera::integration
