#include "tessera/transport/zmq_communicator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tessera/composite/binary_swap.hpp"
#include "tessera/composite/direct_send.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/schedule.hpp"
#include "tessera/composite/tile_assembly.hpp"
#include "transport_images.hpp"

namespace tessera::transport {
namespace {

using composite::CodecKind;
using composite::ColorFormat;
using composite::CompositeOp;
using composite::Image;
using composite::PixelViewport;
using composite::Schedule;

const PixelViewport viewport{0, 0, 97, 61};

ZmqCommunicatorOptions lossless_options(CompositeOp op) {
    ZmqCommunicatorOptions options;
    options.color = composite::parse_codec_spec("lz4");
    options.depth = composite::parse_codec_spec("depth32+lz4");
    options.expected.destination = viewport;
    // Binary swap carries rgba8 alpha halves as rgba16f.
    options.expected.color_formats = {ColorFormat::rgba8, ColorFormat::rgba16f};
    options.expected.depth = op == CompositeOp::depth;
    // Every image is sent within milliseconds of being waited for; the
    // bound only keeps a broken schedule from hanging the test.
    options.timeout = std::chrono::milliseconds(10000);
    return options;
}

// Runs `schedule` with one thread and one ZmqCommunicator per image, over
// TCP on loopback ports chosen when they bind; returns rank 0's result.
Image run_over_tcp(Schedule schedule, const std::vector<Image>& images, CompositeOp op) {
    const int n = static_cast<int>(images.size());
    zmq::context_t context;
    std::vector<std::unique_ptr<ZmqCommunicator>> communicators;
    std::vector<std::string> endpoints;
    for (int rank = 0; rank < n; ++rank) {
        communicators.push_back(std::make_unique<ZmqCommunicator>(
            context, rank, n, "tcp://127.0.0.1:*", lossless_options(op)));
        endpoints.push_back(communicators.back()->endpoint());
    }
    for (auto& communicator : communicators) communicator->connect(endpoints);
    Image result;
    std::vector<std::string> failures(static_cast<std::size_t>(n));
    {
        std::vector<std::jthread> threads;
        for (int rank = 0; rank < n; ++rank) {
            threads.emplace_back([&, rank] {
                try {
                    Image mine;
                    composite::composite_sort_last(schedule, *communicators[rank],
                                                   images[static_cast<std::size_t>(rank)], op,
                                                   mine);
                    if (rank == 0) result = std::move(mine);
                } catch (const std::exception& e) {
                    failures[static_cast<std::size_t>(rank)] = e.what();
                }
            });
        }
    }
    for (int rank = 0; rank < n; ++rank) {
        EXPECT_EQ(failures[static_cast<std::size_t>(rank)], "") << "rank " << rank;
        EXPECT_EQ(communicators[static_cast<std::size_t>(rank)]->refused(), 0u);
    }
    return result;
}

// Rendered-looking parts of one data set, every third blank (an empty
// region of interest), depth on 8 levels so that ties are common, and a
// NaN depth shared by two of them.
std::vector<Image> depth_images(int n) {
    std::vector<Image> images;
    for (int r = 0; r < n; ++r) {
        if (r % 3 == 2) {
            images.push_back(composite::make_image(viewport, ColorFormat::rgba8, true));
            continue;
        }
        const PixelViewport patch{3 * r, 2 * r, viewport.w - 5 * r, viewport.h - 4 * r};
        images.push_back(testing::patch_image(viewport, ColorFormat::rgba8, true, patch,
                                              static_cast<std::uint32_t>(100 + r)));
    }
    images[0].depth[500] = std::nanf("");
    images[1].depth[500] = std::nanf("");
    return images;
}

struct Case {
    Schedule schedule;
    int participants;
};

class ZmqCommunicatorSchedules : public ::testing::TestWithParam<Case> {};

TEST_P(ZmqCommunicatorSchedules, DepthEqualsTheSequentialCompositeBitForBit) {
    const auto images = depth_images(GetParam().participants);
    const Image expected = composite::composite_images(images, CompositeOp::depth);
    const Image result = run_over_tcp(GetParam().schedule, images, CompositeOp::depth);
    EXPECT_EQ(result.viewport, expected.viewport);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(result, expected));
    EXPECT_EQ(composite::detect_roi(result), composite::detect_roi(expected));
}

INSTANTIATE_TEST_SUITE_P(
    Participants, ZmqCommunicatorSchedules,
    ::testing::Values(Case{Schedule::direct_send, 2}, Case{Schedule::direct_send, 3},
                      Case{Schedule::direct_send, 5}, Case{Schedule::binary_swap, 2},
                      Case{Schedule::binary_swap, 3}, Case{Schedule::binary_swap, 5}),
    [](const auto& test) {
        return std::string(composite::to_string(test.param.schedule)) + "_" +
               std::to_string(test.param.participants);
    });

TEST(ZmqCommunicator, AlphaDirectSendEqualsTheSequentialComposite) {
    std::vector<Image> images;
    for (int r = 0; r < 3; ++r) {
        Image image = testing::patch_image(viewport, ColorFormat::rgba8, false,
                                           {10 * r, 5 * r, 40, 30}, static_cast<std::uint32_t>(r));
        // Translucent: alpha 0.5 over premultiplied color halves.
        for (std::size_t i = 0; i < image.color.size(); ++i) {
            image.color[i] = static_cast<std::uint8_t>(image.color[i] / 2);
        }
        composite::update_roi(image);
        images.push_back(std::move(image));
    }
    const Image expected = composite::composite_images(images, CompositeOp::alpha);
    const Image result = run_over_tcp(Schedule::direct_send, images, CompositeOp::alpha);
    EXPECT_EQ(result.color, expected.color);
}

struct Pair {
    zmq::context_t context;
    ZmqCommunicator zero;
    ZmqCommunicator one;

    explicit Pair(ZmqCommunicatorOptions options)
        : zero(context, 0, 2, "tcp://127.0.0.1:*", options),
          one(context, 1, 2, "tcp://127.0.0.1:*", options) {
        zero.connect({zero.endpoint(), one.endpoint()});
        one.connect({zero.endpoint(), one.endpoint()});
    }
};

TEST(ZmqCommunicator, ImagesOfOneSenderAndTagArriveInOrderWhateverIsAskedFirst) {
    Pair pair(lossless_options(CompositeOp::depth));
    const auto images = depth_images(2);
    pair.one.send(0, 7, images[0]);
    pair.one.send(0, 7, images[1]);
    pair.one.send(0, 3, images[1]);
    EXPECT_EQ(pair.zero.receive(1, 3)->color, images[1].color);
    EXPECT_EQ(pair.zero.receive(1, 7)->color, images[0].color);
    EXPECT_EQ(pair.zero.receive(1, 7)->color, images[1].color);
}

TEST(ZmqCommunicator, ALentRegionIsEncodedAtOnceSoTheImageMayChangeAfterward) {
    Pair pair(lossless_options(CompositeOp::depth));
    auto image = depth_images(2)[1];
    const PixelViewport region{0, 20, viewport.w, 17};
    const Image expected = composite::extract_tile(image, region);
    pair.one.lend(0, 4, image, region);
    pair.one.wait_returned(image);
    image = composite::make_image(viewport, ColorFormat::rgba8, true);
    const auto received = pair.zero.receive(1, 4);
    EXPECT_EQ(received->viewport, region);
    EXPECT_EQ(received->color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(*received, expected));
}

TEST(ZmqCommunicator, GarbageIsRefusedAndTheInboxKeepsWorking) {
    Pair pair(lossless_options(CompositeOp::depth));
    zmq::socket_t intruder(pair.context, zmq::socket_type::push);
    intruder.set(zmq::sockopt::linger, 0);
    intruder.connect(pair.zero.endpoint());
    intruder.send(zmq::str_buffer("not a message"), zmq::send_flags::none);
    // An image that claims to come from rank 0 itself.
    Message<v1::CompositeTransfer> forged;
    forged.header.set_from_rank(0);
    send(intruder, std::move(forged));
    // Then a well-formed one on the same connection, so it comes after
    // the two refused ones.
    const auto images = depth_images(2);
    FrameMessage frame = encode_frame(images[0], composite::parse_codec_spec("lz4"),
                                      composite::parse_codec_spec("depth32+lz4"));
    Message<v1::CompositeTransfer> genuine;
    genuine.header.set_from_rank(1);
    genuine.header.set_tag(1);
    *genuine.header.mutable_frame() = frame.header;
    genuine.payloads = std::move(frame.payloads);
    send(intruder, std::move(genuine));
    const auto received = pair.zero.receive(1, 1);
    EXPECT_EQ(received->color, images[0].color);
    EXPECT_TRUE(testing::same_depth_bits(*received, images[0]));
    EXPECT_EQ(pair.zero.refused(), 2u);
    pair.one.send(0, 2, images[1]);
    EXPECT_EQ(pair.zero.receive(1, 2)->color, images[1].color);
}

TEST(ZmqCommunicator, ReceiveGivesUpAfterTheTimeoutNamingTheLastRefusal) {
    auto options = lossless_options(CompositeOp::depth);
    options.timeout = std::chrono::milliseconds(200);
    Pair pair(options);
    // An image of the wrong color format: sent, refused, never delivered.
    pair.one.send(0, 1, composite::make_image(viewport, ColorFormat::rgba32f, true));
    try {
        pair.zero.receive(1, 1);
        FAIL() << "receive returned";
    } catch (const TransportError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "receive on rank 0: no image from rank 1 with tag 1 within 200 ms; 1 messages "
                  "refused, the last: decode_frame: color format rgba32f, expected rgba8 or "
                  "rgba16f");
    }
}

TEST(ZmqCommunicator, RefusesBadRanksAndTables) {
    zmq::context_t context;
    const auto options = lossless_options(CompositeOp::depth);
    EXPECT_THROW(ZmqCommunicator(context, 2, 2, "inproc://bad-rank", options),
                 std::invalid_argument);
    ZmqCommunicator communicator(context, 0, 2, "inproc://table", options);
    EXPECT_THROW(communicator.send(1, 1, Image{}), std::logic_error);
    EXPECT_THROW(communicator.connect({"inproc://table"}), std::invalid_argument);
    communicator.connect({"inproc://table", "inproc://peer"});
    EXPECT_THROW(communicator.send(0, 1, Image{}), std::invalid_argument);
    EXPECT_THROW(communicator.receive(2, 1), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::transport
