#include "tessera/transport/shared_memory.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "transport_images.hpp"

namespace tessera::transport {
namespace {

namespace fs = std::filesystem;
using composite::ColorFormat;
using composite::Image;
using composite::PixelViewport;

const PixelViewport destination{0, 0, 160, 120};

// 160x120 color and depth: two planes of about 76800 bytes, above the
// default min_plane_bytes, each in a segment of 128 KiB (the power of two
// above it).
constexpr std::size_t segment_bytes = 128 << 10;
Image frame(std::uint32_t seed) {
    return testing::patch_image(destination, ColorFormat::rgba8, true, {0, 0, 160, 120}, seed);
}

FrameMessage encoded(const Image& image) {
    return encode_frame(image, composite::parse_codec_spec("raw"),
                        composite::parse_codec_spec("depth32+raw"));
}

Image decoded(const FrameMessage& message) {
    FrameExpectations expected;
    expected.destination = destination;
    expected.color_formats = {ColorFormat::rgba8};
    expected.depth = true;
    return decode_frame(message, expected);
}

// `message`, resolved by `reader`, decodes to `image` bit for bit.
void expect_arrives_as(SharedMemoryReader& reader, FrameMessage& message, const Image& image) {
    reader.resolve(message);
    EXPECT_FALSE(names_shared_memory(message));
    const Image out = decoded(message);
    EXPECT_EQ(out.color, image.color);
    EXPECT_EQ(out.depth, image.depth);
}

// The same header, without payloads: what a second receiver gets.
FrameMessage second_copy(const FrameMessage& message) {
    FrameMessage copy;
    copy.header = message.header;
    for (std::size_t i = 0; i < message.payloads.size(); ++i) copy.payloads.emplace_back();
    return copy;
}

std::string refusal(SharedMemoryReader& reader, FrameMessage message) {
    try {
        reader.resolve(message);
    } catch (const TransportError& e) {
        return e.what();
    }
    return "accepted";
}

// Each test's pools under a folder of its own, not /dev/shm, so that a
// test's sweep cannot meet another process's pools.
class SharedMemoryTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string pattern = (fs::temp_directory_path() / "shared-memory-test-XXXXXX").string();
        ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
        root = pattern;
    }
    void TearDown() override { fs::remove_all(root); }

    fs::path root;
};

TEST_F(SharedMemoryTest, PlanesGoThroughSegmentsAndDecodeAsSent) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const Image image = frame(1);
    FrameMessage message = sender.place(encoded(image), 1);

    ASSERT_EQ(message.payloads.size(), 2u);
    EXPECT_EQ(message.payloads[0].size(), 0u);
    EXPECT_EQ(message.payloads[1].size(), 0u);
    EXPECT_TRUE(names_shared_memory(message));
    EXPECT_EQ(sender.segments(), 2u);
    EXPECT_EQ(fs::path(message.header.color_plane().shared().path()).parent_path(),
              fs::path(sender.folder()));

    expect_arrives_as(reader, message, image);
}

TEST_F(SharedMemoryTest, ASegmentIsFilledAgainOnlyOnceItsReaderHasDoneWithIt) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const Image first = frame(1);
    const Image second = frame(2);
    {
        FrameMessage held = sender.place(encoded(first), 1);
        reader.resolve(held);
        // The first frame's parts are alive: the second gets segments of its own.
        FrameMessage next = sender.place(encoded(second), 1);
        EXPECT_EQ(sender.segments(), 4u);
        reader.resolve(next);
        EXPECT_EQ(decoded(held).color, first.color);
        EXPECT_EQ(decoded(next).color, second.color);
    }
    // Both given back: a third frame reuses them.
    FrameMessage third = sender.place(encoded(first), 1);
    EXPECT_EQ(sender.segments(), 4u);
    EXPECT_EQ(sender.bytes(), 4 * segment_bytes);
    reader.resolve(third);
    EXPECT_EQ(decoded(third).depth, first.depth);
}

TEST_F(SharedMemoryTest, ASegmentForTwoReadersWaitsForBoth) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader one;
    SharedMemoryReader other;
    const Image image = frame(3);
    FrameMessage a = sender.place(encoded(image), 2);
    FrameMessage b = second_copy(a);
    one.resolve(a);
    other.resolve(b);
    a = {};
    sender.place(encoded(image), 1);  // b still reads: new segments
    EXPECT_EQ(sender.segments(), 4u);
    EXPECT_EQ(decoded(b).color, image.color);
}

TEST_F(SharedMemoryTest, AReleasedMessageGivesItsSegmentsBack) {
    SharedMemoryPool sender("test", {}, root.string());
    FrameMessage lost = sender.place(encoded(frame(4)), 1);
    sender.release(lost);
    sender.place(encoded(frame(5)), 1);
    EXPECT_EQ(sender.segments(), 2u);
}

TEST_F(SharedMemoryTest, AClaimedSegmentIsNotClaimedAgainAndIsFilledOnAnyThread) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const Image first = frame(6);
    const Image second = frame(7);
    const FrameMessage one = encoded(first);
    const FrameMessage two = encoded(second);
    // Claimed, not filled: no reader holds the segments yet, and still the
    // next claim takes others.
    auto a = sender.claim(one);
    auto b = sender.claim(two);
    ASSERT_EQ(a.planes.size(), 2u);
    EXPECT_EQ(sender.segments(), 4u);
    EXPECT_NE(a.message.header.color_plane().shared().path(),
              b.message.header.color_plane().shared().path());
    FrameMessage filled_a;
    FrameMessage filled_b;
    std::thread filler_a([&] { filled_a = SharedMemoryPool::fill(one, std::move(a), 1); });
    std::thread filler_b([&] { filled_b = SharedMemoryPool::fill(two, std::move(b), 1); });
    filler_a.join();
    filler_b.join();
    expect_arrives_as(reader, filled_a, first);
    expect_arrives_as(reader, filled_b, second);
}

// `image`'s pixels written into segments `pool` lends, as a readback
// writes them, and the image that reads them there.
std::shared_ptr<const Image> written_into_loans(SharedMemoryPool& pool, const Image& image) {
    auto color = pool.lend(image.color.size());
    auto depth = pool.lend(image.depth.size() * sizeof(float));
    if (!color || !depth) return nullptr;
    std::memcpy(color->data, image.color.data(), image.color.size());
    std::memcpy(depth->data, image.depth.data(), image.depth.size() * sizeof(float));
    Image lent = image;
    lent.color = composite::ImageBuffer<std::uint8_t>::lend(color->data, image.color.size(),
                                                            std::move(color->hold));
    lent.depth = composite::ImageBuffer<float>::lend(reinterpret_cast<float*>(depth->data),
                                                     image.depth.size(), std::move(depth->hold));
    return std::make_shared<const Image>(std::move(lent));
}

// Raw planes of the image's own memory: what a render client sends of an
// image read into segments.
FrameMessage encoded(const std::shared_ptr<const Image>& image) {
    return encode_frame(image, composite::parse_codec_spec("raw"),
                        composite::parse_codec_spec("raw"));
}

TEST_F(SharedMemoryTest, PlanesWrittenIntoLentSegmentsArePublishedThereWithoutACopy) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const Image image = frame(11);
    auto lent = written_into_loans(sender, image);
    ASSERT_NE(lent, nullptr);
    EXPECT_EQ(sender.segments(), 2u);
    FrameMessage message = sender.place(encoded(lent), 1);
    EXPECT_EQ(sender.segments(), 2u) << "the planes were copied into other segments";
    EXPECT_EQ(message.header.color_plane().shared().offset(), 0u);
    // The image still reads the segments, and the receiver reads them too.
    expect_arrives_as(reader, message, image);
}

TEST_F(SharedMemoryTest, ALentSegmentIsNotGivenOutAgainWhileItsImageLives) {
    SharedMemoryLimits two_segments;
    two_segments.max_pool_bytes = 2 * segment_bytes;
    SharedMemoryPool sender("test", two_segments, root.string());
    SharedMemoryReader reader;
    const Image image = frame(11);
    auto lent = written_into_loans(sender, image);
    ASSERT_NE(lent, nullptr);
    {
        FrameMessage message = sender.place(encoded(lent), 1);
        expect_arrives_as(reader, message, image);
    }  // the receiver has done with the segments; the image still reads them
    EXPECT_FALSE(sender.lend(image.color.size())) << "a segment its image reads was lent again";
    const FrameMessage other = sender.place(encoded(frame(12)), 1);
    EXPECT_FALSE(names_shared_memory(other)) << "a segment its image reads was filled again";
    EXPECT_EQ(lent->color, image.color);
    lent.reset();
    EXPECT_TRUE(sender.lend(image.color.size()));
}

TEST_F(SharedMemoryTest, APlaneWrittenInPlaceFromARowOnStartsThereInItsSegment) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    // Drawn from row 30 up, over whole rows: the planes start 30 rows into
    // their segments.
    const Image image =
        testing::patch_image(destination, ColorFormat::rgba8, true, {0, 30, 160, 60}, 13);
    ASSERT_EQ(image.roi, (PixelViewport{0, 30, 160, 60}));
    auto lent = written_into_loans(sender, image);
    ASSERT_NE(lent, nullptr);
    FrameMessage message = sender.place(encoded(lent), 1);
    EXPECT_EQ(sender.segments(), 2u);
    EXPECT_EQ(message.header.color_plane().shared().offset(), 30u * 160 * 4);
    EXPECT_EQ(message.header.depth_plane().shared().offset(), 30u * 160 * 4);
    expect_arrives_as(reader, message, image);
}

// A box narrower than the frame, read into loans, goes as the whole rows
// it spans, where they lie: the pixels beside it hold the clear value, and
// cropping the box would copy it out of the segment and into another.
TEST_F(SharedMemoryTest, ABoxReadIntoLoansGoesAsTheWholeRowsItSpansWithoutACopy) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const Image image =
        testing::patch_image(destination, ColorFormat::rgba8, true, {40, 30, 50, 60}, 13);
    ASSERT_EQ(image.roi, (PixelViewport{40, 30, 50, 60}));
    auto lent = written_into_loans(sender, image);
    ASSERT_NE(lent, nullptr);
    FrameMessage message = sender.place(encoded(lent), 1);
    EXPECT_EQ(sender.segments(), 2u) << "the planes were copied into other segments";
    const auto& roi = message.header.roi();
    EXPECT_EQ(PixelViewport(roi.x(), roi.y(), roi.w(), roi.h()), (PixelViewport{0, 30, 160, 60}));
    EXPECT_EQ(message.header.color_plane().shared().offset(), 30u * 160 * 4);
    expect_arrives_as(reader, message, image);
    // Not lent, the box alone goes.
    const FrameMessage own =
        encode_frame(std::make_shared<const Image>(image), composite::parse_codec_spec("raw"),
                     composite::parse_codec_spec("raw"));
    EXPECT_EQ(own.header.roi().w(), 50);
}

TEST_F(SharedMemoryTest, AFillForNoReaderGivesItsClaimsUp) {
    SharedMemoryPool sender("test", {}, root.string());
    const FrameMessage message = encoded(frame(8));
    EXPECT_THROW(SharedMemoryPool::fill(message, sender.claim(message), 0), std::invalid_argument);
    sender.place(message, 1);
    EXPECT_EQ(sender.segments(), 2u);
}

TEST_F(SharedMemoryTest, SmallPlanesAndPlanesPastTheBoundStayInTheirPayload) {
    SharedMemoryLimits small_only;
    small_only.min_plane_bytes = 100000;
    SharedMemoryPool untouched("test", small_only, root.string());
    const Image image = frame(6);
    FrameMessage kept = untouched.place(encoded(image), 1);
    EXPECT_FALSE(names_shared_memory(kept));
    EXPECT_EQ(kept.payloads[0].size(), 76800u);
    EXPECT_EQ(untouched.segments(), 0u);

    SharedMemoryLimits one_segment;
    one_segment.max_pool_bytes = segment_bytes;
    SharedMemoryPool bounded("test", one_segment, root.string());
    FrameMessage half = bounded.place(encoded(image), 1);
    EXPECT_TRUE(half.header.color_plane().has_shared());
    EXPECT_FALSE(half.header.depth_plane().has_shared());
    EXPECT_EQ(half.payloads[1].size(), encoded(image).payloads[1].size());
    SharedMemoryReader reader;
    expect_arrives_as(reader, half, image);
}

TEST_F(SharedMemoryTest, SegmentsHeldPastTheBoundAreGivenUpWhenThePoolNeedsRoom) {
    // Room for one frame's two planes. The first frame's receiver never
    // reads it, as a receiver that died would not.
    SharedMemoryLimits one_frame;
    one_frame.max_pool_bytes = 2 * segment_bytes;
    one_frame.max_hold = std::chrono::hours(1);
    SharedMemoryPool patient("test", one_frame, root.string());
    const FrameMessage lost = patient.place(encoded(frame(9)), 1);
    const FrameMessage waiting = patient.place(encoded(frame(10)), 1);
    EXPECT_FALSE(names_shared_memory(waiting)) << "a held segment was taken within the bound";
    EXPECT_TRUE(fs::exists(lost.header.color_plane().shared().path()));

    one_frame.max_hold = std::chrono::milliseconds(0);
    SharedMemoryPool sender("test", one_frame, root.string());
    const FrameMessage gone = sender.place(encoded(frame(9)), 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const Image image = frame(10);
    FrameMessage next = sender.place(encoded(image), 1);
    EXPECT_TRUE(names_shared_memory(next));
    EXPECT_EQ(sender.segments(), 2u);
    EXPECT_EQ(sender.bytes(), 2 * segment_bytes);
    EXPECT_FALSE(fs::exists(gone.header.color_plane().shared().path()));
    EXPECT_FALSE(fs::exists(gone.header.depth_plane().shared().path()));
    SharedMemoryReader reader;
    expect_arrives_as(reader, next, image);
}

TEST_F(SharedMemoryTest, RefusesWhatIsNotAFillingOfAPrivateSegment) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader;
    const FrameMessage sent = sender.place(encoded(frame(7)), 1);

    FrameMessage elsewhere = second_copy(sent);
    elsewhere.header.mutable_color_plane()->mutable_shared()->set_path("/etc/passwd");
    EXPECT_NE(refusal(reader, std::move(elsewhere)).find("not a segment file"), std::string::npos);

    FrameMessage climbing = second_copy(sent);
    climbing.header.mutable_color_plane()->mutable_shared()->set_path(
        sender.folder() + "/../" + fs::path(sender.folder()).filename().string() + "/segment-1");
    EXPECT_NE(refusal(reader, std::move(climbing)).find("not a segment file"), std::string::npos);

    FrameMessage stale = second_copy(sent);
    stale.header.mutable_color_plane()->mutable_shared()->set_generation(
        sent.header.color_plane().shared().generation() + 1);
    EXPECT_NE(refusal(reader, std::move(stale)).find("filling"), std::string::npos);

    FrameMessage overlong = second_copy(sent);
    overlong.header.mutable_color_plane()->set_encoded_size(segment_bytes + 1);
    EXPECT_NE(refusal(reader, std::move(overlong)).find("bytes in shared memory"),
              std::string::npos);
    FrameMessage beyond = second_copy(sent);
    beyond.header.mutable_color_plane()->mutable_shared()->set_offset(segment_bytes - 76800 + 4);
    EXPECT_NE(refusal(reader, std::move(beyond)).find("from byte"), std::string::npos);

    FrameMessage with_bytes = second_copy(sent);
    with_bytes.payloads[0] = zmq::message_t(std::string(10, 'x'));
    EXPECT_NE(refusal(reader, std::move(with_bytes)).find("expected none"), std::string::npos);

    // Unresolved, a decoder refuses it too: it came over a link that has no
    // shared memory.
    try {
        decoded(sent);
        ADD_FAILURE() << "decoded a frame whose planes lie in shared memory";
    } catch (const TransportError& e) {
        EXPECT_NE(std::string(e.what()).find("names shared memory"), std::string::npos);
    }

    fs::permissions(sender.folder(), fs::perms::others_read | fs::perms::others_exec,
                    fs::perm_options::add);
    SharedMemoryReader fresh;
    EXPECT_NE(refusal(fresh, second_copy(sent)).find("not a private folder"), std::string::npos);
}

TEST_F(SharedMemoryTest, ReaderKeepsAtMostItsBoundOfMappings) {
    SharedMemoryPool sender("test", {}, root.string());
    SharedMemoryReader reader(1);
    const Image image = frame(8);
    // Two planes at once need two mappings.
    EXPECT_NE(refusal(reader, sender.place(encoded(image), 1)).find("mappings are in use"),
              std::string::npos);

    SharedMemoryLimits color_only;
    color_only.max_pool_bytes = segment_bytes;
    SharedMemoryPool one("test", color_only, root.string());
    for (int i = 0; i < 3; ++i) {
        // Each frame's mapping is free again once its parts are gone.
        FrameMessage message = one.place(encoded(image), 1);
        reader.resolve(message);
        EXPECT_EQ(decoded(message).color, image.color);
        EXPECT_EQ(reader.mapped(), 1u);
    }
}

TEST_F(SharedMemoryTest, APoolRemovesItsFolderAndThoseWhoseOwnerHasGone) {
    std::string folder;
    {
        SharedMemoryPool sender("test", {}, root.string());
        folder = sender.folder();
        sender.place(encoded(frame(9)), 1);
        EXPECT_TRUE(fs::exists(folder));
    }
    EXPECT_FALSE(fs::exists(folder));

    // A folder as a killed owner leaves it: nobody holds its lock.
    const fs::path left = root / "tessera-shm-test-left1";
    fs::create_directory(left);
    fs::permissions(left, fs::perms::owner_all, fs::perm_options::replace);
    std::ofstream(left / "owner").put('\0');
    std::ofstream(left / "segment-1").put('\0');
    const auto old = fs::file_time_type::clock::now() - std::chrono::minutes(5);
    fs::last_write_time(left, old);

    SharedMemoryPool alive("test", {}, root.string());
    fs::last_write_time(alive.folder(), old);
    SharedMemoryPool next("test", {}, root.string());
    EXPECT_FALSE(fs::exists(left));
    EXPECT_TRUE(fs::exists(alive.folder()));  // its owner holds the lock
}

}  // namespace
}  // namespace tessera::transport
