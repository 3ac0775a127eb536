// An image as the compositing kernels and codecs see it: a pixel viewport
// in the destination channel, the buffers it carries, and the region of
// interest that kernels maintain so transfers and compositing skip empty
// space.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tessera/core/pixel_viewport.hpp"

namespace tessera::composite {

using core::PixelViewport;

enum class ColorFormat : std::uint8_t { none, rgba8, rgba16f, rgba32f };

constexpr std::size_t bytes_per_pixel(ColorFormat f) {
    switch (f) {
        case ColorFormat::none: return 0;
        case ColorFormat::rgba8: return 4;
        case ColorFormat::rgba16f: return 8;
        case ColorFormat::rgba32f: return 16;
    }
    return 0;
}

struct Image {
    // Offset and size in the destination channel; rows run bottom-up.
    PixelViewport viewport;
    ColorFormat color_format = ColorFormat::none;
    bool premultiplied = true;
    // Tightly packed rows, viewport.w * bytes_per_pixel(color_format) each.
    std::vector<std::uint8_t> color;
    // float32 window depth in [0, 1]; empty when the image has no depth.
    std::vector<float> depth;
    // Bounding box, relative to the image, of pixels that differ from the
    // clear value. Written by kernels (see roi.hpp), never by callers.
    PixelViewport roi;

    bool has_color() const { return color_format != ColorFormat::none; }
    bool has_depth() const { return !depth.empty(); }
};

}  // namespace tessera::composite
