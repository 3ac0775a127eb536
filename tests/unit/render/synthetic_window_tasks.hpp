// The synthetic window's tests' tasks and scenes: tasks as the planner
// makes them for a whole window, the scenes they draw, and a pixel's
// RGBA8 as one word.
#pragma once

#include <cstdint>

#include "tessera/core/matrix.hpp"
#include "tessera/render/window.hpp"
#include "window_tasks.hpp"

namespace tessera::render::synthetic_test {

using core::Buffer;
using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

using test::scene_from;

inline constexpr auto rgba8 = composite::ColorFormat::rgba8;

inline constexpr const char* opaque_scene =
    R"({"background": [0, 0, 0.2], "meshes": [{"triangles": 200}]})";
inline constexpr const char* translucent_scene =
    R"({"background": [0.1, 0.1, 0.1], "effects": ["transparency"],
    "meshes": [{"triangles": 200, "opacity": 0.5}]})";
// A disk of a quarter of the window (synthetic_coverage "sparse").
inline constexpr const char* sparse_scene = R"({"synthetic_coverage": "sparse", "meshes": [{}]})";

inline PlanTask task(TaskKind kind, PixelViewport pixel_viewport,
                     core::BufferMask buffers = Buffer::color) {
    PlanTask t;
    t.kind = kind;
    t.pixel_viewport = pixel_viewport;
    t.destination_viewport = pixel_viewport;
    t.view_matrix = core::look_at({0, 0, 2.2}, {0, 0, 0}, {0, 1, 0});
    t.buffers = buffers;
    return t;
}

inline PlanTask drawing(PixelViewport pixel_viewport, core::Range range = {0, 1}) {
    PlanTask t = task(TaskKind::draw, pixel_viewport);
    t.range = range;
    return t;
}

inline composite::Image clear_and_draw(Window& window, const PlanTask& draw,
                                       core::BufferMask buffers = Buffer::color) {
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, draw.pixel_viewport), stats);
    window.execute(draw, stats);
    PlanTask readback = draw;
    readback.kind = TaskKind::readback;
    readback.buffers = buffers;
    return *window.execute(readback, stats);
}

inline std::uint32_t word(const composite::Image& image, std::size_t pixel) {
    const std::uint8_t* p = &image.color[pixel * 4];
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
}

// A window of `full` on the sparse scene, cleared and drawn once: `disk`
// is its first read. read() reads the whole window, color and depth, and
// leaves in `stats` what that read did.
struct SparseDisk {
    explicit SparseDisk(PixelViewport viewport)
        : full(viewport), window(Backend::synthetic, viewport, scene_from(sparse_scene), "sparse") {
        window.execute(task(TaskKind::clear, full), stats);
        window.execute(drawing(full), stats);
        disk = read();
    }
    composite::Image read() {
        stats = {};
        return *window.execute(
            task(TaskKind::readback, full, core::BufferMask(Buffer::color) | Buffer::depth), stats);
    }
    PixelViewport full;
    Window window;
    TaskStatistics stats;
    composite::Image disk;
};

}  // namespace tessera::render::synthetic_test
