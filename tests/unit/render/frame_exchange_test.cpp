#include "tessera/render/frame_exchange.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>

#include "tessera/composite/roi.hpp"

namespace tessera::render {
namespace {

core::FrameInput input(const std::string& channel, const std::string& name) {
    core::FrameInput in;
    in.from_channel = channel;
    in.name = name;
    return in;
}

TEST(FrameExchange, ASharedImageIsKeptByReferenceNotCopied) {
    FrameExchange exchange;
    auto image = std::make_shared<const composite::Image>(
        composite::make_image({0, 0, 4, 4}, composite::ColorFormat::rgba8, true));
    exchange.put("channel2", "frame.db", core::Eye::cyclop, image);
    EXPECT_EQ(image.use_count(), 2);
    EXPECT_EQ(exchange.share(input("channel2", "frame.db"), core::Eye::cyclop), image);
    EXPECT_EQ(exchange.sparse(input("channel2", "frame.db"), core::Eye::cyclop), nullptr);
    EXPECT_TRUE(exchange.has_all({input("channel2", "frame.db")}, core::Eye::cyclop));
    EXPECT_FALSE(exchange.has_all({input("channel2", "frame.db")}, core::Eye::left));
}

TEST(FrameExchange, ASparseFrameIsKeptAsItCameAndExpandedWhereAnImageIsAsked) {
    FrameExchange exchange;
    composite::Image image =
        composite::make_image({2, 3, 8, 4}, composite::ColorFormat::rgba8, true);
    image.depth[9] = .5f;
    image.color[36] = 200;
    composite::update_roi(image);
    const auto sparse = std::make_shared<const composite::SparseImage>(composite::to_sparse(image));
    exchange.put("channel2", "frame.db", core::Eye::cyclop, sparse);
    EXPECT_EQ(exchange.sparse(input("channel2", "frame.db"), core::Eye::cyclop), sparse);
    const auto dense = exchange.share(input("channel2", "frame.db"), core::Eye::cyclop);
    EXPECT_TRUE(dense->color == image.color);
    EXPECT_TRUE(dense->depth == image.depth);
    EXPECT_EQ(dense->roi, image.roi);
    EXPECT_THROW(exchange.put("channel3", "frame.db", core::Eye::cyclop,
                              std::shared_ptr<const composite::SparseImage>()),
                 std::invalid_argument);
}

TEST(FrameExchange, AFrameTwiceInOneEyePassOrWithoutAnImageIsRefused) {
    FrameExchange exchange;
    exchange.put("channel2", "frame.db", core::Eye::cyclop, composite::Image{});
    EXPECT_THROW(exchange.put("channel2", "frame.db", core::Eye::cyclop, composite::Image{}),
                 std::invalid_argument);
    exchange.put("channel2", "frame.db", core::Eye::left, composite::Image{});
    EXPECT_THROW(exchange.put("channel3", "frame.db", core::Eye::cyclop,
                              std::shared_ptr<const composite::Image>()),
                 std::invalid_argument);
    EXPECT_EQ(exchange.size(), 2u);
}

TEST(FrameExchange, AMissingFrameIsNamed) {
    const FrameExchange exchange;
    try {
        exchange.share(input("channel3", "frame.tile"), core::Eye::cyclop);
        FAIL() << "no exception";
    } catch (const std::out_of_range& e) {
        EXPECT_STREQ(e.what(), "input frame \"frame.tile\" from channel3 is not in");
    }
}

}  // namespace
}  // namespace tessera::render
