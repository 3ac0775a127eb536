// The channels of a config found and sized for one frame request, at full
// resolution or at the lower one of an interactive frame.
#include "channel_index.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

// One 1001x601 window (odd sides, so that halving rounds) with a left and
// a right channel that share the edge at a third of its width, and a
// channel given in pixels.
const std::string config = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { name "window" viewport [ 0 0 1001 601 ]
    channel { name "left" viewport [ 0 0 .333 1 ] }
    channel { name "right" viewport [ .333 0 .667 1 ] }
    channel { name "pixels" viewport [ 10 20 300 200 ] } } } }
  compound { channel "left" }
} })";

ChannelIndex index_at(double scale) {
    PlanRequest request;
    request.resolution_scale = scale;
    static const ConfigFile file = parse_config(config, "test.eqc");
    return ChannelIndex(file.configs.front(), request);
}

const ChannelEntry& of(const ChannelIndex& index, const std::string& name) {
    return index.find(name, SourceLocation{});
}

TEST(ChannelIndex, AtFullResolutionChannelsFillTheirViewports) {
    const ChannelIndex index = index_at(1);
    EXPECT_EQ(of(index, "left").pixel_viewport, (PixelViewport{0, 0, 333, 601}));
    EXPECT_EQ(of(index, "pixels").pixel_viewport, (PixelViewport{10, 20, 300, 200}));
}

TEST(ChannelIndex, AScaledFrameDrawsEachChannelScaledInTheLowerLeftOfItsWindow) {
    const ChannelIndex index = index_at(.5);
    const auto& left = of(index, "left");
    const auto& right = of(index, "right");
    EXPECT_EQ(left.window_size, (PixelViewport{0, 0, 1001, 601})) << "the window keeps its size";
    // 333 * .5 = 166.5 and 1001 * .5 = 500.5 round away from zero.
    EXPECT_EQ(left.pixel_viewport, (PixelViewport{0, 0, 167, 301}));
    EXPECT_EQ(right.pixel_viewport.x, left.pixel_viewport.x + left.pixel_viewport.w)
        << "channels that share an edge still share it";
    EXPECT_EQ(right.pixel_viewport.x + right.pixel_viewport.w, 501);
    EXPECT_EQ(of(index, "pixels").pixel_viewport, (PixelViewport{5, 10, 150, 100}));
}

TEST(ChannelIndex, AChannelScaledBelowAPixelKeepsOne) {
    const ChannelIndex index = index_at(.001);
    const auto& pixels = of(index, "pixels").pixel_viewport;
    EXPECT_EQ(pixels.w, 1);
    EXPECT_EQ(pixels.h, 1);
}

TEST(ChannelIndex, AScaleOutsideZeroToOneIsRefused) {
    for (const double scale : {0.0, -1.0, 1.5}) {
        EXPECT_THROW((void)index_at(scale), std::invalid_argument) << scale;
    }
}

}  // namespace
}  // namespace tessera::core
