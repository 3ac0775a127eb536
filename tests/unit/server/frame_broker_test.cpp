#include "tessera/server/frame_broker.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>

#include <future>
#include <thread>

#include "tessera/composite/codec.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

using std::chrono::milliseconds;
using testing::HasSubstr;

const Caller admin{true, {}};
const Caller app_a{false, "a1"};
const Caller app_b{false, "b2"};

std::shared_ptr<const transport::FrameMessage> frame_of(int w, int h) {
    auto image = composite::make_image({0, 0, w, h}, composite::ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < image.color.size(); ++i) {
        image.color[i] = static_cast<std::uint8_t>(i * 7);
    }
    return std::make_shared<const transport::FrameMessage>(transport::encode_frame(
        image, composite::parse_codec_spec("lz4"), composite::parse_codec_spec("raw")));
}

// The code and message of the ApiError `wait` throws.
std::pair<ApiCode, std::string> refusal(FrameBroker& broker, const FrameQuery& query,
                                        const Caller& caller, milliseconds timeout) {
    try {
        (void)broker.wait(query, caller, timeout);
    } catch (const ApiError& e) {
        return {e.code(), e.what()};
    }
    ADD_FAILURE() << "a frame, where a refusal was expected";
    return {ApiCode::internal, ""};
}

FrameQuery query_of(const std::string& session, std::optional<std::uint64_t> after = {},
                    FrameFormat format = {}) {
    return {session, 0, after, format};
}

TEST(FrameBroker, APublishedFrameIsAnsweredAsAFileOfTheFormatAsked) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    const auto image = frame_of(33, 16);
    broker.publish("s1", 0, 4, image);
    const auto png = broker.wait(query_of("s1"), app_a, milliseconds(0));
    EXPECT_EQ(png.frame, 4u);
    EXPECT_EQ(png.width, 33u);
    EXPECT_EQ(png.height, 16u);
    EXPECT_EQ(*png.file, *encode_file(image, FrameFormat{}));
    const FrameFormat half{true, 60, true};
    const auto jpeg = broker.wait(query_of("s1", {}, half), app_a, milliseconds(0));
    EXPECT_EQ(jpeg.width, 17u) << "a halved frame rounds up";
    EXPECT_EQ(jpeg.height, 8u);
    EXPECT_EQ(*jpeg.file, *encode_file(image, half));
}

TEST(FrameBroker, AFrameIsEncodedOnceHoweverManyAskForIt) {
    FrameBroker broker({2, 8});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 1, frame_of(64, 64));
    const auto first = broker.wait(query_of("s1"), app_a, milliseconds(0));
    const auto again = broker.wait(query_of("s1"), admin, milliseconds(0));
    EXPECT_EQ(first.file, again.file) << "the same file, kept with its frame";
    broker.publish("s1", 0, 2, frame_of(64, 64));
    const auto newer = broker.wait(query_of("s1"), app_a, milliseconds(0));
    EXPECT_EQ(newer.frame, 2u);
    EXPECT_NE(newer.file, first.file) << "a newer frame, a new file";
}

TEST(FrameBroker, AnOlderFrameThanTheOnePublishedIsIgnored) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 5, frame_of(8, 8));
    broker.publish("s1", 0, 3, frame_of(8, 8));
    EXPECT_EQ(broker.wait(query_of("s1"), app_a, milliseconds(0)).frame, 5u);
}

TEST(FrameBroker, ARequestForANewerFrameWaitsUntilOneIsPublished) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 1, frame_of(8, 8));
    auto waiting = std::async(std::launch::async, [&] {
        return broker.wait(query_of("s1", 1), app_a, milliseconds(10000));
    });
    // Not answered by frame 1, however long it waits for frame 2.
    EXPECT_EQ(waiting.wait_for(milliseconds(100)), std::future_status::timeout);
    broker.publish("s1", 0, 2, frame_of(8, 8));
    EXPECT_EQ(waiting.get().frame, 2u);
}

TEST(FrameBroker, AnotherApplicationsSessionIsNotFound) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 1, frame_of(8, 8));
    const auto [code, message] = refusal(broker, query_of("s1"), app_b, milliseconds(0));
    EXPECT_EQ(code, ApiCode::not_found);
    EXPECT_EQ(message, "no session 's1'") << "the same answer as for no session at all";
    EXPECT_EQ(refusal(broker, query_of("s9"), admin, milliseconds(0)).second, "no session 's9'");
}

TEST(FrameBroker, AWaitWithoutAFrameSaysWhetherTheSessionIsQueued) {
    FrameBroker broker({1, 8});
    broker.queued("s1", "a1");
    auto [code, message] = refusal(broker, query_of("s1"), app_a, milliseconds(20));
    EXPECT_EQ(code, ApiCode::deadline_exceeded);
    EXPECT_EQ(message, "session s1 is queued: no frame within 20 ms");
    broker.started("s1", "a1");
    broker.publish("s1", 0, 3, frame_of(8, 8));
    std::tie(code, message) = refusal(broker, query_of("s1", 3), app_a, milliseconds(20));
    EXPECT_EQ(code, ApiCode::deadline_exceeded);
    EXPECT_EQ(message, "session s1: no frame newer than 3 within 20 ms");
}

TEST(FrameBroker, AnEndedSessionEndsTheWaitsButKeepsItsFramesServed) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 1, frame_of(8, 8));
    auto waiting = std::async(std::launch::async, [&] {
        return refusal(broker, query_of("s1", 1), app_a, milliseconds(10000));
    });
    broker.ended("s1", "session s1 failed: agent lost");
    const auto [code, message] = waiting.get();
    EXPECT_EQ(code, ApiCode::failed_precondition);
    EXPECT_EQ(message, "session s1 failed: agent lost");
    EXPECT_EQ(broker.wait(query_of("s1"), app_a, milliseconds(0)).frame, 1u)
        << "its last frame, still there to see";
    broker.forget("s1");
    EXPECT_EQ(refusal(broker, query_of("s1"), app_a, milliseconds(0)).first, ApiCode::not_found);
}

TEST(FrameBroker, AFrameThatMakesNoFileIsAnInvalidRequest) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    const auto image = composite::make_image({0, 0, 8, 8}, composite::ColorFormat::rgba32f, false);
    broker.publish(
        "s1", 0, 1,
        std::make_shared<const transport::FrameMessage>(transport::encode_frame(
            image, composite::parse_codec_spec("raw"), composite::parse_codec_spec("raw"))));
    const auto [code, message] = refusal(broker, query_of("s1"), app_a, milliseconds(0));
    EXPECT_EQ(code, ApiCode::invalid_argument);
    EXPECT_THAT(message, HasSubstr("frame 1: "));
}

TEST(FrameBroker, AFullEncoderRefusesForAMoment) {
    FrameBroker broker({0, 0});
    broker.started("s1", "a1");
    broker.publish("s1", 0, 1, frame_of(8, 8));
    const auto [code, message] = refusal(broker, query_of("s1"), app_a, milliseconds(0));
    EXPECT_EQ(code, ApiCode::unavailable);
    EXPECT_THAT(message, HasSubstr("ask again"));
}

TEST(FrameBroker, ShutdownEndsEveryWait) {
    FrameBroker broker({1, 8});
    broker.started("s1", "a1");
    auto waiting = std::async(std::launch::async, [&] {
        return refusal(broker, query_of("s1"), app_a, milliseconds(30000));
    });
    EXPECT_EQ(waiting.wait_for(milliseconds(50)), std::future_status::timeout);
    broker.shutdown();
    EXPECT_EQ(waiting.get().first, ApiCode::unavailable);
    EXPECT_EQ(refusal(broker, query_of("s1"), app_a, milliseconds(0)).first, ApiCode::unavailable);
}

TEST(FrameBroker, TheNewestWordOfEachFeedIsKeptForTheControlLoop) {
    FrameBroker broker({1, 8});
    pollfd fd{broker.watch_fd(), POLLIN, 0};
    EXPECT_EQ(::poll(&fd, 1, 0), 0) << "nothing told yet";
    const FrameFormat still{true, 95, false};
    broker.watch({"s1", 0, still, 3, 7});
    broker.watch({"s1", 0, still, 2, 9});
    broker.watch({"s1", 0, FrameFormat{}, 1, {}});
    EXPECT_EQ(::poll(&fd, 1, 0), 1) << "readable while words wait";
    const auto told = broker.take_watches();
    ASSERT_EQ(told.size(), 2u) << "one word per feed: session and format";
    for (const auto& watch : told) {
        if (watch.format == still) {
            EXPECT_EQ(watch.viewers, 2u);
            EXPECT_EQ(watch.taken, 9u);
        } else {
            EXPECT_EQ(watch.viewers, 1u);
            EXPECT_FALSE(watch.taken);
        }
    }
    EXPECT_EQ(::poll(&fd, 1, 0), 0) << "taken: not readable again until told again";
    EXPECT_TRUE(broker.take_watches().empty());
}

}  // namespace
}  // namespace tessera::server
