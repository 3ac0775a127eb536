#include "tessera/core/tiling.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

TEST(ApplyViewport, FullViewportIsTheParent) {
    const PixelViewport parent{10, 20, 1277, 719};
    EXPECT_EQ(apply_viewport(parent, Viewport{}), parent);
}

TEST(ApplyViewport, OffsetsByTheParentOrigin) {
    EXPECT_EQ(apply_viewport({100, 50, 200, 100}, {0.5, 0.25, 0.25, 0.5}),
              (PixelViewport{200, 75, 50, 50}));
}

TEST(ApplyViewport, HalvesOfAnOddWidthShareTheMiddleEdge) {
    const PixelViewport parent{0, 0, 1277, 3};
    const PixelViewport left = apply_viewport(parent, {0, 0, 0.5, 1});
    const PixelViewport right = apply_viewport(parent, {0.5, 0, 0.5, 1});
    // 638.5 rounds half up.
    EXPECT_EQ(left, (PixelViewport{0, 0, 639, 3}));
    EXPECT_EQ(right, (PixelViewport{639, 0, 638, 3}));
}

TEST(ApplyViewport, DecimalNeighboursShareTheirEdgeForEverySize) {
    // .7 + .1 is one ulp below .8 in double, .25 + .1 and .33 + .34 happen to
    // hit .35 and .67; every size must agree either way.
    for (int size = 1; size <= 8192; ++size) {
        const PixelViewport parent{0, 0, size, size};
        ASSERT_EQ(apply_viewport(parent, {0.33, 0, 0.34, 1}).x +
                      apply_viewport(parent, {0.33, 0, 0.34, 1}).w,
                  apply_viewport(parent, {0.67, 0, 0.33, 1}).x)
            << "size " << size;
        ASSERT_EQ(apply_viewport(parent, {0, 0.7, 1, 0.1}).y +
                      apply_viewport(parent, {0, 0.7, 1, 0.1}).h,
                  apply_viewport(parent, {0, 0.8, 1, 0.2}).y)
            << "size " << size;
        ASSERT_EQ(apply_viewport(parent, {0.25, 0, 0.1, 1}).x +
                      apply_viewport(parent, {0.25, 0, 0.1, 1}).w,
                  apply_viewport(parent, {0.35, 0, 0.65, 1}).x)
            << "size " << size;
    }
}

TEST(ApplyViewport, EdgesWithinOneBillionthOfADecimalRoundTogether) {
    const PixelViewport parent{0, 0, 50, 50};
    // .67 * 50 = 33.5 sits on a half pixel, where unsnapped rounding would
    // split the neighbours by float noise.
    const int edge = apply_viewport(parent, {0.67, 0, 0.33, 1}).x;
    EXPECT_EQ(edge, 34);
    EXPECT_EQ(apply_viewport(parent, {0.67 - 1e-9, 0, 0.33, 1}).x, edge);
    EXPECT_EQ(apply_viewport(parent, {0.67 + 1e-9, 0, 0.33, 1}).x, edge);
}

TEST(ApplyViewport, TileNarrowerThanAPixelMayBeEmpty) {
    const PixelViewport tile = apply_viewport({0, 0, 10, 10}, {0.51, 0, 0.02, 1});
    EXPECT_EQ(tile.w, 0);
    EXPECT_TRUE(tile.empty());
}

TEST(ApplyViewport, EmptyParentGivesEmptyTiles) {
    EXPECT_EQ(apply_viewport({5, 5, 0, 0}, {0.25, 0.25, 0.5, 0.5}), (PixelViewport{5, 5, 0, 0}));
}

TEST(ApplyViewport, RejectsAViewportReachingOutsideItsParent) {
    try {
        apply_viewport({0, 0, 100, 100}, {0.3333, 0.6667, 0.3334, 0.3334});
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("viewport [0.3333 0.6667 0.3334 0.3334]"));
        EXPECT_THAT(e.what(), HasSubstr("expected edges in [0 1]"));
    }
    EXPECT_THROW(apply_viewport({0, 0, 100, 100}, {-0.01, 0, 0.5, 1}), std::invalid_argument);
}

TEST(ApplyViewport, ToleratesRoundingBeyondTheUnitEdge) {
    // .6667 + .3333 lands a few ulps beyond 1.
    EXPECT_EQ(apply_viewport({0, 0, 7, 7}, {0.6667, 0, 0.3333 + 1e-15, 1}).x +
                  apply_viewport({0, 0, 7, 7}, {0.6667, 0, 0.3333 + 1e-15, 1}).w,
              7);
}

TEST(ApplyViewport, RejectsNegativeSizes) {
    EXPECT_THROW(apply_viewport({0, 0, 100, 100}, {0.5, 0, -0.25, 1}), std::invalid_argument);
    EXPECT_THROW(apply_viewport({0, 0, -1, 100}, {0, 0, 1, 1}), std::invalid_argument);
}

TEST(ApplyViewport, RejectsNonFiniteFractions) {
    try {
        apply_viewport({0, 0, 100, 100}, {std::nan(""), 0, 1, 1});
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("expected finite values"));
    }
}

TEST(RelativeViewport, InvertsApplyForPixelTiles) {
    const PixelViewport outer{3, 7, 1277, 721};
    const PixelViewport inner{3 + 182, 7 + 400, 183, 1};
    const Viewport fraction = relative_viewport(outer, inner);
    EXPECT_DOUBLE_EQ(fraction.x, 182.0 / 1277);
    EXPECT_DOUBLE_EQ(fraction.h, 1.0 / 721);
    EXPECT_EQ(apply_viewport(outer, fraction), inner);
}

TEST(RelativeViewport, RejectsAnEmptyOuterViewport) {
    try {
        relative_viewport(PixelViewport{0, 0, 0, 10}, PixelViewport{0, 0, 1, 1});
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("outer pixel viewport [0 0 0 10] is empty"));
    }
}

TEST(RelativeViewport, InvertsComposeForFractions) {
    const Viewport parent{0.25, 0.5, 0.5, 0.25};
    const Viewport child{0.5, 0.25, 0.5, 0.5};
    const Viewport back = relative_viewport(parent, compose(parent, child));
    // Two roundings each way on values below 1.
    EXPECT_NEAR(back.x, child.x, 1e-15);
    EXPECT_NEAR(back.y, child.y, 1e-15);
    EXPECT_NEAR(back.w, child.w, 1e-15);
    EXPECT_NEAR(back.h, child.h, 1e-15);
    EXPECT_THROW(relative_viewport(Viewport{0, 0, 0, 1}, child), std::invalid_argument);
}

TEST(Compose, NestsAChildInItsParent) {
    // Binary fractions: exact.
    EXPECT_EQ(compose({0.5, 0, 0.5, 1}, {0.5, 0.5, 0.5, 0.5}), (Viewport{0.75, 0.5, 0.25, 0.5}));
    EXPECT_EQ(compose(Viewport{}, {0.125, 0.25, 0.5, 0.75}), (Viewport{0.125, 0.25, 0.5, 0.75}));
}

TEST(Intersect, OverlapOfTwoViewports) {
    const auto overlap = intersect({0, 0, 0.5, 1}, {0.25, 0.5, 0.5, 0.5});
    ASSERT_TRUE(overlap.has_value());
    EXPECT_EQ(*overlap, (Viewport{0.25, 0.5, 0.25, 0.5}));
}

TEST(Intersect, DisjointViewportsHaveNone) {
    EXPECT_FALSE(intersect({0, 0, 0.25, 1}, {0.5, 0, 0.5, 1}).has_value());
}

TEST(Intersect, TouchingViewportsHaveNone) {
    // .33 + .34 and .67 meet within rounding: no sliver of a tile between them.
    EXPECT_FALSE(intersect({0.33, 0, 0.34, 1}, {0.67, 0, 0.33, 1}).has_value());
}

TEST(Intersect, ClipsToTheUnitSquare) {
    const auto clipped = intersect({0.3333, 0.6667, 0.3334, 0.3334}, Viewport{});
    ASSERT_TRUE(clipped.has_value());
    EXPECT_EQ(clipped->y + clipped->h, 1.0);
}

}  // namespace
}  // namespace tessera::core
