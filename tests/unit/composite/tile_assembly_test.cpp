#include "tessera/composite/tile_assembly.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

#include "tessera/composite/roi.hpp"
#include "test_images.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::uint8_t red_at(const Image& image, int x, int y) {
    const int lx = x - image.viewport.x;
    const int ly = y - image.viewport.y;
    return image.color[4 * static_cast<std::size_t>(ly * image.viewport.w + lx)];
}

TEST(TileAssembly, PlacesTheTileAtItsOffset) {
    Image tile = make_image({3, 2, 4, 3}, ColorFormat::rgba8, true);
    for (std::size_t i = 0; i < 12; ++i) {
        tile.color[4 * i] = static_cast<std::uint8_t>(10 + i);
        tile.depth[i] = 0.5f;
    }
    update_roi(tile);
    Image destination = make_image({0, 0, 10, 8}, ColorFormat::rgba8, true);
    assemble_tile(tile, destination);
    EXPECT_EQ(red_at(destination, 3, 2), 10);
    EXPECT_EQ(red_at(destination, 6, 4), 21);
    EXPECT_EQ(red_at(destination, 2, 2), 0);
    EXPECT_EQ(destination.depth[static_cast<std::size_t>(4 * 10 + 6)], 0.5f);
    EXPECT_EQ(destination.roi, (PixelViewport{3, 2, 4, 3}));
    EXPECT_EQ(destination.roi, detect_roi(destination));
}

TEST(TileAssembly, ClipsToTheDestination) {
    Image tile = make_image({-2, 6, 5, 5}, ColorFormat::rgba8, false);
    for (auto& byte : tile.color) byte = 7;
    update_roi(tile);
    Image destination = make_image({0, 0, 8, 8}, ColorFormat::rgba8, false);
    assemble_tile(tile, destination);
    EXPECT_EQ(destination.roi, (PixelViewport{0, 6, 3, 2}));
    EXPECT_EQ(detect_roi(destination), destination.roi);
}

TEST(TileAssembly, TileOutsideTheDestinationChangesNothing) {
    Image tile = testing::blob_image({100, 100, 8, 8}, ColorFormat::rgba8, false, 3);
    Image destination = make_image({0, 0, 8, 8}, ColorFormat::rgba8, false);
    const Image before = destination;
    assemble_tile(tile, destination);
    EXPECT_EQ(destination.color, before.color);
    EXPECT_TRUE(destination.roi.empty());
}

TEST(TileAssembly, BlankTileClearsWhatTheDestinationHeld) {
    Image destination = testing::blob_image({0, 0, 16, 16}, ColorFormat::rgba8, true, 5);
    const Image blank = make_image({0, 0, 16, 8}, ColorFormat::rgba8, true);
    assemble_tile(blank, destination);
    const Image cleared = make_image({0, 0, 16, 16}, ColorFormat::rgba8, true);
    for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 16; ++x) EXPECT_EQ(red_at(destination, x, y), 0);
    }
    EXPECT_EQ(std::vector<float>(destination.depth.begin(), destination.depth.begin() + 128),
              std::vector<float>(cleared.depth.begin(), cleared.depth.begin() + 128));
}

TEST(TileAssembly, OddSizedTilesTileTheDestinationExactly) {
    const Image source = testing::blob_image({0, 0, 37, 29}, ColorFormat::rgba32f, true, 9);
    Image destination = make_image({0, 0, 37, 29}, ColorFormat::rgba32f, true);
    for (const PixelViewport region : {PixelViewport{0, 0, 13, 29}, PixelViewport{13, 0, 24, 11},
                                       PixelViewport{13, 11, 24, 18}}) {
        assemble_tile(extract_tile(source, region), destination, 3);
    }
    EXPECT_EQ(destination.color, source.color);
    EXPECT_EQ(destination.depth, source.depth);
    EXPECT_EQ(detect_roi(destination), source.roi);
}

TEST(TileAssembly, ExtractTileKeepsTheRegionOfInterest) {
    Image source = make_image({10, 20, 30, 30}, ColorFormat::rgba8, false);
    source.color[4 * static_cast<std::size_t>(5 * 30 + 6)] = 200;  // local (6, 5)
    update_roi(source);
    const Image tile = extract_tile(source, {12, 22, 10, 10});
    EXPECT_EQ(tile.viewport, (PixelViewport{12, 22, 10, 10}));
    EXPECT_EQ(tile.roi, (PixelViewport{4, 3, 1, 1}));
    EXPECT_EQ(red_at(tile, 16, 25), 200);
    const Image empty = extract_tile(source, {0, 0, 5, 5});
    EXPECT_EQ(empty.viewport.area(), 0);
    EXPECT_NO_THROW(validate(empty, "test"));
}

TEST(TileAssembly, ExtractTileOfFullRowsCopiesThemWhole) {
    Image source = make_image({4, 6, 9, 10}, ColorFormat::rgba8, true);
    for (std::size_t i = 0; i < source.color.size(); ++i) {
        source.color[i] = static_cast<std::uint8_t>(i);
    }
    for (std::size_t i = 0; i < source.depth.size(); ++i) {
        source.depth[i] = static_cast<float>(i) / 100.f;
    }
    update_roi(source);
    ASSERT_EQ(source.roi, (PixelViewport{0, 0, 9, 10}));
    const Image band = extract_tile(source, {0, 9, 100, 4});
    EXPECT_EQ(band.viewport, (PixelViewport{4, 9, 9, 4}));
    EXPECT_EQ(band.roi, (PixelViewport{0, 0, 9, 4}));
    EXPECT_EQ(band.color, std::vector<std::uint8_t>(source.color.begin() + 3 * 9 * 4,
                                                    source.color.begin() + 7 * 9 * 4));
    EXPECT_EQ(band.depth,
              std::vector<float>(source.depth.begin() + 3 * 9, source.depth.begin() + 7 * 9));
}

TEST(TileAssembly, ThreadCountDoesNotChangeTheResult) {
    const Image tile = testing::blob_image({3, 5, 120, 90}, ColorFormat::rgba8, true, 21);
    Image one = make_image({0, 0, 128, 100}, ColorFormat::rgba8, true);
    Image four = one;
    assemble_tile(tile, one, 1);
    assemble_tile(tile, four, 4);
    EXPECT_EQ(one.color, four.color);
    EXPECT_EQ(one.depth, four.depth);
}

TEST(TileAssembly, ABorrowedTileIsReadWhereItLies) {
    const Image own = testing::blob_image({5, 3, 17, 11}, ColorFormat::rgba8, true, 9);
    const Image borrowed = testing::lent(own);
    Image expected = make_image({0, 0, 30, 20}, ColorFormat::rgba8, true);
    assemble_tile(own, expected);
    Image out = make_image({0, 0, 30, 20}, ColorFormat::rgba8, true);
    assemble_tile(borrowed, out);
    EXPECT_EQ(out.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(out, expected));
    EXPECT_TRUE(testing::still_lent(borrowed));
}

TEST(TileAssembly, RefusesMismatchedFormats) {
    const Image tile = make_image({0, 0, 2, 2}, ColorFormat::rgba8, false);
    Image destination = make_image({0, 0, 2, 2}, ColorFormat::rgba32f, false);
    try {
        assemble_tile(tile, destination);
        FAIL() << "assembled rgba8 into rgba32f";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("tile has rgba8, destination has rgba32f"));
    }
    Image with_depth = make_image({0, 0, 2, 2}, ColorFormat::rgba8, true);
    EXPECT_THROW(assemble_tile(tile, with_depth), std::invalid_argument);
}

TEST(TileAssembly, RefusesATileWithABrokenBuffer) {
    Image tile = make_image({0, 0, 2, 2}, ColorFormat::rgba8, false);
    tile.color.resize(3);
    Image destination = make_image({0, 0, 2, 2}, ColorFormat::rgba8, false);
    EXPECT_THROW(assemble_tile(tile, destination), std::invalid_argument);
}

// A color-only tile into an image with depth and of another format: the
// overlap's color converted, the depth left as it was, the region grown.
TEST(PlaceColor, ConvertsTheOverlapsColorAndLeavesDepth) {
    Image tile = make_image({2, 1, 3, 2}, ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < tile.color.size(); ++i) tile.color[i] = std::uint8_t(51 * (i % 6));
    update_roi(tile);
    Image into = make_image({0, 0, 4, 4}, ColorFormat::rgba32f, true);
    for (auto& d : into.depth) d = .25f;
    const Image before = into;
    place_color(tile, into);
    const Image tile_as_float = convert_color(tile, ColorFormat::rgba32f);
    for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 4; ++x) {
            const std::size_t at = std::size_t(y) * 4 + std::size_t(x);
            EXPECT_EQ(into.depth[at], .25f) << x << "," << y;
            const bool inside = x >= 2 && x < 4 && y >= 1 && y < 3;
            for (std::size_t c = 0; c < 16; ++c) {
                const std::uint8_t expected =
                    inside ? tile_as_float
                                 .color[(std::size_t(y - 1) * 3 + std::size_t(x - 2)) * 16 + c]
                           : before.color[at * 16 + c];
                ASSERT_EQ(into.color[at * 16 + c], expected) << x << "," << y << " byte " << c;
            }
        }
    }
    EXPECT_EQ(into.roi, (PixelViewport{2, 1, 2, 2}));
}

}  // namespace
}  // namespace tessera::composite
