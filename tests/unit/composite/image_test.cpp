#include "tessera/composite/image.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

TEST(Image, MakeImageFillsTheClearValueAndHasNoRegionOfInterest) {
    const ClearValue clear{{0.25f, 0.5f, 0.75f, 1.f}, 0.5f};
    const Image image = make_image({3, 4, 5, 2}, ColorFormat::rgba8, true, clear);
    ASSERT_EQ(image.color.size(), 5u * 2u * 4u);
    ASSERT_EQ(image.depth.size(), 10u);
    EXPECT_TRUE(image.roi.empty());
    EXPECT_EQ(image.color_stride(), 20u);
    for (std::size_t i = 0; i < 10; ++i) {
        EXPECT_EQ(image.color[4 * i + 0], 64);  // round(0.25 * 255) = round(63.75)
        EXPECT_EQ(image.color[4 * i + 1], 128);
        EXPECT_EQ(image.color[4 * i + 2], 191);
        EXPECT_EQ(image.color[4 * i + 3], 255);
        EXPECT_EQ(image.depth[i], 0.5f);
    }
}

TEST(Image, ZeroSizedImagesAreValid) {
    const Image image = make_image({7, 7, 0, 3}, ColorFormat::rgba32f, true);
    EXPECT_NO_THROW(validate(image, "test"));
    EXPECT_FALSE(image.has_depth());
}

TEST(Image, ValidateNamesTheWrongColorBuffer) {
    Image image = make_image({0, 0, 4, 3}, ColorFormat::rgba16f, false);
    image.color.pop_back();
    try {
        validate(image, "receive");
        FAIL() << "validate accepted a short color buffer";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("receive: color buffer of 95 bytes, expected 96"));
        EXPECT_THAT(e.what(), HasSubstr("rgba16f"));
    }
}

TEST(Image, ValidateRejectsADepthBufferOfTheWrongSize) {
    Image image = make_image({0, 0, 2, 2}, ColorFormat::none, true);
    image.depth.push_back(1.f);
    EXPECT_THROW(validate(image, "test"), std::invalid_argument);
}

TEST(Image, ValidateRejectsARegionOfInterestOutsideTheImage) {
    Image image = make_image({10, 10, 4, 4}, ColorFormat::rgba8, false);
    image.roi = {2, 2, 3, 1};
    try {
        validate(image, "kernel");
        FAIL() << "validate accepted a region of interest leaving the image";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(),
                    HasSubstr("region of interest [2 2 3 1] leaves the image of size 4x4"));
    }
}

TEST(Image, ClearColorBytesEncodeEachFormat) {
    const ClearValue clear{{1.f, 0.f, 0.5f, 1.f}, 1.f};
    const auto rgba8 = clear_color_bytes(ColorFormat::rgba8, clear);
    EXPECT_EQ(rgba8[0], 255);
    EXPECT_EQ(rgba8[2], 128);
    const auto rgba16f = clear_color_bytes(ColorFormat::rgba16f, clear);
    std::uint16_t half_one;
    std::memcpy(&half_one, rgba16f.data(), 2);
    EXPECT_EQ(half_one, 0x3c00);
    const auto rgba32f = clear_color_bytes(ColorFormat::rgba32f, clear);
    float half;
    std::memcpy(&half, rgba32f.data() + 8, 4);
    EXPECT_EQ(half, 0.5f);
}

TEST(Image, ConvertColorRoundTripsRgba8ThroughFloatFormats) {
    Image image = make_image({0, 0, 256, 1}, ColorFormat::rgba8, false);
    for (int i = 0; i < 256; ++i) {
        for (int c = 0; c < 4; ++c) image.color[4 * i + c] = static_cast<std::uint8_t>(i);
    }
    for (ColorFormat format : {ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        const Image back = convert_color(convert_color(image, format), ColorFormat::rgba8);
        EXPECT_EQ(back.color, image.color) << to_string(format);
    }
}

TEST(Image, ConvertColorClampsOutOfRangeValuesAndNaNInto8Bits) {
    Image image = make_image({0, 0, 1, 1}, ColorFormat::rgba32f, false);
    const float values[4] = {-0.5f, 2.f, std::nanf(""), 0.5f};
    std::memcpy(image.color.data(), values, 16);
    const Image out = convert_color(image, ColorFormat::rgba8);
    EXPECT_EQ(out.color, (std::vector<std::uint8_t>{0, 255, 0, 128}));
}

TEST(Image, ConvertColorRefusesImagesWithoutColor) {
    const Image image = make_image({0, 0, 2, 2}, ColorFormat::none, true);
    EXPECT_THROW(convert_color(image, ColorFormat::rgba8), std::invalid_argument);
}

TEST(Image, DropBorrowedLetsTheLenderGoAndKeepsTheImagesOwnBuffers) {
    Image image = make_image({0, 0, 4, 2}, ColorFormat::rgba8, true);
    auto lender = std::make_shared<const std::vector<float>>(8, .5f);
    const std::weak_ptr<const std::vector<float>> watch = lender;
    image.depth = ImageBuffer<float>::borrow(lender->data(), lender->size(), lender);
    lender.reset();
    const std::uint8_t* own = std::as_const(image).color.data();
    drop_borrowed(image);
    EXPECT_TRUE(watch.expired());
    EXPECT_TRUE(image.depth.empty());
    EXPECT_EQ(std::as_const(image).color.data(), own);
    EXPECT_EQ(image.color.size(), 32u);
}

}  // namespace
}  // namespace tessera::composite
