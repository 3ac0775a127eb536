// The synthetic window with frames assembled into it (Window::replace):
// what a read then takes from the frame and what from the draw, in 8-bit
// and float planes, and a shared frame kept rather than copied.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "synthetic_window_tasks.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/render/image_pool.hpp"

namespace tessera::render {
namespace {

using namespace synthetic_test;

// A frame assembled into the window holds the window's clear value
// outside its region of interest, over whatever was drawn: a read takes its
// pixels from its region of interest alone, and the clear value around it.
// A frame of another clear value holds that one over all of its viewport.
TEST(SyntheticWindowTest, AnAssembledFrameIsReadWhereItsPictureLies) {
    const PixelViewport full{0, 0, 160, 120};
    SparseDisk sparse(full);
    Window& window = sparse.window;
    TaskStatistics& stats = sparse.stats;
    const composite::Image& disk = sparse.disk;
    auto read = [&] { return sparse.read(); };
    // Over the disk's lowest rows, a picture of a few pixels.
    const PixelViewport strip{0, 0, 160, 30};
    const PixelViewport picture{70, 2, 20, 5};
    ASSERT_FALSE(composite::intersect(disk.roi, strip).empty());
    composite::Image frame =
        composite::make_image(strip, composite::ColorFormat::rgba8, true, window.clear_value());
    for (int y = picture.y; y < picture.y + picture.h; ++y) {
        for (int x = picture.x; x < picture.x + picture.w; ++x) {
            const std::size_t p = std::size_t(y * strip.w + x);
            std::fill_n(&frame.color[4 * p], 4, std::uint8_t{0xFF});
            frame.depth[p] = .25f;
        }
    }
    composite::update_roi(frame);
    ASSERT_EQ(frame.roi, picture);
    window.replace(strip, frame);
    const auto seen = read();
    EXPECT_EQ(stats.pixels_read, std::size_t(composite::unite(disk.roi, picture).area()));
    const auto clear = composite::make_image({0, 0, 1, 1}, rgba8, true, window.clear_value());
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t p = std::size_t(y * full.w + x);
            const bool in_picture = x >= picture.x && x < picture.x + picture.w && y >= picture.y &&
                                    y < picture.y + picture.h;
            if (y >= strip.h) {
                ASSERT_EQ(word(seen, p), word(disk, p)) << x << "," << y;
                ASSERT_EQ(seen.depth[p], disk.depth[p]) << x << "," << y;
            } else {
                ASSERT_EQ(word(seen, p), in_picture ? 0xFFFFFFFFu : word(clear, 0))
                    << x << "," << y;
                ASSERT_EQ(seen.depth[p], in_picture ? .25f : clear.depth[0]) << x << "," << y;
            }
        }
    }
    // Another clear value: white over the whole strip.
    window.replace(
        strip, composite::make_image(strip, rgba8, false, composite::ClearValue{{1, 1, 1, 1}, 1}));
    const auto white = read();
    EXPECT_EQ(stats.pixels_read, std::size_t(composite::unite(disk.roi, strip).area()));
    EXPECT_EQ(word(white, 0), 0xFFFFFFFFu);
    EXPECT_EQ(word(white, std::size_t(29 * full.w + 159)), 0xFFFFFFFFu);
}

TEST(SyntheticWindowTest, ReplacedPixelsAreReadUntilTheNextDrawKeepsTheDrawnOnes) {
    const PixelViewport full{0, 0, 24, 16};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    const auto drawn = clear_and_draw(window, drawing(full));
    const PixelViewport region{4, 2, 8, 6};
    composite::Image white = composite::make_image(region, composite::ColorFormat::rgba8, false,
                                                   composite::ClearValue{{1, 1, 1, 1}, 1});
    window.replace(region, white);
    const auto assembled = window.capture(full, full, false, rgba8);
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t p = std::size_t(y * full.w + x);
            const bool in_region = x >= region.x && x < region.x + region.w && y >= region.y &&
                                   y < region.y + region.h;
            ASSERT_EQ(word(assembled, p), in_region ? 0xFFFFFFFFu : word(drawn, p))
                << x << "," << y;
        }
    }
    // A second frame over the first one's region, as binary swap does.
    const PixelViewport overlap{8, 4, 10, 8};
    window.replace(overlap, composite::make_image(overlap, composite::ColorFormat::rgba8, false,
                                                  composite::ClearValue{{1, 0, 0, 1}, 1}));
    EXPECT_EQ(word(window.capture(overlap, overlap, false, rgba8), 0), 0xFF0000FFu);
    // The same draw again keeps the picture drawn, not the assembled one.
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    EXPECT_TRUE(stats.unchanged);
    const auto again = window.capture(full, full, false, rgba8);
    EXPECT_EQ(again.color, drawn.color);
    // The whole window, with depth, as an assemble task replaces it.
    const auto depth_before = window.capture(full, full, true, rgba8).depth;
    window.replace(full, composite::make_image(full, composite::ColorFormat::rgba8, true,
                                               composite::ClearValue{{1, 1, 1, 1}, 0.5f}));
    const auto whole = window.capture(full, full, true, rgba8);
    EXPECT_EQ(word(whole, 0), 0xFFFFFFFFu);
    EXPECT_EQ(whole.depth[0], 0.5f);
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    EXPECT_TRUE(stats.unchanged);
    const auto restored = window.capture(full, full, true, rgba8);
    EXPECT_EQ(restored.color, drawn.color);
    EXPECT_EQ(restored.depth, depth_before);
    EXPECT_THROW(window.replace({20, 10, 8, 6}, white), std::invalid_argument);
}

// Float planes hold the drawn pattern widened from 8 bits, and the frames
// assembled into them as they came: a blend's half floats are not rounded
// to 8 bits until an 8-bit read.
TEST(SyntheticWindowTest, FloatPlanesHoldAssembledFloatFramesAsTheyCame) {
    constexpr auto rgba16f = composite::ColorFormat::rgba16f;
    const PixelViewport full{0, 0, 24, 16};
    Window eight(Backend::synthetic, full, scene_from(translucent_scene), "rgba8");
    Window window(Backend::synthetic, full, scene_from(translucent_scene), "float", rgba16f);
    auto read_float = [&] {
        PlanTask readback = task(TaskKind::readback, full);
        readback.color_format = rgba16f;
        TaskStatistics stats;
        return *window.execute(readback, stats);
    };
    const auto drawn = clear_and_draw(eight, drawing(full));
    clear_and_draw(window, drawing(full));
    EXPECT_TRUE(read_float().color == composite::convert_color(drawn, rgba16f).color);
    // A third of a level: no 8-bit value.
    const PixelViewport region{4, 2, 8, 6};
    const float third = (100.f + 1.f / 3) / 255.f;
    composite::Image wide =
        composite::make_image(region, composite::ColorFormat::rgba32f, false, window.clear_value());
    const float pixel[4] = {third, third, third, 1.f};
    for (std::size_t p = 0; p < std::size_t(region.area()); ++p) {
        std::memcpy(&wide.color[p * 16], pixel, 16);
    }
    composite::update_roi(wide);
    const composite::Image blended = composite::convert_color(wide, rgba16f);
    window.replace(region, blended);
    const auto kept = read_float();
    const std::size_t corner = std::size_t(region.y * full.w + region.x) * 8;
    EXPECT_EQ(std::memcmp(&kept.color[corner], blended.color.data(), 8), 0);
    const auto rounded = window.capture(full, full, false, rgba8);
    EXPECT_EQ(rounded.color[std::size_t(region.y * full.w + region.x) * 4], 100);
    // An 8-bit frame (a tile) reads in floats as its values widened.
    const PixelViewport tile{14, 8, 6, 5};
    const auto tile_pixels = clear_and_draw(eight, drawing(tile));
    window.replace(tile, tile_pixels);
    const auto widened = composite::convert_color(tile_pixels, rgba16f);
    const auto with_tile = read_float();
    for (int y = 0; y < tile.h; ++y) {
        EXPECT_EQ(std::memcmp(&with_tile.color[std::size_t((tile.y + y) * full.w + tile.x) * 8],
                              &widened.color[std::size_t(y * tile.w) * 8], std::size_t(tile.w) * 8),
                  0)
            << "row " << y;
    }
    EXPECT_TRUE(window.capture(tile, tile, false, rgba8).color == tile_pixels.color);
    // A draw of another picture is widened again; the same one keeps its.
    TaskStatistics stats;
    PlanTask moved = drawing(full);
    moved.view_matrix = core::look_at({0.3, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
    const auto drawn_moved = clear_and_draw(eight, moved);
    clear_and_draw(window, moved);
    EXPECT_TRUE(read_float().color == composite::convert_color(drawn_moved, rgba16f).color);
    window.replace(region, blended);
    clear_and_draw(window, moved);
    EXPECT_TRUE(read_float().color == composite::convert_color(drawn_moved, rgba16f).color);
}

TEST(SyntheticWindowTest, ASharedReplaceIsKeptNotCopiedUntilTheNextDraw) {
    const PixelViewport full{0, 0, 24, 16};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    const auto drawn =
        clear_and_draw(window, drawing(full), core::BufferMask(Buffer::color) | Buffer::depth);
    auto whole = std::make_shared<const composite::Image>(composite::make_image(
        full, composite::ColorFormat::rgba8, true, composite::ClearValue{{1, 1, 1, 1}, 0.5f}));
    window.replace(full, whole);
    EXPECT_EQ(whole.use_count(), 2);
    // A color-only frame over part of it: its color wins there, the depth
    // stays the whole frame's.
    const PixelViewport part{3, 5, 7, 4};
    window.replace(part, std::make_shared<const composite::Image>(
                             composite::make_image(part, composite::ColorFormat::rgba8, false,
                                                   composite::ClearValue{{1, 0, 0, 1}, 1})));
    const auto seen = window.capture(full, full, true, rgba8);
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t p = std::size_t(y * full.w + x);
            const bool in_part =
                x >= part.x && x < part.x + part.w && y >= part.y && y < part.y + part.h;
            ASSERT_EQ(word(seen, p), in_part ? 0xFF0000FFu : 0xFFFFFFFFu) << x << "," << y;
            ASSERT_EQ(seen.depth[p], 0.5f) << x << "," << y;
        }
    }
    // A part of the window read back takes the same pixels.
    const auto band = window.capture({0, 6, 24, 2}, {0, 6, 24, 2}, true, rgba8);
    EXPECT_EQ(word(band, 2), 0xFFFFFFFFu);
    EXPECT_EQ(word(band, 3), 0xFF0000FFu);
    EXPECT_EQ(word(band, 10), 0xFFFFFFFFu);
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    EXPECT_TRUE(stats.unchanged);
    EXPECT_EQ(whole.use_count(), 1);
    const auto restored = window.capture(full, full, true, rgba8);
    EXPECT_EQ(restored.color, drawn.color);
    EXPECT_EQ(restored.depth, drawn.depth);
    EXPECT_THROW(window.replace(full, std::shared_ptr<const composite::Image>()),
                 std::invalid_argument);
}

}  // namespace
}  // namespace tessera::render
