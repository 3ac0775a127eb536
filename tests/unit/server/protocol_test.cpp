#include "tessera/server/protocol.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tessera::server {
namespace {

using ::testing::HasSubstr;
namespace v1 = tessera::v1;

constexpr std::size_t limit = 64 * 1024;

v1::AgentMessage registration() {
    auto message = envelope();
    auto* body = message.mutable_registration();
    body->set_name("local-0");
    body->set_host("vm");
    auto* pipe = body->add_pipes();
    pipe->set_index(0);
    pipe->set_backend(v1::PIPE_BACKEND_OSMESA);
    pipe->set_gl_version("4.5");
    pipe->set_gl_renderer("llvmpipe");
    pipe->set_memory_bytes(1u << 30);
    return message;
}

TEST(Protocol, EncodedMessageDecodesToItself) {
    const auto message = registration();
    const auto decoded = decode(encode(message), limit);
    ASSERT_TRUE(std::holds_alternative<v1::AgentMessage>(decoded));
    EXPECT_EQ(std::get<v1::AgentMessage>(decoded).SerializeAsString(), encode(message));
}

TEST(Protocol, GarbageIsMalformed) {
    const auto decoded = decode("\xff\xff\xff\xff garbage", limit);
    ASSERT_TRUE(std::holds_alternative<std::string>(decoded));
    EXPECT_THAT(std::get<std::string>(decoded),
                HasSubstr("malformed message: 12 bytes that are no tessera.v1.AgentMessage"));
}

TEST(Protocol, MessageWithoutBodyIsMalformed) {
    const auto decoded = decode(encode(envelope()), limit);
    ASSERT_TRUE(std::holds_alternative<std::string>(decoded));
    EXPECT_THAT(std::get<std::string>(decoded), HasSubstr("with no body"));
}

TEST(Protocol, OversizedMessageIsRefusedBeforeParsing) {
    const auto decoded = decode(std::string(limit + 1, '\0'), limit);
    ASSERT_TRUE(std::holds_alternative<std::string>(decoded));
    EXPECT_EQ(std::get<std::string>(decoded),
              "oversized message: 65537 bytes, expected at most 65536");
}

TEST(Protocol, AnotherVersionIsNamedWithTheOneSpokenHere) {
    auto message = registration();
    EXPECT_EQ(version_error(message), "");
    message.set_protocol_version(protocol_version + 1);
    EXPECT_EQ(version_error(message),
              "protocol version 2 is not spoken here: this server speaks version 1");
    message.clear_protocol_version();
    EXPECT_THAT(version_error(message), HasSubstr("protocol version 0"));
}

TEST(Protocol, RegisterBecomesARegistration) {
    const auto result = to_registration(registration().registration());
    EXPECT_EQ(result.name, "local-0");
    EXPECT_EQ(result.host, "vm");
    ASSERT_EQ(result.pipes.size(), 1u);
    EXPECT_EQ(result.pipes[0], (PipeCapability{0, "osmesa", "4.5", "llvmpipe", 1u << 30}));
}

TEST(Protocol, PipeIndexBeyondIntIsKeptInvalid) {
    auto message = registration();
    message.mutable_registration()->mutable_pipes(0)->set_index(0x80000000u);
    const auto result = to_registration(message.registration());
    EXPECT_TRUE(registration_error(result).has_value());
}

TEST(Protocol, StatusListsAgentsPipesHoldersAndAge) {
    Inventory inventory(std::chrono::milliseconds(1000));
    const TimePoint t0{};
    const auto id =
        inventory.register_agent(to_registration(registration().registration()), "c", t0).agent_id;
    inventory.hold(id, 0, "session-1");
    inventory.register_agent(Registration{"quiet", "h2", {PipeCapability{0, "egl", {}, {}, 0}}},
                             "c2", t0);
    inventory.heartbeat(id, "c", t0 + std::chrono::milliseconds(900));
    inventory.expire(t0 + std::chrono::milliseconds(1500));
    const auto status = to_status(inventory.agents(), t0 + std::chrono::milliseconds(1500));
    ASSERT_EQ(status.agents_size(), 2);
    const auto& first = status.agents(0);
    EXPECT_EQ(first.name(), "local-0");
    EXPECT_EQ(first.agent_id(), id);
    EXPECT_EQ(first.state(), v1::AGENT_STATE_ALIVE);
    EXPECT_EQ(first.last_seen_ms_ago(), 600u);
    ASSERT_EQ(first.pipes_size(), 1);
    EXPECT_EQ(first.pipes(0).holder(), "session-1");
    EXPECT_EQ(first.pipes(0).capability().backend(), v1::PIPE_BACKEND_OSMESA);
    EXPECT_EQ(first.pipes(0).capability().gl_renderer(), "llvmpipe");
    EXPECT_EQ(status.agents(1).state(), v1::AGENT_STATE_LOST);
    EXPECT_EQ(status.agents(1).last_seen_ms_ago(), 1500u);
}

TEST(Protocol, PreviewShowsTheFirstBytesInHex) {
    EXPECT_EQ(preview("\x01\xab", 32), "01ab");
    EXPECT_EQ(preview("abcd", 2), "6162… (2 more bytes)");
}

}  // namespace
}  // namespace tessera::server
