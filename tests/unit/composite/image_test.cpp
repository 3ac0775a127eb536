#include "tessera/composite/image.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "tessera/composite/roi.hpp"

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
    update_roi(image);
    for (ColorFormat format : {ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        const Image back = convert_color(convert_color(image, format), ColorFormat::rgba8);
        EXPECT_EQ(back.color, image.color) << to_string(format);
    }
}

TEST(Image, ConvertColorClampsOutOfRangeValuesAndNaNInto8Bits) {
    Image image = make_image({0, 0, 1, 1}, ColorFormat::rgba32f, false);
    const float values[4] = {-0.5f, 2.f, std::nanf(""), 0.5f};
    std::memcpy(image.color.data(), values, 16);
    update_roi(image);
    const Image out = convert_color(image, ColorFormat::rgba8);
    EXPECT_EQ(out.color, (std::vector<std::uint8_t>{0, 255, 0, 128}));
}

// The pixels outside the region of interest hold the clear value, so only
// the region is converted: the rest must come out as the clear color in
// the new format, the region as each of its pixels converts.
TEST(Image, ConvertColorOfAnImageWithARegionOfInterestConvertsItsPixelsAndClearsTheRest) {
    const ClearValue clear{{0.2f, 0.4f, 0.6f, 1.f}, 1.f};
    const PixelViewport viewport{3, 5, 23, 17};
    for (const ColorFormat from :
         {ColorFormat::rgba8, ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        for (const ColorFormat to :
             {ColorFormat::rgba8, ColorFormat::rgba16f, ColorFormat::rgba32f}) {
            for (const PixelViewport roi : {PixelViewport{4, 2, 9, 11}, PixelViewport{0, 3, 23, 5},
                                            PixelViewport{}, PixelViewport{0, 0, 23, 17}}) {
                SCOPED_TRACE(std::string(to_string(from)) + " to " + to_string(to) + ", roi " +
                             std::to_string(roi.x) + " " + std::to_string(roi.y) + " " +
                             std::to_string(roi.w) + " " + std::to_string(roi.h));
                Image image = make_image(viewport, from, true, clear);
                std::mt19937 rng(7);
                std::uniform_real_distribution<float> unit(0.f, 1.f);
                const std::size_t bpp = bytes_per_pixel(from);
                for (int y = roi.y; y < roi.y + roi.h; ++y) {
                    for (int x = roi.x; x < roi.x + roi.w; ++x) {
                        const std::size_t at =
                            std::size_t(y) * std::size_t(viewport.w) + std::size_t(x);
                        Image one = make_image({0, 0, 1, 1}, ColorFormat::rgba32f, false);
                        const float rgba[4] = {unit(rng), unit(rng), unit(rng), unit(rng)};
                        std::memcpy(one.color.data(), rgba, 16);
                        const Image pixel = convert_color(one, from);
                        std::memcpy(image.color.data() + at * bpp, pixel.color.data(), bpp);
                        image.depth[at] = .5f;
                    }
                }
                image.roi = roi;
                const Image out = convert_color(image, to);
                EXPECT_EQ(out.roi, roi);
                EXPECT_TRUE(out.depth == image.depth);
                const std::size_t out_bpp = bytes_per_pixel(to);
                const auto clear_bytes = clear_color_bytes(to, clear);
                int wrong = 0;
                for (int y = 0; y < viewport.h; ++y) {
                    for (int x = 0; x < viewport.w; ++x) {
                        const std::size_t at =
                            std::size_t(y) * std::size_t(viewport.w) + std::size_t(x);
                        std::array<std::uint8_t, 16> expected{};
                        const bool inside =
                            x >= roi.x && x < roi.x + roi.w && y >= roi.y && y < roi.y + roi.h;
                        if (inside) {
                            convert_pixels(image.color.data() + at * bpp, from, expected.data(), to,
                                           1);
                        } else {
                            expected = clear_bytes;
                        }
                        wrong += std::memcmp(out.color.data() + at * out_bpp, expected.data(),
                                             out_bpp) != 0;
                    }
                }
                EXPECT_EQ(wrong, 0);
            }
        }
    }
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
