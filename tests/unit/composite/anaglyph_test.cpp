#include "tessera/composite/anaglyph.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <stdexcept>

#include "tessera/composite/roi.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

// A background of distinct channel values, so that a channel taken from the
// clear shows which it is.
const ClearValue background{{10 / 255.f, 20 / 255.f, 30 / 255.f, 40 / 255.f}, 1.f};

Image random_eye(std::uint32_t seed) {
    Image image = make_image({3, 5, 17, 9}, ColorFormat::rgba8, false, background);
    std::mt19937 random(seed);
    for (auto& byte : image.color) byte = static_cast<std::uint8_t>(random());
    update_roi(image);
    return image;
}

// Every channel comes from the eye whose mask has it (the right eye's where
// both have it: it is drawn last), from the clear where neither has it;
// alpha always from the right eye.
TEST(Anaglyph, EachChannelComesFromTheLastEyeWhoseMaskHasIt) {
    using core::ColorMask;
    const ColorMask none{};
    const ColorMask red{true, false, false};
    const ColorMask green_blue{false, true, true};
    const ColorMask all{true, true, true};
    for (const core::Anaglyph masks :
         {core::Anaglyph{}, core::Anaglyph{all, all}, core::Anaglyph{red, none},
          core::Anaglyph{none, none}, core::Anaglyph{green_blue, red}}) {
        const Image left = random_eye(1);
        const Image right = random_eye(2);
        Image out = right;
        anaglyph(left, out, masks);
        const bool from_left[3] = {masks.left.red, masks.left.green, masks.left.blue};
        const bool from_right[3] = {masks.right.red, masks.right.green, masks.right.blue};
        const std::uint8_t clear[3] = {10, 20, 30};
        for (std::size_t p = 0; p < std::size_t(out.viewport.area()); ++p) {
            for (std::size_t c = 0; c < 3; ++c) {
                const std::uint8_t expected = from_right[c]  ? right.color[4 * p + c]
                                              : from_left[c] ? left.color[4 * p + c]
                                                             : clear[c];
                ASSERT_EQ(out.color[4 * p + c], expected) << "pixel " << p << " channel " << c;
            }
            ASSERT_EQ(out.color[4 * p + 3], right.color[4 * p + 3]) << "pixel " << p << " alpha";
        }
        EXPECT_EQ(out.roi, detect_roi(out));
    }
}

// Equalizer's default masks: red from the left eye, green and blue from the
// right.
TEST(Anaglyph, DefaultMasksAreRedLeftAndGreenBlueRight) {
    Image left = make_image({0, 0, 1, 1}, ColorFormat::rgba8, false);
    Image right = make_image({0, 0, 1, 1}, ColorFormat::rgba8, false);
    const std::uint8_t l[4] = {200, 201, 202, 203};
    const std::uint8_t r[4] = {100, 101, 102, 103};
    std::copy(l, l + 4, left.color.data());
    std::copy(r, r + 4, right.color.data());
    anaglyph(left, right, core::Anaglyph{});
    EXPECT_EQ(right.color[0], 200);
    EXPECT_EQ(right.color[1], 101);
    EXPECT_EQ(right.color[2], 102);
    EXPECT_EQ(right.color[3], 103);
}

TEST(Anaglyph, EyesOfAnotherFormatOrSizeAreRefused) {
    const Image left = random_eye(1);
    Image wide = make_image({3, 5, 17, 9}, ColorFormat::rgba16f, false, background);
    EXPECT_THROW(
        {
            try {
                anaglyph(left, wide, core::Anaglyph{});
            } catch (const std::invalid_argument& e) {
                EXPECT_THAT(e.what(), HasSubstr("expected rgba8"));
                throw;
            }
        },
        std::invalid_argument);
    Image moved = make_image({4, 5, 17, 9}, ColorFormat::rgba8, false, background);
    EXPECT_THROW(anaglyph(left, moved, core::Anaglyph{}), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::composite
