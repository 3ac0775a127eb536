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

#include "tessera/composite/roi.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/window.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using core::Buffer;
using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;
using ::testing::HasSubstr;

using test::scene_from;

constexpr auto rgba8 = composite::ColorFormat::rgba8;

const char* opaque_scene = R"({"background": [0, 0, 0.2], "meshes": [{"triangles": 200}]})";
const char* translucent_scene = R"({"background": [0.1, 0.1, 0.1], "effects": ["transparency"],
    "meshes": [{"triangles": 200, "opacity": 0.5}]})";

PlanTask task(TaskKind kind, PixelViewport pixel_viewport,
              core::BufferMask buffers = Buffer::color) {
    PlanTask t;
    t.kind = kind;
    t.pixel_viewport = pixel_viewport;
    t.destination_viewport = pixel_viewport;
    t.view_matrix = core::look_at({0, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
    t.buffers = buffers;
    return t;
}

PlanTask drawing(PixelViewport pixel_viewport, core::Range range = {0, 1}) {
    PlanTask t = task(TaskKind::draw, pixel_viewport);
    t.range = range;
    return t;
}

composite::Image clear_and_draw(Window& window, const PlanTask& draw,
                                core::BufferMask buffers = Buffer::color) {
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, draw.pixel_viewport), stats);
    window.execute(draw, stats);
    PlanTask readback = draw;
    readback.kind = TaskKind::readback;
    readback.buffers = buffers;
    return *window.execute(readback, stats);
}

std::uint32_t word(const composite::Image& image, std::size_t pixel) {
    const std::uint8_t* p = &image.color[pixel * 4];
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
}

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
    Window window(Backend::synthetic, full,
                  scene_from(R"({"synthetic_coverage": "sparse", "meshes": [{}]})"), "sparse");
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
    Window window(Backend::synthetic, full,
                  scene_from(R"({"synthetic_coverage": "sparse", "meshes": [{}]})"), "sparse");
    const core::BufferMask both = core::BufferMask(Buffer::color) | Buffer::depth;
    TaskStatistics stats;
    auto read = [&] {
        stats = {};
        return *window.execute(task(TaskKind::readback, full, both), stats);
    };
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    const auto disk = read();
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

// A frame assembled into the window holds the window's clear value
// outside its region of interest, over whatever was drawn: a read takes its
// pixels from its region of interest alone, and the clear value around it.
// A frame of another clear value holds that one over all of its viewport.
TEST(SyntheticWindowTest, AnAssembledFrameIsReadWhereItsPictureLies) {
    const PixelViewport full{0, 0, 160, 120};
    Window window(Backend::synthetic, full,
                  scene_from(R"({"synthetic_coverage": "sparse", "meshes": [{}]})"), "sparse");
    const core::BufferMask both = core::BufferMask(Buffer::color) | Buffer::depth;
    TaskStatistics stats;
    auto read = [&] {
        stats = {};
        return *window.execute(task(TaskKind::readback, full, both), stats);
    };
    window.execute(task(TaskKind::clear, full), stats);
    window.execute(drawing(full), stats);
    const auto disk = read();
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

// Buffers of an earlier frame hold the clear value outside that frame's
// region of interest: a read into them writes it only inside, over what
// that frame drew, and is the read into new buffers.
TEST(SyntheticWindowTest, AReadIntoBuffersOfAnEarlierFrameClearsWhatThatFrameDrew) {
    const PixelViewport full{0, 0, 160, 120};
    Window window(Backend::synthetic, full,
                  scene_from(R"({"synthetic_coverage": "sparse", "meshes": [{}]})"), "sparse");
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
