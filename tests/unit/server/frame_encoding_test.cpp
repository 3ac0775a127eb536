// Final images as files: PNG and JPEG, and the half-size frame of
// interaction.
#include "tessera/server/frame_encoding.hpp"

#include <gtest/gtest.h>
#include <spng.h>

#include <algorithm>
#include <memory>
#include <vector>

namespace tessera::server {
namespace {

composite::Image rgba(int w, int h) {
    composite::Image image;
    image.viewport = {0, 0, w, h};
    image.color_format = composite::ColorFormat::rgba8;
    image.color.resize(std::size_t(w) * std::size_t(h) * 4);
    for (std::size_t i = 0; i < image.color.size(); ++i) {
        image.color[i] = static_cast<std::uint8_t>(i * 37 % 256);
    }
    return image;
}

TEST(Halved, EachPixelIsTheRoundedMeanOfItsTwoByTwo) {
    const auto image = rgba(4, 2);
    const auto half = halved(image);
    ASSERT_EQ(half.viewport.w, 2);
    ASSERT_EQ(half.viewport.h, 1);
    for (int x = 0; x < 2; ++x) {
        for (int c = 0; c < 4; ++c) {
            auto at = [&](int px, int py) {
                return unsigned(image.color[std::size_t(py * 4 + px) * 4 + std::size_t(c)]);
            };
            const unsigned sum = at(2 * x, 0) + at(2 * x + 1, 0) + at(2 * x, 1) + at(2 * x + 1, 1);
            EXPECT_EQ(half.color[std::size_t(x) * 4 + std::size_t(c)], (sum + 2) / 4);
        }
    }
}

TEST(Halved, OddSizesRoundUpAndRepeatTheLastRowAndColumn) {
    auto image = rgba(3, 3);
    const auto half = halved(image);
    EXPECT_EQ(half.viewport.w, 2);
    EXPECT_EQ(half.viewport.h, 2);
    // The corner pixel averages with itself alone.
    const std::size_t corner = (2 * 3 + 2) * 4;
    for (int c = 0; c < 4; ++c) {
        EXPECT_EQ(half.color[(1 * 2 + 1) * 4 + std::size_t(c)],
                  image.color[corner + std::size_t(c)]);
    }
}

TEST(Halved, AFlatImageStaysFlat) {
    auto image = rgba(5, 4);
    std::fill(image.color.begin(), image.color.end(), 200);
    const auto half = halved(image);
    for (const auto v : half.color) EXPECT_EQ(v, 200);
}

// The PNG's pixels, top row first as the file holds them, read back with
// libspng's decoder.
std::vector<std::uint8_t> decode_png(const std::vector<std::uint8_t>& png, int& w, int& h) {
    std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(0), spng_ctx_free);
    EXPECT_EQ(spng_set_png_buffer(ctx.get(), png.data(), png.size()), 0);
    spng_ihdr ihdr{};
    EXPECT_EQ(spng_get_ihdr(ctx.get(), &ihdr), 0);
    w = int(ihdr.width);
    h = int(ihdr.height);
    EXPECT_EQ(ihdr.bit_depth, 8);
    EXPECT_EQ(ihdr.color_type, SPNG_COLOR_TYPE_TRUECOLOR_ALPHA);
    std::size_t size = 0;
    EXPECT_EQ(spng_decoded_image_size(ctx.get(), SPNG_FMT_RGBA8, &size), 0);
    std::vector<std::uint8_t> pixels(size);
    EXPECT_EQ(spng_decode_image(ctx.get(), pixels.data(), size, SPNG_FMT_RGBA8, 0), 0);
    return pixels;
}

TEST(EncodePng, HoldsEveryPixelLosslesslyWithTheTopRowFirst) {
    const auto image = rgba(5, 3);
    int w = 0, h = 0;
    const auto pixels = decode_png(encode_png(image), w, h);
    ASSERT_EQ(w, 5);
    ASSERT_EQ(h, 3);
    ASSERT_EQ(pixels.size(), image.color.size());
    const std::size_t stride = 5 * 4;
    for (int y = 0; y < 3; ++y) {
        // Images keep rows bottom-up: the file's first row is the image's last.
        const std::size_t file = std::size_t(y) * stride;
        const std::size_t kept = std::size_t(2 - y) * stride;
        EXPECT_TRUE(std::equal(pixels.begin() + std::ptrdiff_t(file),
                               pixels.begin() + std::ptrdiff_t(file + stride),
                               image.color.begin() + std::ptrdiff_t(kept)))
            << "file row " << y;
    }
}

TEST(Encode, RefusesImagesWithoutColor) {
    composite::Image empty;
    EXPECT_THROW(encode_png(empty), std::invalid_argument);
    EXPECT_THROW(encode_jpeg(rgba(2, 2), 0), std::invalid_argument);
    EXPECT_THROW(halved(empty), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::server
