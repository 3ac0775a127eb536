// What the planner refuses by place (unsupported.cpp), seen through
// plan_frame: each case names its attribute and where it stands.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

std::string refused(const std::string& attribute_text) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 64 48 ] channel { name "c1" } }
                   window { viewport [ 0 0 64 48 ] channel { name "c2" } } } }
  compound { channel "c1"
    compound { channel "c2" )" +
                             attribute_text + R"( outputframe {} }
    inputframe { name "frame.c2" } } } })";
    try {
        plan_frame(parse_config(text, "u.eqc"), {});
    } catch (const UnsupportedError& error) {
        return error.what();
    }
    return "planned";
}

TEST(Unsupported, PixelSubpixelAndZoom) {
    EXPECT_THAT(refused("pixel [ 0 0 2 1 ]"), ::testing::EndsWith("unsupported: pixel"));
    EXPECT_THAT(refused("subpixel [ 0 2 ]"), ::testing::EndsWith("unsupported: subpixel"));
    EXPECT_THAT(refused("zoom [ .5 .5 ]"), ::testing::EndsWith("unsupported: zoom"));
}

TEST(Unsupported, EqualizersOtherThanLoadTreeFramerateAndView) {
    EXPECT_THAT(refused("DFR_equalizer { framerate 10 }"),
                ::testing::EndsWith("unsupported: DFR_equalizer"));
}

TEST(Unsupported, LoadTreeFramerateAndViewEqualizersAndDPlexPlan) {
    EXPECT_EQ(refused("load_equalizer { mode 2D damping .5 }"), "planned");
    EXPECT_EQ(refused("tree_equalizer {}"), "planned");
    EXPECT_EQ(refused("framerate_equalizer {}"), "planned");
    EXPECT_EQ(refused("view_equalizer {}"), "planned");
    EXPECT_EQ(refused("period 2 phase 1"), "planned");
}

}  // namespace
}  // namespace tessera::core
