#include "tessera/render/window.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <barrier>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "tessera/composite/roi.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/render/scene.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using core::Buffer;
using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;
using test::blobs;
using test::pixel;
using test::render;
using test::scene_from;
using test::task;

// An unlit sphere filling about half of the view: flat color, so every
// covered pixel has the same value and tile seams cannot hide in shading.
const char* flat_sphere = R"({"background": [0, 0, 0.2],
    "meshes": [{"shape": "sphere", "triangles": 5000, "color": [1, 0.5, 0.25]}]})";
const char* lit_sphere = R"({"effects": ["lighting"],
    "meshes": [{"shape": "sphere", "triangles": 5000}]})";

TEST(WindowTest, DrawsTheSceneInTheMiddleAndTheBackgroundAround) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    const auto image = render(window, full, full);
    ASSERT_EQ(image.viewport, full);
    const std::uint8_t* centre = pixel(image, 32, 24);
    EXPECT_EQ(centre[0], 255);
    EXPECT_EQ(centre[1], 128);
    EXPECT_EQ(centre[2], 64);
    EXPECT_EQ(centre[3], 255);
    const std::uint8_t* corner = pixel(image, 0, 0);
    EXPECT_EQ(corner[0], 0);
    EXPECT_EQ(corner[2], 51);
    EXPECT_FALSE(image.has_depth());
}

// A readback reads the rows the draw can have touched, the footprint of
// the props' bounds, not the whole viewport. The unit sphere (radius 0.5)
// seen from 2.2 away spans tan(asin(0.5 / 2.2)) = 0.2334 of the near
// plane's distance either side of the middle: 11.2 of the 24 pixels from
// the middle to the top, a disk 22.4 pixels across. Its bounding cube,
// nearest face 1.7 away, projects to 28.2 pixels, 32 with the margin.
TEST(WindowTest, ReadbackReadsOnlyTheRowsTheDrawCanHaveTouched) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    TaskStatistics stats;
    const auto image = render(window, full, full, Buffer::color, nullptr, &stats);
    // Whole pixels of a tessellated disk: within a pixel and a half.
    EXPECT_NEAR(image.roi.w, 22.4, 1.5);
    EXPECT_NEAR(image.roi.h, 22.4, 1.5);
    EXPECT_NEAR(image.roi.x + image.roi.w / 2.0, 32, 1);
    EXPECT_NEAR(image.roi.y + image.roi.h / 2.0, 24, 1);
    EXPECT_GE(stats.pixels_read, std::size_t(image.roi.h * full.w));
    EXPECT_LE(stats.pixels_read, std::size_t(34 * full.w));
    const auto clear = composite::clear_color_bytes(image.color_format, image.clear);
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            if (!composite::intersect({x, y, 1, 1}, image.roi).empty()) continue;
            ASSERT_EQ(std::memcmp(pixel(image, x, y), clear.data(), 4), 0) << x << "," << y;
        }
    }
    // Cleared again, the window has nothing to read.
    window.execute(task(TaskKind::clear, full, full), stats);
    stats = {};
    const auto cleared = *window.execute(task(TaskKind::readback, full, full), stats);
    EXPECT_EQ(stats.pixels_read, 0u);
    EXPECT_TRUE(cleared.roi.empty());
}

// The fallback backend draws the same picture as the default one.
TEST(WindowTest, OsmesaDrawsWhatEglDraws) {
    const PixelViewport full{0, 0, 64, 48};
    const auto scene = scene_from(lit_sphere);
    Window egl(Backend::egl, full, scene, "egl");
    const auto a = render(egl, full, full);
    Window osmesa(Backend::osmesa, full, scene, "osmesa");
    const auto b = render(osmesa, full, full);
    int worst = 0;
    for (std::size_t i = 0; i < a.color.size(); ++i) {
        worst = std::max(worst, std::abs(int(a.color[i]) - int(b.color[i])));
    }
    // Both are Mesa's llvmpipe rasterizer; only its rounding may differ.
    EXPECT_LE(worst, 1);
}

TEST(WindowTest, ReadsDepthOnlyWhenThePlanAsksForIt) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    TaskStatistics stats;
    const auto color = render(window, full, full, Buffer::color, nullptr, &stats);
    EXPECT_TRUE(stats.color);
    EXPECT_FALSE(stats.depth);
    EXPECT_FALSE(color.has_depth());
    const auto both = *window.execute(
        task(TaskKind::readback, full, full, core::BufferMask(Buffer::color) | Buffer::depth),
        stats);
    EXPECT_TRUE(stats.depth);
    ASSERT_TRUE(both.has_depth());
    // The sphere's front at 2.2 - 0.5 from the eye lies inside (0, 1); the
    // background keeps the cleared far depth.
    const float centre = both.depth[24 * 64 + 32];
    EXPECT_GT(centre, 0.f);
    EXPECT_LT(centre, 1.f);
    EXPECT_EQ(both.depth[0], 1.f);
}

// GL reads into buffers an earlier frame used, as pooled readbacks do:
// every pixel is the framebuffer's, none the buffers' old contents.
TEST(WindowTest, ReadsIntoUsedBuffersWhatItReadsIntoNewOnes) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    const core::BufferMask both = core::BufferMask(Buffer::color) | Buffer::depth;
    render(window, full, full, both);
    const PixelViewport tile{8, 6, 40, 30};
    auto check = [&](const char* when) {
        test::expect_reads_into_used_buffers_as_into_new(
            window, task(TaskKind::readback, tile, full, both), when);
    };
    check("drawn");
    // A color-only frame assembled into part of the window: reads then come
    // from the window's assembled copy.
    const PixelViewport part{16, 10, 20, 12};
    window.replace(part, composite::make_image(part, composite::ColorFormat::rgba8, false,
                                               composite::ClearValue{{1, 1, 1, 1}, 1}));
    check("assembled");
}

// Pieces of the mesh whose bounds miss a tile's frustum are culled, so a
// corner tile draws fewer of them than the whole view.
TEST(WindowTest, ATileCullsThePiecesOutsideItsFrustum) {
    const PixelViewport full{0, 0, 64, 48};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    TaskStatistics whole, corner;
    window.execute(task(TaskKind::clear, full, full), whole);
    window.execute(task(TaskKind::draw, full, full), whole);
    const PixelViewport quarter{0, 0, 24, 18};
    window.execute(task(TaskKind::clear, quarter, full), corner);
    window.execute(task(TaskKind::draw, quarter, full), corner);
    EXPECT_EQ(whole.pieces, corner.pieces);
    EXPECT_EQ(whole.pieces_drawn, whole.pieces);
    EXPECT_LT(corner.pieces_drawn, whole.pieces_drawn / 2);
}

TEST(WindowTest, MultisamplesOnlyWhenTheSceneAsksForAntiAliasing) {
    const PixelViewport full{0, 0, 32, 32};
    TaskStatistics plain, smooth;
    Window a(Backend::egl, full, scene_from(flat_sphere), "plain");
    a.execute(task(TaskKind::draw, full, full), plain);
    Window b(Backend::egl, full,
             scene_from(R"({"effects": ["anti_aliasing"], "meshes": [{"triangles": 500}]})"), "aa");
    b.execute(task(TaskKind::draw, full, full), smooth);
    EXPECT_EQ(plain.samples, 0);
    EXPECT_EQ(smooth.samples, 4);
    EXPECT_FALSE(plain.lighting);
}

TEST(WindowTest, RefusesATaskOutsideTheWindowByName) {
    const PixelViewport full{0, 0, 32, 32};
    Window window(Backend::egl, full, scene_from(flat_sphere), "test");
    TaskStatistics stats;
    try {
        window.execute(task(TaskKind::draw, {16, 16, 32, 32}, full), stats);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()),
                  "window: task pixel viewport [16 16 32 32] is not inside the window [0 0 32 32]");
    }
}

// Two pipes, two threads, one context each, drawing at the same time: each
// gets the picture it would get alone.
TEST(WindowTest, TwoPipesRenderAtTheSameTime) {
    const PixelViewport full{0, 0, 64, 48};
    const auto scene = scene_from(lit_sphere);
    // Three frames from one side; each frame's frustum differs a little so
    // that each is drawn, not kept from the last.
    auto frames = [&](double x, std::barrier<>* start) {
        Window window(Backend::egl, full, scene, "pipe");
        if (start) start->arrive_and_wait();
        composite::Image out;
        for (int frame = 0; frame < 3; ++frame) {
            auto t = task(TaskKind::draw, full, full);
            t.view_matrix = core::look_at({x, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
            t.frustum.near = 0.1 + 1e-6 * frame;
            TaskStatistics stats;
            window.execute(task(TaskKind::clear, full, full), stats);
            window.execute(t, stats);
            EXPECT_FALSE(stats.unchanged);
            out = *window.execute(task(TaskKind::readback, full, full), stats);
        }
        return out;
    };
    const auto expected_left = frames(-0.5, nullptr);
    const auto expected_right = frames(0.5, nullptr);
    std::barrier<> start(2);
    composite::Image left, right;
    std::thread a([&] { left = frames(-0.5, &start); });
    std::thread b([&] { right = frames(0.5, &start); });
    a.join();
    b.join();
    EXPECT_TRUE(left.color == expected_left.color);
    EXPECT_TRUE(right.color == expected_right.color);
    EXPECT_FALSE(left.color == right.color);
}

// Pipes on their own threads drawing one volume for the first time at
// once, as the windows of a sort-last session do: each gets the picture a
// window gets alone. The voxels are the scene's, one copy for every
// window; what VTK caches as it uploads them (the range, written inside
// the array) must be each window's own. Each round loads the scene anew,
// so nothing is cached before the pipes start.
TEST(WindowTest, PipesUploadingOneVolumeAtOnceDrawWhatOneDrawsAlone) {
    const PixelViewport full{0, 0, 48, 36};
    Window one(Backend::egl, full, scene_from(blobs), "alone");
    const auto alone = render(one, full, full);
    // Two pipes over 48 rounds: with one array shared by the windows, each
    // run of ten crashed or drew wrong (ten of ten), in about a second.
    constexpr int pipes = 2;
    for (int round = 0; round < 48; ++round) {
        const auto scene = scene_from(blobs);
        std::barrier<> start(pipes);
        std::vector<composite::Image> drawn(pipes);
        std::vector<std::thread> threads;
        for (int p = 0; p < pipes; ++p) {
            threads.emplace_back([&, p] {
                Window window(Backend::egl, full, scene, "pipe " + std::to_string(p));
                start.arrive_and_wait();
                drawn[std::size_t(p)] = render(window, full, full);
            });
        }
        for (auto& t : threads) t.join();
        for (int p = 0; p < pipes; ++p) {
            EXPECT_TRUE(drawn[std::size_t(p)].color == alone.color)
                << "round " << round << ", pipe " << p;
        }
    }
}

// A window of float planes draws without rounding: a translucent volume's
// pixels read back in floats are what the 8-bit window rounds, within the
// half level that rounding moves a value (and, read as half floats, their
// own rounding: 11 significant bits, under a sixteenth of a level), and
// most of them lie between levels, which widened 8-bit pixels never do.
TEST(WindowTest, FloatPlanesKeepWhatEightBitPlanesRound) {
    const PixelViewport full{0, 0, 48, 36};
    Window eight(Backend::egl, full, scene_from(blobs), "rgba8");
    const auto rounded = render(eight, full, full);
    for (const auto format : {composite::ColorFormat::rgba16f, composite::ColorFormat::rgba32f}) {
        SCOPED_TRACE(composite::to_string(format));
        Window window(Backend::egl, full, scene_from(blobs), "float", format);
        EXPECT_EQ(window.planes(), format);
        auto readback = task(TaskKind::readback, full, full);
        readback.color_format = format;
        TaskStatistics stats;
        window.execute(task(TaskKind::clear, full, full), stats);
        window.execute(task(TaskKind::draw, full, full), stats);
        const auto kept = *window.execute(readback, stats);
        ASSERT_EQ(kept.color_format, format);
        const auto wide = composite::convert_color(kept, composite::ColorFormat::rgba32f);
        // Of the values the volume made (neither the clear value's 0 nor
        // full), those more than a twentieth of a level off every level.
        std::size_t made = 0, between = 0;
        double worst = 0;
        for (std::size_t i = 0; i < rounded.color.size(); ++i) {
            float v;
            std::memcpy(&v, &wide.color[i * 4], 4);
            const double level = double(v) * 255;
            worst = std::max(worst, std::abs(level - rounded.color[i]));
            if (level <= 0 || level >= 255) continue;
            ++made;
            if (std::abs(level - std::round(level)) > 0.05) ++between;
        }
        EXPECT_LE(worst, format == composite::ColorFormat::rgba16f ? 0.5 + 1. / 16 : 0.5 + 1e-3);
        EXPECT_GT(between, made / 2) << between << " of " << made << ", worst " << worst;
    }
}

}  // namespace
}  // namespace tessera::render
