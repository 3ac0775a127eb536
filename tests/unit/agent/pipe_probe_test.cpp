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

// A synthetic pipe draws on the CPU: no context is made, so there is no GL
// version to report, and the renderer names the backend.
TEST(PipeProbe, SyntheticPipeReportsNoGl) {
    std::vector<PipeOffer> offers{{0, "synthetic", {}, {}, 0}, {1, "synthetic", {}, {}, 0}};
    const auto why = probe(offers);
    ASSERT_FALSE(why) << *why;
    for (const auto& offer : offers) {
        EXPECT_THAT(offer.gl_version, IsEmpty());
        EXPECT_EQ(offer.gl_renderer, "synthetic");
    }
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
