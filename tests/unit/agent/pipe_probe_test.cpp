#include "tessera/agent/pipe_probe.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tessera::agent {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;

// OSMesa needs neither a GPU nor a display, so it is the backend every
// machine running these tests has.
TEST(PipeProbe, OsmesaPipeGetsItsVersionAndRenderer) {
    PipeOffer offer{0, "osmesa", {}, {}, 0};
    const auto why = probe(offer);
    ASSERT_FALSE(why) << *why;
    EXPECT_THAT(offer.gl_version, Not(IsEmpty()));
    EXPECT_THAT(offer.gl_renderer, Not(IsEmpty()));
}

TEST(PipeProbe, PipesOfOneBackendShareTheFirstAnswer) {
    std::vector<PipeOffer> offers{{0, "osmesa", {}, {}, 0}, {1, "osmesa", {}, {}, 0}};
    ASSERT_FALSE(probe(offers));
    EXPECT_THAT(offers[0].gl_renderer, Not(IsEmpty()));
    EXPECT_EQ(offers[1].gl_renderer, offers[0].gl_renderer);
    EXPECT_EQ(offers[1].gl_version, offers[0].gl_version);
}

TEST(PipeProbe, GlfwPipeIsNotProbedAndSaysWhy) {
    PipeOffer offer{0, "glfw", {}, {}, 0};
    const auto why = probe(offer);
    ASSERT_TRUE(why);
    EXPECT_THAT(*why, HasSubstr("would open a window"));
    EXPECT_THAT(offer.gl_renderer, IsEmpty());
}

TEST(PipeProbe, UnknownBackendIsNamedInTheReason) {
    PipeOffer offer{0, "vulkan", {}, {}, 0};
    const auto why = probe(offer);
    ASSERT_TRUE(why);
    EXPECT_THAT(*why, HasSubstr("vulkan"));
    EXPECT_THAT(offer.gl_version, IsEmpty());
}

}  // namespace
}  // namespace tessera::agent
