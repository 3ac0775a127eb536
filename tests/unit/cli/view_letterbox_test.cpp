// An image in a window of another shape: as large as fits, aspect kept,
// centred; exact where the window has the image's size or aspect.
#include "view_letterbox.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tessera::cli {
namespace {

TEST(Letterbox, AnImageOfTheWindowsSizeFillsIt) {
    EXPECT_EQ(letterbox(320, 240, 320, 240), (Viewport{0, 0, 320, 240}));
}

TEST(Letterbox, AHalfSizeImageOfTheSameAspectIsScaledToFill) {
    EXPECT_EQ(letterbox(160, 120, 320, 240), (Viewport{0, 0, 320, 240}));
}

TEST(Letterbox, AWideWindowGetsBarsLeftAndRight) {
    EXPECT_EQ(letterbox(320, 240, 800, 300), (Viewport{200, 0, 400, 300}));
}

TEST(Letterbox, ATallWindowGetsBarsAboveAndBelow) {
    EXPECT_EQ(letterbox(320, 240, 320, 1000), (Viewport{0, 380, 320, 240}));
}

TEST(Letterbox, AnOddPixelLeftOverGoesAfterTheImage) {
    // 100x100 in 301x100: the image 100 wide, 201 pixels of bars, 100 before it.
    EXPECT_EQ(letterbox(100, 100, 301, 100), (Viewport{100, 0, 100, 100}));
}

TEST(Letterbox, SidesRoundToTheNearestPixel) {
    // 3x2 into 100 wide: 66.67 high, drawn 67.
    EXPECT_EQ(letterbox(3, 2, 100, 1000), (Viewport{0, 466, 100, 67}));
}

TEST(Letterbox, AMinimizedWindowGetsNothingToDraw) {
    EXPECT_EQ(letterbox(320, 240, 0, 0), (Viewport{}));
}

TEST(Letterbox, RefusesAnImageWithoutPixels) {
    EXPECT_THROW(letterbox(0, 240, 320, 240), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::cli
