// The tasks a window test gives a window, as the planner would make them
// for one channel of the default wall, and the scenes they draw.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "tessera/composite/roi.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render::test {

// A small procedural volume: volume windows cost a shader compile each.
inline constexpr const char* blobs = R"({"background": [0.1, 0.1, 0.1], "volumes": [{
    "dimensions": [24, 24, 24], "sample_distance": 0.5,
    "transfer_function": {
      "color": [[0, 0, 0, 0], [100, 0.9, 0.4, 0.1], [180, 1, 0.9, 0.5], [255, 1, 1, 1]],
      "opacity": [[0, 0], [60, 0], [120, 0.1], [255, 0.5]]}}]})";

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

// Clears, draws and reads `tile`; `drawn` and `read`, where given, get what
// the draw and the readback did.
inline composite::Image render(Window& window, core::PixelViewport tile, core::PixelViewport full,
                               core::BufferMask buffers = core::Buffer::color,
                               TaskStatistics* drawn = nullptr, TaskStatistics* read = nullptr) {
    TaskStatistics stats;
    window.execute(task(core::TaskKind::clear, tile, full), stats);
    TaskStatistics draw;
    window.execute(task(core::TaskKind::draw, tile, full), draw);
    if (drawn) *drawn = draw;
    TaskStatistics readback;
    auto image = *window.execute(task(core::TaskKind::readback, tile, full, buffers), readback);
    if (read) *read = readback;
    return image;
}

// Reads `readback` into new buffers, then into used ones of its size that
// hold another picture, and expects the same image: a read into buffers of
// an earlier frame (ImagePool::take) must write every pixel.
inline void expect_reads_into_used_buffers_as_into_new(Window& window,
                                                       const core::PlanTask& readback,
                                                       const char* when) {
    TaskStatistics stats;
    const composite::Image fresh = *window.execute(readback, stats);
    const ImageShape shape = window.shape_of(readback);
    composite::Image used = composite::make_image(shape.viewport, shape.color_format, shape.depth,
                                                  composite::ClearValue{{1, 0, 1, 0.5f}, 0.25f});
    composite::update_roi(used);
    const std::uint8_t* lent = used.color.data();
    ImagePool pool;
    pool.give(std::move(used));
    const composite::Image reused = *window.execute(readback, stats, pool.take(shape));
    EXPECT_EQ(reused.color.data(), lent) << when << ": the pool's buffers were not used";
    EXPECT_EQ(reused.viewport, fresh.viewport) << when;
    EXPECT_EQ(reused.color, fresh.color) << when;
    EXPECT_EQ(reused.depth, fresh.depth) << when;
    EXPECT_EQ(reused.roi, fresh.roi) << when;
}

inline const std::uint8_t* pixel(const composite::Image& image, int x, int y) {
    return &image.color[(std::size_t(y) * image.viewport.w + x) * 4];
}

}  // namespace tessera::render::test
