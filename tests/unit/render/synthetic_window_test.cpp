// The synthetic backend: a window without GL whose draws are a pattern of
// the destination coordinates, view matrix and data range, so that every
// decomposition of a frame assembles into the single channel's image
// (synthetic_pipeline_test.cpp runs the decompositions).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>

#include "synthetic_window_tasks.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render {
namespace {

using ::testing::HasSubstr;
using namespace synthetic_test;

TEST(SyntheticWindowTest, BackendIsNamedSyntheticAndHasNoGlContext) {
    EXPECT_EQ(parse_backend("synthetic"), Backend::synthetic);
    EXPECT_EQ(to_string(Backend::synthetic), "synthetic");
    try {
        create_context(Backend::synthetic, 16, 16, "none");
        FAIL() << "a synthetic GL context was made";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("the synthetic backend has no GL context"));
    }
    Window window(Backend::synthetic, {0, 0, 16, 16}, scene_from(opaque_scene), "synthetic");
    EXPECT_EQ(window.backend(), Backend::synthetic);
}

TEST(SyntheticWindowTest, RefusesAnEmptyWindowAndNonFiniteViewsByName) {
    const auto scene = scene_from(opaque_scene);
    try {
        Window window(Backend::synthetic, {0, 0, 0, 16}, scene, "empty");
        FAIL() << "an empty window was made";
    } catch (const std::invalid_argument& e) {
        EXPECT_STREQ(e.what(), "synthetic window: size 0x16 must be positive");
    }
    Window window(Backend::synthetic, {0, 0, 16, 16}, scene, "test");
    PlanTask broken = drawing({0, 0, 16, 16});
    broken.view_matrix[13] = std::numeric_limits<double>::quiet_NaN();
    TaskStatistics stats;
    try {
        window.execute(broken, stats);
        FAIL() << "a NaN view was drawn";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("view matrix entry 13"));
    }
    EXPECT_THROW(window.execute(drawing({0, 0, 16, 16}, {-0.5, 1}), stats), std::invalid_argument);
}

TEST(SyntheticWindowTest, AClearedWindowReadsBackTheSceneClearValue) {
    const PixelViewport full{0, 0, 20, 10};
    Window opaque(Backend::synthetic, full, scene_from(opaque_scene), "opaque");
    TaskStatistics stats;
    opaque.execute(task(TaskKind::clear, full), stats);
    const auto image = *opaque.execute(
        task(TaskKind::readback, full, core::BufferMask(Buffer::color) | Buffer::depth), stats);
    EXPECT_EQ(opaque.clear_value().color, (std::array<float, 4>{0, 0, 0.2f, 1}));
    for (std::size_t p = 0; p < std::size_t(full.area()); ++p) {
        ASSERT_EQ(word(image, p), 0xFF330000u) << "pixel " << p;
        ASSERT_EQ(image.depth[p], 1.f) << "pixel " << p;
    }
    EXPECT_TRUE(image.roi.empty());
    Window translucent(Backend::synthetic, full, scene_from(translucent_scene), "translucent");
    EXPECT_EQ(translucent.clear_value(), composite::ClearValue{});
}

// The compositing bench's images: with dense coverage every range fills
// every pixel, at depths that differ between ranges, so the depth test has
// work everywhere; sparse coverage keeps that inside a quarter of the window.
TEST(SyntheticWindowTest, DenseCoverageFillsEveryPixelAtDepthsThatDifferByRange) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::synthetic, full,
                  scene_from(R"({"synthetic_coverage": "dense", "meshes": [{}]})"), "dense");
    const core::BufferMask both = core::BufferMask(Buffer::color) | Buffer::depth;
    const auto near_half = clear_and_draw(window, drawing(full, {0, .5}), both);
    const auto far_half = clear_and_draw(window, drawing(full, {.5, 1}), both);
    std::size_t differ = 0;
    for (std::size_t p = 0; p < std::size_t(full.area()); ++p) {
        ASSERT_LT(near_half.depth[p], 1.f) << "pixel " << p;
        ASSERT_LT(far_half.depth[p], 1.f) << "pixel " << p;
        differ += near_half.depth[p] != far_half.depth[p];
    }
    // 8x8 cells of 48 hashed depths each way: all but a chance tie differ.
    EXPECT_GT(differ, std::size_t(full.area()) * 9 / 10);
}

TEST(SyntheticWindowTest, SparseCoverageFillsADiskOfAQuarterOfTheWindow) {
    const PixelViewport full{0, 0, 160, 120};
    Window window(Backend::synthetic, full, scene_from(sparse_scene), "sparse");
    const auto image =
        clear_and_draw(window, drawing(full, {0, .25}), core::BufferMask(Buffer::depth));
    const auto drawn =
        std::count_if(image.depth.begin(), image.depth.end(), [](float z) { return z < 1.f; });
    // A disk rasterized to whole pixels: within 2 % of a quarter.
    EXPECT_NEAR(double(drawn) / double(full.area()), .25, .02);
    EXPECT_EQ(image.depth.front(), 1.f) << "a corner is inside the disk";
    EXPECT_LT(image.depth[std::size_t(60 * 160 + 80)], 1.f) << "the middle is outside";
}

// Only the pixels the draws since the last clear may have touched are
// read; the others are written as the clear value. A clear of part of them
// keeps the rest read.
TEST(SyntheticWindowTest, ReadbackReadsOnlyWhatTheDrawsAndFramesSinceTheClearTouched) {
    const PixelViewport full{0, 0, 160, 120};
    SparseDisk sparse(full);
    Window& window = sparse.window;
    TaskStatistics& stats = sparse.stats;
    const composite::Image& disk = sparse.disk;
    auto read = [&] { return sparse.read(); };
    // The disk's bounding square, a quarter of the window times 4 / pi.
    EXPECT_EQ(stats.pixels_read, std::size_t(disk.roi.area()));
    EXPECT_NEAR(double(stats.pixels_read) / double(full.area()), 1 / std::numbers::pi, .02);

    const PixelViewport left{0, 0, 80, 120};
    window.execute(task(TaskKind::clear, left), stats);
    const auto right_half = read();
    EXPECT_EQ(stats.pixels_read, std::size_t(disk.roi.area())) << "what the clear kept is read";
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t p = std::size_t(y * full.w + x);
            if (x < left.w) {
                ASSERT_EQ(right_half.depth[p], 1.f) << x << "," << y;
                ASSERT_EQ(word(right_half, p),
                          word(composite::make_image({0, 0, 1, 1}, composite::ColorFormat::rgba8,
                                                     false, window.clear_value()),
                               0))
                    << x << "," << y;
            } else {
                ASSERT_EQ(right_half.depth[p], disk.depth[p]) << x << "," << y;
                ASSERT_EQ(word(right_half, p), word(disk, p)) << x << "," << y;
            }
        }
    }

    window.execute(task(TaskKind::clear, full), stats);
    const auto cleared = read();
    EXPECT_EQ(stats.pixels_read, 0u);
    EXPECT_TRUE(cleared.roi.empty());
    EXPECT_EQ(cleared.depth, composite::ImageBuffer<float>(std::size_t(full.area()), 1.f));

    // A frame assembled into the window is read where it lies.
    const PixelViewport corner{0, 0, 10, 10};
    auto frame = composite::make_image(corner, composite::ColorFormat::rgba8, true);
    std::fill(frame.depth.begin(), frame.depth.end(), .5f);
    composite::update_roi(frame);
    window.replace(corner, frame);
    const auto assembled = read();
    EXPECT_EQ(stats.pixels_read, std::size_t(corner.area()));
    EXPECT_EQ(assembled.roi, corner);
    EXPECT_EQ(assembled.depth[0], .5f);
}

// Buffers of an earlier frame hold the clear value outside that frame's
// region of interest: a read into them writes it only inside, over what
// that frame drew, and is the read into new buffers.
TEST(SyntheticWindowTest, AReadIntoBuffersOfAnEarlierFrameClearsWhatThatFrameDrew) {
    const PixelViewport full{0, 0, 160, 120};
    Window window(Backend::synthetic, full, scene_from(sparse_scene), "sparse");
    const PlanTask readback =
        task(TaskKind::readback, full, core::BufferMask(Buffer::color) | Buffer::depth);
    const ImageShape shape = window.shape_of(readback);
    ImagePool pool;
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    composite::Image disk = *window.execute(readback, stats, pool.take(shape));
    ASSERT_FALSE(disk.roi.empty());
    const std::uint8_t* buffers = disk.color.data();
    pool.give(std::move(disk));

    // The disk lies apart from this corner: the frame is all background.
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing({0, 0, 40, 30}), stats);
    const composite::Image corner = *window.execute(readback, stats, pool.take(shape));
    EXPECT_EQ(corner.color.data(), buffers) << "the pool's buffers were not used";
    EXPECT_TRUE(corner.roi.empty());
    const composite::Image fresh = *window.execute(readback, stats);
    EXPECT_EQ(corner.color, fresh.color);
    EXPECT_EQ(corner.depth, fresh.depth);
}

TEST(SyntheticWindowTest, DrawFillsOnlyTheViewportOpaqueWithDepthInsideTheFrustum) {
    const PixelViewport full{0, 0, 40, 30};
    const PixelViewport tile{8, 5, 17, 11};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(tile), stats);
    EXPECT_FALSE(stats.unchanged);
    EXPECT_EQ(stats.samples, 0);
    const auto image = *window.execute(
        task(TaskKind::readback, full, core::BufferMask(Buffer::color) | Buffer::depth), stats);
    std::size_t distinct_from_clear = 0;
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t p = std::size_t(y * full.w + x);
            const bool in_tile =
                x >= tile.x && x < tile.x + tile.w && y >= tile.y && y < tile.y + tile.h;
            EXPECT_EQ(image.color[p * 4 + 3], 255) << x << "," << y;
            if (in_tile) {
                EXPECT_GE(image.depth[p], 0.25f) << x << "," << y;
                EXPECT_LE(image.depth[p], 0.75f) << x << "," << y;
                distinct_from_clear += word(image, p) != 0xFF330000u;
            } else {
                EXPECT_EQ(word(image, p), 0xFF330000u) << x << "," << y;
                EXPECT_EQ(image.depth[p], 1.f) << x << "," << y;
            }
        }
    }
    EXPECT_EQ(distinct_from_clear, std::size_t(tile.area()));
    EXPECT_EQ(image.roi, tile);
}

// The property the decompositions rely on: a pixel's value depends on where
// it lands in the destination, not on the window or viewport drawing it.
TEST(SyntheticWindowTest, ATileDrawnElsewhereEqualsTheSameRegionOfTheWholeDraw) {
    const PixelViewport full{0, 0, 53, 41};
    const auto scene = scene_from(opaque_scene);
    Window whole(Backend::synthetic, full, scene, "whole");
    const auto reference = clear_and_draw(whole, drawing(full));

    const PixelViewport destination{21, 13, 19, 17};
    Window part(Backend::synthetic, {0, 0, 30, 20}, scene, "part");
    PlanTask tile = drawing({2, 1, destination.w, destination.h});
    tile.destination_viewport = destination;
    const auto image = clear_and_draw(part, tile);
    ASSERT_EQ(image.viewport, destination);
    for (int y = 0; y < destination.h; ++y) {
        for (int x = 0; x < destination.w; ++x) {
            const std::size_t from = std::size_t((destination.y + y) * full.w + destination.x + x);
            ASSERT_EQ(word(image, std::size_t(y * destination.w + x)), word(reference, from))
                << x << "," << y;
        }
    }
}

TEST(SyntheticWindowTest, RangesDrawDisjointPixelsThatTogetherAreTheWholeDraw) {
    const PixelViewport full{0, 0, 64, 48};
    const auto scene = scene_from(opaque_scene);
    Window whole(Backend::synthetic, full, scene, "whole");
    const auto reference = clear_and_draw(whole, drawing(full));
    std::vector<int> drawn(std::size_t(full.area()), 0);
    for (const core::Range range : {core::Range{0, .3}, {.3, .7}, {.7, 1}}) {
        Window window(Backend::synthetic, full, scene, "range");
        const auto image = clear_and_draw(window, drawing(full, range),
                                          core::BufferMask(Buffer::color) | Buffer::depth);
        std::size_t count = 0;
        for (std::size_t p = 0; p < drawn.size(); ++p) {
            if (image.depth[p] < 1.f) {
                ++drawn[p];
                ++count;
                ASSERT_EQ(word(image, p), word(reference, p)) << "pixel " << p;
            } else {
                ASSERT_EQ(word(image, p), 0xFF330000u) << "pixel " << p;
            }
        }
        // 8x8 cells hashed to data values: each range holds about its share
        // of the 48 cells, and none is empty.
        EXPECT_GT(count, 0u) << range.start;
        EXPECT_LT(count, drawn.size()) << range.start;
    }
    EXPECT_TRUE(std::all_of(drawn.begin(), drawn.end(), [](int n) { return n == 1; }))
        << "a pixel drawn by no range or by two";
}

TEST(SyntheticWindowTest, TranslucentScenesDrawPremultipliedColorBelowFullAlpha) {
    const PixelViewport full{0, 0, 32, 24};
    Window window(Backend::synthetic, full, scene_from(translucent_scene), "test");
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    const auto image = *window.execute(task(TaskKind::readback, full), stats);
    EXPECT_TRUE(stats.alpha);
    for (std::size_t p = 0; p < std::size_t(full.area()); ++p) {
        const std::uint8_t* c = &image.color[p * 4];
        ASSERT_GT(c[3], 0) << "pixel " << p;
        ASSERT_LT(c[3], 255) << "pixel " << p;
        for (int k = 0; k < 3; ++k) ASSERT_LE(c[k], c[3]) << "pixel " << p << " not premultiplied";
    }
}

TEST(SyntheticWindowTest, ReadsBackOnlyTheBuffersTheTaskNames) {
    const PixelViewport full{0, 0, 16, 12};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    TaskStatistics stats;
    window.execute(drawing(full), stats);
    const auto color = *window.execute(task(TaskKind::readback, full), stats);
    EXPECT_TRUE(stats.color);
    EXPECT_FALSE(stats.depth);
    EXPECT_FALSE(stats.alpha) << "alpha kept for an opaque scene";
    EXPECT_TRUE(color.has_color());
    EXPECT_FALSE(color.has_depth());
    const auto depth = *window.execute(task(TaskKind::readback, full, Buffer::depth), stats);
    EXPECT_FALSE(stats.color);
    EXPECT_TRUE(stats.depth);
    EXPECT_FALSE(depth.has_color());
    EXPECT_TRUE(depth.has_depth());
}

TEST(SyntheticWindowTest, AnUnchangedDrawKeepsItsPictureAndACameraChangeRedraws) {
    const PixelViewport full{0, 0, 48, 32};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    TaskStatistics first, second, moved;
    const auto a = clear_and_draw(window, drawing(full));
    window.execute(task(TaskKind::clear, full), first);
    window.execute(drawing(full), second);
    EXPECT_TRUE(second.unchanged);
    const auto b = *window.execute(task(TaskKind::readback, full), second);
    EXPECT_EQ(a.color, b.color);

    PlanTask orbit = drawing(full);
    orbit.view_matrix = core::look_at({0.3, 0.1, 2.2}, {0, 0, 0}, {0, 1, 0});
    window.execute(task(TaskKind::clear, full), moved);
    window.execute(orbit, moved);
    EXPECT_FALSE(moved.unchanged);
    const auto c = *window.execute(task(TaskKind::readback, full), moved);
    EXPECT_NE(a.color, c.color) << "the camera moved and the picture did not";
}

// Buffers a pool hands out hold an earlier frame's pixels: a read into
// them must write every pixel, drawn, cleared or assembled.
TEST(SyntheticWindowTest, AReadIntoUsedBuffersEqualsAReadIntoNewOnes) {
    const PixelViewport full{0, 0, 40, 24};
    Window window(Backend::synthetic, full, scene_from(opaque_scene), "test");
    const core::BufferMask both = core::BufferMask(Buffer::color) | Buffer::depth;
    // Half the data range: cleared pixels between the drawn cells.
    clear_and_draw(window, drawing(full, {0, 0.5}), both);
    const PixelViewport tile{8, 4, 24, 12};
    PlanTask readback = task(TaskKind::readback, tile, both);
    readback.destination_viewport = {108, 104, 24, 12};
    auto check = [&](const char* when) {
        test::expect_reads_into_used_buffers_as_into_new(window, readback, when);
        TaskStatistics stats;
        const composite::Image fresh = *window.execute(readback, stats);
        ImagePool pool;
        pool.give(composite::make_image(readback.destination_viewport,
                                        composite::ColorFormat::rgba8, true,
                                        composite::ClearValue{{0.3f, 0.6f, 0.9f, 1}, 0.125f}));
        const composite::Image captured = window.capture(
            tile, tile, true, rgba8, pool.take(window.capture_shape(tile, tile, true, rgba8)));
        EXPECT_EQ(captured.color, fresh.color) << when;
        EXPECT_EQ(captured.depth, fresh.depth) << when;
    };
    check("drawn");
    // Buffers of another shape are refused by name, not read past.
    TaskStatistics refused;
    EXPECT_THAT(
        [&] {
            window.execute(
                readback, refused,
                composite::make_image({0, 0, 4, 4}, composite::ColorFormat::rgba8, true));
        },
        ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("window readback")));
    // An assembled frame over part of the tile, color only.
    const PixelViewport part{12, 6, 10, 5};
    window.replace(part, composite::make_image(part, composite::ColorFormat::rgba8, false,
                                               composite::ClearValue{{1, 0, 0, 1}, 1}));
    check("assembled");
}

}  // namespace
}  // namespace tessera::render
