#include "tessera/composite/roi.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "test_images.hpp"

namespace tessera::composite {
namespace {

void set_rgba8(Image& image, int x, int y, std::uint8_t value) {
    const auto i = static_cast<std::size_t>(y * image.viewport.w + x);
    image.color[4 * i] = value;
}

// Brute force: every pixel compared with the clear value.
PixelViewport reference_roi(const Image& image) {
    const auto clear = clear_color_bytes(image.color_format, image.clear);
    const std::size_t bpp = bytes_per_pixel(image.color_format);
    PixelViewport box;
    for (int y = 0; y < image.viewport.h; ++y) {
        for (int x = 0; x < image.viewport.w; ++x) {
            const auto i = static_cast<std::size_t>(y * image.viewport.w + x);
            bool differs =
                bpp != 0 && std::memcmp(image.color.data() + i * bpp, clear.data(), bpp) != 0;
            if (image.has_depth()) {
                differs = differs || std::memcmp(&image.depth[i], &image.clear.depth, 4) != 0;
            }
            if (differs) box = unite(box, {x, y, 1, 1});
        }
    }
    return box;
}

TEST(Roi, BlankTilesHaveAnEmptyRegionOfInterest) {
    for (ColorFormat format : {ColorFormat::rgba8, ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        const Image image = make_image({5, 5, 67, 33}, format, true);
        EXPECT_EQ(detect_roi(image), PixelViewport{}) << to_string(format);
        EXPECT_EQ(detect_roi(image, 4), PixelViewport{}) << to_string(format);
    }
}

TEST(Roi, ZeroSizedImageHasAnEmptyRegionOfInterest) {
    EXPECT_TRUE(detect_roi(make_image({0, 0, 0, 0}, ColorFormat::rgba8, true)).empty());
}

TEST(Roi, OnePixelImage) {
    Image image = make_image({0, 0, 1, 1}, ColorFormat::rgba8, false);
    EXPECT_TRUE(detect_roi(image).empty());
    set_rgba8(image, 0, 0, 1);
    EXPECT_EQ(detect_roi(image), (PixelViewport{0, 0, 1, 1}));
}

TEST(Roi, SinglePixelsAtTheCornersOfOddSizedImages) {
    for (auto [w, h] : {std::pair{1, 17}, std::pair{17, 1}, std::pair{33, 31}, std::pair{35, 2}}) {
        for (auto [x, y] :
             {std::pair{0, 0}, std::pair{w - 1, 0}, std::pair{0, h - 1}, std::pair{w - 1, h - 1}}) {
            Image image = make_image({0, 0, w, h}, ColorFormat::rgba8, false);
            set_rgba8(image, x, y, 9);
            EXPECT_EQ(detect_roi(image), (PixelViewport{x, y, 1, 1})) << w << "x" << h;
        }
    }
}

TEST(Roi, DepthAloneMarksAPixel) {
    Image image = make_image({0, 0, 40, 20}, ColorFormat::rgba8, true);
    image.depth[static_cast<std::size_t>(7 * 40 + 30)] = 0.5f;
    EXPECT_EQ(detect_roi(image), (PixelViewport{30, 7, 1, 1}));
}

TEST(Roi, NaNAndNegativeZeroDifferFromTheClearValue) {
    Image image = make_image({0, 0, 8, 8}, ColorFormat::none, true, {{0, 0, 0, 0}, 0.f});
    image.depth[9] = -0.f;
    EXPECT_EQ(detect_roi(image), (PixelViewport{1, 1, 1, 1}));
    image.depth[9] = 0.f;
    image.depth[63] = std::nanf("");
    EXPECT_EQ(detect_roi(image), (PixelViewport{7, 7, 1, 1}));
}

TEST(Roi, NonZeroClearColorIsRespected) {
    const ClearValue grey{{0.5f, 0.5f, 0.5f, 1.f}, 1.f};
    for (ColorFormat format : {ColorFormat::rgba8, ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        Image image = make_image({0, 0, 20, 10}, format, false, grey);
        EXPECT_TRUE(detect_roi(image).empty()) << to_string(format);
        // Any byte of the last channel of one pixel.
        image.color[(3 * 20 + 4) * bytes_per_pixel(format) + bytes_per_pixel(format) - 1] ^= 1;
        EXPECT_EQ(detect_roi(image), (PixelViewport{4, 3, 1, 1})) << to_string(format);
    }
}

TEST(Roi, MatchesBruteForceOnSeededImagesForAnyThreadCount) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 40; ++trial) {
        const int w = 1 + static_cast<int>(rng() % 90);
        const int h = 1 + static_cast<int>(rng() % 70);
        const ColorFormat format = trial % 2 ? ColorFormat::rgba8 : ColorFormat::rgba32f;
        Image image = make_image({0, 0, w, h}, format, true);
        const int points = static_cast<int>(rng() % 4);
        for (int p = 0; p < points; ++p) {
            const auto i = static_cast<std::size_t>(rng() % static_cast<unsigned>(w * h));
            if (rng() % 2) {
                image.depth[i] = 0.25f;
            } else {
                image.color[i * bytes_per_pixel(format)] = 3;
            }
        }
        const PixelViewport expected = reference_roi(image);
        for (int threads : {1, 2, 3, 8}) {
            EXPECT_EQ(detect_roi(image, threads), expected) << "trial " << trial;
        }
    }
}

TEST(Roi, DepthBeyondTheColorBoxGrowsItOnEverySide) {
    // Depth is scanned after color, only outside the box color gave.
    const std::vector<std::pair<int, int>> beyond{{1, 20}, {58, 20}, {30, 2}, {30, 37}, {30, 20}};
    for (const auto& [x, y] : beyond) {
        Image image = make_image({0, 0, 60, 40}, ColorFormat::rgba8, true);
        for (int row = 15; row < 25; ++row) set_rgba8(image, 25, row, 9);
        set_rgba8(image, 35, 18, 9);
        image.depth[static_cast<std::size_t>(y * 60 + x)] = .5f;
        for (int threads : {1, 2, 5}) {
            EXPECT_EQ(detect_roi(image, threads), reference_roi(image))
                << "depth at " << x << "," << y << ", " << threads << " threads";
        }
    }
}

TEST(Roi, BlobImagesMatchBruteForce) {
    const Image image = testing::blob_image({0, 0, 301, 203}, ColorFormat::rgba8, true, 11);
    EXPECT_EQ(image.roi, reference_roi(image));
    EXPECT_FALSE(image.roi.empty());
}

// Pixels outside `within` are not read: garbage there (a buffer used
// before) changes nothing, and the box is the brute-force one of the
// pixels inside.
TEST(Roi, WithinARegionOnlyItsPixelsAreRead) {
    std::mt19937 rng(13);
    for (int trial = 0; trial < 40; ++trial) {
        const int w = 1 + static_cast<int>(rng() % 90);
        const int h = 1 + static_cast<int>(rng() % 70);
        const ColorFormat format = trial % 2 ? ColorFormat::rgba8 : ColorFormat::rgba16f;
        const int x = static_cast<int>(rng() % unsigned(w)),
                  y = static_cast<int>(rng() % unsigned(h));
        const PixelViewport within{x, y, 1 + static_cast<int>(rng() % unsigned(w - x)),
                                   1 + static_cast<int>(rng() % unsigned(h - y))};
        Image image = make_image({0, 0, w, h}, format, true);
        for (int p = 0; p < 3; ++p) {
            const int px = within.x + static_cast<int>(rng() % unsigned(within.w));
            const int py = within.y + static_cast<int>(rng() % unsigned(within.h));
            image.depth[static_cast<std::size_t>(py * w + px)] = 0.25f;
        }
        const PixelViewport expected = reference_roi(image);
        for (int py = 0; py < h; ++py) {
            for (int px = 0; px < w; ++px) {
                if (!intersect({px, py, 1, 1}, within).empty()) continue;
                image.depth[static_cast<std::size_t>(py * w + px)] = 0.5f;
                image.color[static_cast<std::size_t>(py * w + px) * bytes_per_pixel(format)] = 7;
            }
        }
        for (int threads : {1, 3}) {
            EXPECT_EQ(detect_roi(image, within, threads), expected) << "trial " << trial;
        }
    }
    const Image image = make_image({0, 0, 8, 8}, ColorFormat::rgba8, true);
    EXPECT_EQ(detect_roi(image, PixelViewport{}), PixelViewport{});
    EXPECT_THROW(detect_roi(image, {4, 4, 5, 1}), std::invalid_argument);
    EXPECT_THROW(detect_roi(image, {-1, 0, 2, 2}), std::invalid_argument);
}

TEST(Roi, ClearOutsideTheRegionOfInterestWritesTheClearValueThereAlone) {
    const ClearValue clear{{0.2f, 0.4f, 0.6f, 1}, 1};
    Image image = make_image({0, 0, 7, 5}, ColorFormat::rgba8, true, clear);
    for (auto& c : image.color) c = 9;
    for (auto& d : image.depth) d = 0.5f;
    image.roi = {2, 1, 3, 2};
    clear_outside_roi(image);
    const auto pattern = clear_color_bytes(ColorFormat::rgba8, clear);
    for (int y = 0; y < 5; ++y) {
        for (int x = 0; x < 7; ++x) {
            const bool in = !intersect({x, y, 1, 1}, image.roi).empty();
            const auto i = static_cast<std::size_t>(y * 7 + x);
            EXPECT_EQ(image.depth[i], in ? 0.5f : 1.0f) << x << "," << y;
            EXPECT_EQ(image.color[4 * i], in ? 9 : pattern[0]) << x << "," << y;
        }
    }
    image.roi = {};
    clear_outside_roi(image);
    EXPECT_EQ(detect_roi(image), PixelViewport{});
}

// Inside `within` only: the pixels outside it are left as they are, those
// of the region of interest too.
TEST(Roi, ClearOutsideTheRegionOfInterestWithinARegionWritesThereAlone) {
    const ClearValue clear{{0, 0, 0, 0}, 1};
    for (const PixelViewport roi : {PixelViewport{2, 1, 3, 2}, PixelViewport{0, 0, 1, 1},
                                    PixelViewport{5, 3, 2, 2}, PixelViewport{}}) {
        Image image = make_image({0, 0, 7, 5}, ColorFormat::rgba8, true, clear);
        for (auto& c : image.color) c = 9;
        for (auto& d : image.depth) d = 0.5f;
        image.roi = roi;
        const PixelViewport within{1, 1, 5, 3};
        clear_outside_roi(image, within);
        for (int y = 0; y < 5; ++y) {
            for (int x = 0; x < 7; ++x) {
                const bool cleared = !intersect({x, y, 1, 1}, within).empty() &&
                                     intersect({x, y, 1, 1}, roi).empty();
                const auto i = static_cast<std::size_t>(y * 7 + x);
                EXPECT_EQ(image.depth[i], cleared ? 1.0f : 0.5f) << x << "," << y;
                EXPECT_EQ(image.color[4 * i], cleared ? 0 : 9) << x << "," << y;
            }
        }
    }
}

TEST(Roi, UpdateRoiWritesTheImage) {
    Image image = make_image({0, 0, 4, 4}, ColorFormat::rgba8, false);
    set_rgba8(image, 2, 1, 5);
    update_roi(image);
    EXPECT_EQ(image.roi, (PixelViewport{2, 1, 1, 1}));
}

TEST(Roi, UniteAndIntersect) {
    EXPECT_EQ(unite({}, {1, 2, 3, 4}), (PixelViewport{1, 2, 3, 4}));
    EXPECT_EQ(unite({0, 0, 2, 2}, {4, 4, 1, 1}), (PixelViewport{0, 0, 5, 5}));
    EXPECT_EQ(unite({3, 3, 0, 5}, {}), PixelViewport{});
    EXPECT_EQ(intersect({0, 0, 4, 4}, {2, 2, 4, 4}), (PixelViewport{2, 2, 2, 2}));
    EXPECT_EQ(intersect({0, 0, 2, 2}, {2, 0, 2, 2}), PixelViewport{});
}

}  // namespace
}  // namespace tessera::composite
