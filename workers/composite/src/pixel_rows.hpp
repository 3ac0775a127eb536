// Row addressing shared by the kernels: pointers to pixel (x, y) of an
// image given in destination-channel coordinates.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "tessera/composite/image.hpp"
#include "tessera/composite/sparse_image.hpp"

namespace tessera::composite::detail {

// Index of pixel (x, y) in the image's buffers.
inline std::size_t pixel_index(const Image& image, int x, int y) {
    return static_cast<std::size_t>(y - image.viewport.y) *
               static_cast<std::size_t>(image.viewport.w) +
           static_cast<std::size_t>(x - image.viewport.x);
}

// The const overloads read through the const buffers: a borrowed input
// (ImageBuffer) must never be copied to be read.
inline std::uint8_t* color_at(Image& image, int x, int y) {
    return image.color.data() + pixel_index(image, x, y) * bytes_per_pixel(image.color_format);
}

inline const std::uint8_t* color_at(const Image& image, int x, int y) {
    return image.color.data() + pixel_index(image, x, y) * bytes_per_pixel(image.color_format);
}

inline float* depth_at(Image& image, int x, int y) {
    return image.depth.data() + pixel_index(image, x, y);
}

inline const float* depth_at(const Image& image, int x, int y) {
    return image.depth.data() + pixel_index(image, x, y);
}

// The region of interest in destination-channel coordinates.
inline PixelViewport roi_in_channel(const Image& image) {
    if (image.roi.empty()) return {};
    return {image.roi.x + image.viewport.x, image.roi.y + image.viewport.y, image.roi.w,
            image.roi.h};
}

inline PixelViewport roi_in_channel(const SparseImage& image) {
    if (image.roi.empty()) return {};
    return {image.roi.x + image.viewport.x, image.roi.y + image.viewport.y, image.roi.w,
            image.roi.h};
}

inline PixelViewport roi_in_image(const PixelViewport& channel_roi, const Image& image) {
    if (channel_roi.empty()) return {};
    return {channel_roi.x - image.viewport.x, channel_roi.y - image.viewport.y, channel_roi.w,
            channel_roi.h};
}

inline bool covers(const PixelViewport& outer, const PixelViewport& inner) {
    return inner.x >= outer.x && inner.y >= outer.y && inner.x + inner.w <= outer.x + outer.w &&
           inner.y + inner.h <= outer.y + outer.h;
}

// `count` copies of the `bpp`-byte pattern: one memcpy per doubling, not
// one call per pixel.
inline void fill_pattern(std::uint8_t* out, std::size_t count, const std::uint8_t* pattern,
                         std::size_t bpp) {
    const std::size_t total = count * bpp;
    if (total == 0) return;
    std::memcpy(out, pattern, bpp);
    for (std::size_t filled = bpp; filled < total; filled *= 2) {
        std::memcpy(out + filled, out, std::min(filled, total - filled));
    }
}

// Writes the clear value into columns [x0, x1) of row y.
inline void fill_clear(Image& image, int y, int x0, int x1) {
    if (x1 <= x0) return;
    const auto count = static_cast<std::size_t>(x1 - x0);
    if (image.has_color()) {
        const std::size_t bpp = bytes_per_pixel(image.color_format);
        const auto pattern = clear_color_bytes(image.color_format, image.clear);
        std::uint8_t* out = color_at(image, x0, y);
        if (std::all_of(pattern.begin(), pattern.begin() + static_cast<long>(bpp),
                        [](std::uint8_t b) { return b == 0; })) {
            std::memset(out, 0, count * bpp);
        } else {
            fill_pattern(out, count, pattern.data(), bpp);
        }
    }
    if (image.has_depth()) std::fill_n(depth_at(image, x0, y), count, image.clear.depth);
}

}  // namespace tessera::composite::detail
