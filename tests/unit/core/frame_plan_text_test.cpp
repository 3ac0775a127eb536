#include "tessera/core/frame_plan_text.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

TEST(FramePlanText, OneLinePerDestinationChannelAndTask) {
    const char* const text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { name "n1" pipe { name "p1" window { name "w1" viewport [ 0 0 64 48 ]
            channel { name "c1" } } } }
  node { name "n2" pipe { name "p2" window { name "w2" viewport [ 0 0 64 48 ]
            channel { name "c2" } } } }
  compound { channel "c1" swapbarrier {}
    compound { viewport [ 0 0 .5 1 ] }
    compound { channel "c2" viewport [ .5 0 .5 1 ] outputframe {} }
    inputframe { name "frame.c2" } } } })";
    PlanRequest request;
    request.frame = 3;
    const std::string printed = frame_plan_text(plan_frame(parse_config(text, "t.eqc"), request));
    EXPECT_THAT(printed,
                ::testing::StartsWith("frame 3\ndestination 0: c1 64x48 at [0 0 64 48]\n"));
    EXPECT_THAT(printed, HasSubstr("channel c2  node n2  pipe p2  window w2 64x48\n"));
    EXPECT_THAT(printed, HasSubstr("  readback [0 0 32 48] -> [32 0 32 48]  cyclop  range [0 1]  "
                                   "color  => \"frame.c2\"  (compound 0/1)\n"));
    EXPECT_THAT(printed, HasSubstr("<= \"frame.c2\" from c2 tile #0  (compound 0)\n"));
    EXPECT_THAT(printed, HasSubstr("swap barrier 0: c1 c2\n"));
}

}  // namespace
}  // namespace tessera::core
