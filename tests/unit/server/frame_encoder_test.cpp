#include "tessera/server/frame_encoder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "tessera/composite/codec.hpp"
#include "tessera/server/frame_encoding.hpp"

namespace tessera::server {
namespace {

std::shared_ptr<transport::FrameMessage> frame_of(int w, int h, std::uint8_t shade) {
    auto image = composite::make_image({0, 0, w, h}, composite::ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < image.color.size(); ++i) {
        image.color[i] = static_cast<std::uint8_t>(shade + i % 4);
    }
    return std::make_shared<transport::FrameMessage>(transport::encode_frame(
        image, composite::parse_codec_spec("lz4"), composite::parse_codec_spec("raw")));
}

// What one job's `done` said, waited for as its caller would; nothing
// after 10 s, far beyond encoding a small image on a loaded machine.
struct Outcome {
    std::mutex mutex;
    std::condition_variable done;
    bool called = false;
    File file;
    std::string error;

    FrameEncoder::Done sink() {
        return [this](File f, const std::string& e) {
            std::lock_guard lock(mutex);
            file = std::move(f);
            error = e;
            called = true;
            done.notify_all();
        };
    }
    bool wait() {
        std::unique_lock lock(mutex);
        return done.wait_for(lock, std::chrono::seconds(10), [&] { return called; });
    }
};

TEST(FrameEncoder, MakesTheFileEncodeFileMakes) {
    FrameEncoder encoder(2, 8);
    const auto image = frame_of(32, 16, 10);
    Outcome outcome;
    ASSERT_TRUE(encoder.submit(image, FrameFormat{}, outcome.sink()));
    ASSERT_TRUE(outcome.wait());
    ASSERT_TRUE(outcome.file) << outcome.error;
    EXPECT_EQ(*outcome.file, *encode_file(image, FrameFormat{}));
    // The PNG signature.
    EXPECT_EQ(outcome.file->at(1), 'P');
}

TEST(FrameEncoder, AnImageThatMakesNoFileIsAnErrorNotACrash) {
    FrameEncoder encoder(1, 8);
    // Float color: no file format here takes it.
    const auto image = composite::make_image({0, 0, 8, 8}, composite::ColorFormat::rgba32f, false);
    const auto broken = std::make_shared<const transport::FrameMessage>(transport::encode_frame(
        image, composite::parse_codec_spec("raw"), composite::parse_codec_spec("raw")));
    Outcome outcome;
    ASSERT_TRUE(encoder.submit(broken, FrameFormat{}, outcome.sink()));
    ASSERT_TRUE(outcome.wait());
    EXPECT_FALSE(outcome.file);
    EXPECT_FALSE(outcome.error.empty());
}

TEST(FrameEncoder, RefusesJobsBeyondItsBound) {
    // No thread: nothing is taken, so the bound is all that decides.
    FrameEncoder encoder(0, 2);
    const auto image = frame_of(4, 4, 0);
    const auto ignore = [](File, const std::string&) {};
    EXPECT_TRUE(encoder.submit(image, FrameFormat{}, ignore));
    EXPECT_TRUE(encoder.submit(image, FrameFormat{}, ignore));
    EXPECT_FALSE(encoder.submit(image, FrameFormat{}, ignore));
}

TEST(FrameFormat, TextNamesTheFormatTheQualityAndTheHalf) {
    EXPECT_EQ(FrameFormat{}.text(), "png");
    EXPECT_EQ((FrameFormat{true, 60, false}).text(), "jpeg:60");
    EXPECT_EQ((FrameFormat{true, 60, true}).text(), "jpeg:60/2");
    EXPECT_EQ((FrameFormat{false, 90, true}).text(), "png/2");
    EXPECT_EQ(FrameFormat::parse("jpeg:60/2"), (FrameFormat{true, 60, true}));
    EXPECT_THROW(FrameFormat::parse("jpeg:0"), std::invalid_argument);
    EXPECT_THROW(FrameFormat::parse("gif"), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::server
