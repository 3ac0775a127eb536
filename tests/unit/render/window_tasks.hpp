// The tasks a window test gives a window, as the planner would make them
// for one channel of the default wall, and the scenes they draw.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "tessera/core/matrix.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render::test {

inline std::shared_ptr<const SceneData> scene_from(const std::string& json) {
    return std::make_shared<const SceneData>(parse_scene(json, "test.json", "."));
}

// The default wall frustum of the planner (half angle atan 0.5) seen from
// the scene's front camera, cut to the part `tile` is of `full`.
inline core::PlanTask task(core::TaskKind kind, core::PixelViewport tile, core::PixelViewport full,
                           core::BufferMask buffers = core::Buffer::color) {
    core::PlanTask t;
    t.kind = kind;
    t.pixel_viewport = tile;
    t.destination_viewport = tile;
    const double aspect = double(full.w) / full.h;
    const double l = -0.5 * aspect * .1, r = 0.5 * aspect * .1, b = -0.05, top = 0.05;
    t.frustum = {l + (r - l) * tile.x / full.w,
                 l + (r - l) * (tile.x + tile.w) / full.w,
                 b + (top - b) * tile.y / full.h,
                 b + (top - b) * (tile.y + tile.h) / full.h,
                 .1,
                 100};
    t.view_matrix = core::look_at({0, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
    t.buffers = buffers;
    return t;
}

// Clears, draws and reads `tile`; `drawn`, where given, gets what the draw
// did.
inline composite::Image render(Window& window, core::PixelViewport tile, core::PixelViewport full,
                               core::BufferMask buffers = core::Buffer::color,
                               TaskStatistics* drawn = nullptr) {
    TaskStatistics stats;
    window.execute(task(core::TaskKind::clear, tile, full), stats);
    TaskStatistics draw;
    window.execute(task(core::TaskKind::draw, tile, full), draw);
    if (drawn) *drawn = draw;
    return *window.execute(task(core::TaskKind::readback, tile, full, buffers), stats);
}

inline const std::uint8_t* pixel(const composite::Image& image, int x, int y) {
    return &image.color[(std::size_t(y) * image.viewport.w + x) * 4];
}

}  // namespace tessera::render::test
