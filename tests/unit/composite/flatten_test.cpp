#include "tessera/composite/flatten.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>

#include "tessera/composite/roi.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

// The specification per channel: c + (1 - a / 255) b 255, rounded half up,
// clamped to 255.
std::uint8_t over_background(std::uint8_t c, std::uint8_t a, double b) {
    const double added = std::floor((1 - a / 255.0) * b * 255 + .5);
    return static_cast<std::uint8_t>(std::min(255.0, c + added));
}

// Every premultiplied pixel (c <= a) of one channel value and alpha, in a
// row whose odd width leaves a tail after the four-pixel steps.
TEST(Flatten, EveryPremultipliedPixelMatchesTheFormula) {
    for (const double b : {0.0, 0.1, 0.5, 0.73, 1.0}) {
        Image image = make_image({0, 0, 257, 256}, ColorFormat::rgba8, false);
        for (int a = 0; a < 256; ++a) {
            for (int c = 0; c < 257; ++c) {
                std::uint8_t* p = &image.color[(std::size_t(a) * 257 + std::size_t(c)) * 4];
                const auto v = static_cast<std::uint8_t>(std::min(c, a));
                p[0] = v;
                p[1] = static_cast<std::uint8_t>(a - v);
                p[2] = static_cast<std::uint8_t>(v / 2);
                p[3] = static_cast<std::uint8_t>(a);
            }
        }
        update_roi(image);
        const Image before = image;
        flatten(image, {b, 1 - b, b / 3});
        for (std::size_t i = 0; i < image.color.size(); i += 4) {
            const std::uint8_t a = before.color[i + 3];
            ASSERT_EQ(image.color[i], over_background(before.color[i], a, b)) << i;
            ASSERT_EQ(image.color[i + 1], over_background(before.color[i + 1], a, 1 - b)) << i;
            ASSERT_EQ(image.color[i + 2], over_background(before.color[i + 2], a, b / 3)) << i;
            ASSERT_EQ(image.color[i + 3], 255) << i;
        }
    }
}

TEST(Flatten, OutsideTheRegionOfInterestIsTheBackgroundAndTheClearValueFollows) {
    Image image = make_image({0, 0, 11, 7}, ColorFormat::rgba8, false);
    std::mt19937 rng(5);
    for (int y = 2; y < 5; ++y) {
        for (int x = 3; x < 9; ++x) {
            std::uint8_t* p = &image.color[(std::size_t(y) * 11 + std::size_t(x)) * 4];
            const auto a = static_cast<std::uint8_t>(1 + rng() % 255);
            for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(rng() % (a + 1u));
            p[3] = a;
        }
    }
    update_roi(image);
    ASSERT_EQ(image.roi, (PixelViewport{3, 2, 6, 3}));
    const Image before = image;
    flatten(image, {0.2, 0.4, 0.6});
    const std::array<std::uint8_t, 4> background{51, 102, 153, 255};
    for (int y = 0; y < 7; ++y) {
        for (int x = 0; x < 11; ++x) {
            const std::size_t i = (std::size_t(y) * 11 + std::size_t(x)) * 4;
            const bool inside = x >= 3 && x < 9 && y >= 2 && y < 5;
            for (std::size_t c = 0; c < 4; ++c) {
                const std::uint8_t expected =
                    inside ? (c == 3 ? 255
                                     : over_background(before.color[i + c], before.color[i + 3],
                                                       0.2 * double(c + 1)))
                           : background[c];
                ASSERT_EQ(image.color[i + c], expected) << x << "," << y << " channel " << c;
            }
        }
    }
    EXPECT_EQ(image.clear.color, (std::array<float, 4>{0.2f, 0.4f, 0.6f, 1.f}));
    EXPECT_EQ(image.roi, detect_roi(image));
}

TEST(Flatten, RefusesWhatItCannotFlatten) {
    Image half = make_image({0, 0, 4, 4}, ColorFormat::rgba16f, false);
    EXPECT_THROW(
        {
            try {
                flatten(half, {0, 0, 0});
            } catch (const std::invalid_argument& e) {
                EXPECT_THAT(e.what(), HasSubstr("rgba16f color, expected rgba8"));
                throw;
            }
        },
        std::invalid_argument);
    Image straight = make_image({0, 0, 4, 4}, ColorFormat::rgba8, false);
    straight.premultiplied = false;
    EXPECT_THROW(flatten(straight, {0, 0, 0}), std::invalid_argument);
    Image image = make_image({0, 0, 4, 4}, ColorFormat::rgba8, false);
    EXPECT_THROW(flatten(image, {0, 1.5, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::composite
