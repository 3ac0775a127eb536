// Seeded images for the transport tests: what a render of one data part
// looks like to the transport, a smoothly shaded patch on the clear value
// with its region of interest, and comparisons bit for bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "tessera/composite/half.hpp"
#include "tessera/composite/image.hpp"
#include "tessera/composite/roi.hpp"

namespace tessera::transport::testing {

using composite::ColorFormat;
using composite::Image;
using composite::PixelViewport;

// A patch covering `patch` (relative to the image) of smooth color with a
// little seeded noise, depth quantized to `depth_levels` steps (0: not
// quantized) so that images tie often; the region of interest is exactly
// the patch.
inline Image patch_image(PixelViewport viewport, ColorFormat format, bool depth,
                         PixelViewport patch, std::uint32_t seed, int depth_levels = 8) {
    Image image = composite::make_image(viewport, format, depth);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(0.f, 0.02f);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    const float phase = unit(rng) * 6.f;
    const std::size_t bpp = composite::bytes_per_pixel(format);
    for (int y = patch.y; y < patch.y + patch.h; ++y) {
        for (int x = patch.x; x < patch.x + patch.w; ++x) {
            const auto index = static_cast<std::size_t>(y) * static_cast<std::size_t>(viewport.w) +
                               static_cast<std::size_t>(x);
            const float u = static_cast<float>(x) / static_cast<float>(viewport.w);
            const float v = static_cast<float>(y) / static_cast<float>(viewport.h);
            // Opaque and clamped to [0.1, 0.9], so no pixel equals the clear value.
            const float rgba[4] = {0.1f + 0.8f * (0.5f + 0.5f * std::sin(phase + 3.f * u)),
                                   0.1f + 0.7f * v + noise(rng), 0.5f + 0.3f * u * v, 1.f};
            std::uint8_t* p = image.color.data() + index * bpp;
            for (int c = 0; c < 4; ++c) {
                if (format == ColorFormat::rgba8) {
                    p[c] = static_cast<std::uint8_t>(rgba[c] * 255.f + 0.5f);
                } else if (format == ColorFormat::rgba16f) {
                    const std::uint16_t h = composite::float_to_half(rgba[c]);
                    std::memcpy(p + 2 * c, &h, 2);
                } else if (format == ColorFormat::rgba32f) {
                    std::memcpy(p + 4 * c, &rgba[c], 4);
                }
            }
            if (depth) {
                const float d = 0.1f + 0.8f * unit(rng);
                const auto levels = static_cast<float>(depth_levels);
                image.depth[index] = depth_levels > 0 ? std::floor(d * levels) / levels : d;
            }
        }
    }
    composite::update_roi(image);
    return image;
}

inline bool same_depth_bits(const Image& a, const Image& b) {
    return a.depth.size() == b.depth.size() &&
           std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

}  // namespace tessera::transport::testing
