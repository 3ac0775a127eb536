#include "tessera/render/window.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <thread>

#include "tessera/core/matrix.hpp"
#include "tessera/render/scene.hpp"

namespace tessera::render {
namespace {

using core::Buffer;
using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

std::shared_ptr<const SceneData> scene_from(const std::string& json) {
    return std::make_shared<const SceneData>(parse_scene(json, "test.json", "."));
}

// An unlit sphere filling about half of the view: flat color, so every
// covered pixel has the same value and tile seams cannot hide in shading.
const char* flat_sphere = R"({"background": [0, 0, 0.2],
    "meshes": [{"shape": "sphere", "triangles": 5000, "color": [1, 0.5, 0.25]}]})";
const char* lit_sphere = R"({"effects": ["lighting"],
    "meshes": [{"shape": "sphere", "triangles": 5000}]})";

// The default wall frustum of the planner (half angle atan 0.5) seen from
// the scene's front camera, cut to the part `tile` is of `full`.
PlanTask task(TaskKind kind, PixelViewport tile, PixelViewport full,
              core::BufferMask buffers = Buffer::color) {
    PlanTask t;
    t.kind = kind;
    t.pixel_viewport = tile;
    t.destination_viewport = tile;
    const double aspect = double(full.w) / full.h;
    const double l = -0.5 * aspect * .1, r = 0.5 * aspect * .1, b = -0.05, top = 0.05;
    t.frustum = {l + (r - l) * tile.x / full.w, l + (r - l) * (tile.x + tile.w) / full.w,
                 b + (top - b) * tile.y / full.h, b + (top - b) * (tile.y + tile.h) / full.h, .1,
                 100};
    t.view_matrix = core::look_at({0, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
    t.buffers = buffers;
    return t;
}

composite::Image render(Window& window, PixelViewport tile, PixelViewport full,
                        core::BufferMask buffers = Buffer::color) {
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, tile, full), stats);
    window.execute(task(TaskKind::draw, tile, full), stats);
    return *window.execute(task(TaskKind::readback, tile, full, buffers), stats);
}

const std::uint8_t* pixel(const composite::Image& image, int x, int y) {
    return &image.color[(std::size_t(y) * image.viewport.w + x) * 4];
}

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

}  // namespace
}  // namespace tessera::render
