// Seeded test images for the compositing tests: what a render of one data
// part looks like (a shaded blob on a cleared background) and helpers to
// compare results.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "tessera/composite/image.hpp"
#include "tessera/composite/roi.hpp"

namespace tessera::composite::testing {

// A disc of random color and smoothly varying depth, centred at a random
// place, on the clear value. `depth_levels` > 0 quantizes depth so that
// different images tie often.
inline Image blob_image(PixelViewport viewport, ColorFormat format, bool depth, std::uint32_t seed,
                        int depth_levels = 0) {
    Image image = make_image(viewport, format, depth);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    const float cx = unit(rng) * static_cast<float>(viewport.w);
    const float cy = unit(rng) * static_cast<float>(viewport.h);
    const float radius =
        (0.2f + 0.5f * unit(rng)) * static_cast<float>(std::max(viewport.w, viewport.h));
    const std::size_t bpp = bytes_per_pixel(format);
    for (int y = 0; y < viewport.h; ++y) {
        for (int x = 0; x < viewport.w; ++x) {
            const float dx = static_cast<float>(x) - cx;
            const float dy = static_cast<float>(y) - cy;
            const float r2 = (dx * dx + dy * dy) / (radius * radius);
            if (r2 >= 1.f) continue;
            const auto index = static_cast<std::size_t>(y) * static_cast<std::size_t>(viewport.w) +
                               static_cast<std::size_t>(x);
            const float alpha = 0.05f + 0.95f * unit(rng);
            float rgba[4] = {unit(rng) * alpha, unit(rng) * alpha, unit(rng) * alpha, alpha};
            std::uint8_t* p = image.color.data() + index * bpp;
            for (int c = 0; c < 4; ++c) {
                if (format == ColorFormat::rgba8) {
                    p[c] = static_cast<std::uint8_t>(rgba[c] * 255.f + 0.5f);
                } else if (format == ColorFormat::rgba32f) {
                    std::memcpy(p + 4 * c, &rgba[c], 4);
                }
            }
            if (depth) {
                float d = 0.2f + 0.6f * std::sqrt(r2) + 0.1f * unit(rng);
                if (depth_levels > 0) {
                    d = std::floor(d * static_cast<float>(depth_levels)) /
                        static_cast<float>(depth_levels);
                }
                image.depth[index] = d;
            }
        }
    }
    update_roi(image);
    return image;
}

// Largest difference of corresponding color bytes; sizes must agree.
// The same image with buffers that borrow a copy of its own (ImageBuffer),
// kept alive by the image: what a frame received whole looks like.
inline Image lent(const Image& image) {
    Image out = image;
    auto color =
        std::make_shared<const std::vector<std::uint8_t>>(image.color.begin(), image.color.end());
    auto depth = std::make_shared<const std::vector<float>>(image.depth.begin(), image.depth.end());
    out.color = ImageBuffer<std::uint8_t>::borrow(color->data(), color->size(), color);
    out.depth = ImageBuffer<float>::borrow(depth->data(), depth->size(), depth);
    return out;
}

// Whether every buffer of the image still borrows: a kernel that read an
// input by copying it first would have made it own its pixels.
inline bool still_lent(const Image& image) {
    return image.color.borrowed() && (image.depth.empty() || image.depth.borrowed());
}

inline int max_byte_difference(const Image& a, const Image& b) {
    int worst = 0;
    for (std::size_t i = 0; i < a.color.size(); ++i) {
        worst = std::max(worst, std::abs(int{a.color[i]} - int{b.color[i]}));
    }
    return worst;
}

// Depth buffers compared bit for bit, so NaN equals NaN.
inline bool same_depth_bits(const Image& a, const Image& b) {
    return a.depth.size() == b.depth.size() &&
           std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

}  // namespace tessera::composite::testing
