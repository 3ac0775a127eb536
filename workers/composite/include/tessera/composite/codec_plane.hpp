// A plane is one buffer of an image as the codecs see it: tightly packed
// pixels of one format, rows bottom-up, nothing else. Codecs depend on no
// more of an Image than this, so the worker can hand them any buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// The values are part of the encoded header; never renumber them.
enum class PlaneFormat : std::uint8_t {
    rgba8 = 1,
    rgba16f = 2,
    rgba32f = 3,
    // float32 window depth.
    depth32f = 4,
    // Unsigned normalized depth: the quantized forms the depth codec hands
    // to a lossless codec. depth24 is three little-endian bytes per pixel.
    depth24 = 5,
    depth16 = 6,
};

constexpr std::size_t bytes_per_pixel(PlaneFormat f) {
    switch (f) {
        case PlaneFormat::rgba8:
            return 4;
        case PlaneFormat::rgba16f:
            return 8;
        case PlaneFormat::rgba32f:
            return 16;
        case PlaneFormat::depth32f:
            return 4;
        case PlaneFormat::depth24:
            return 3;
        case PlaneFormat::depth16:
            return 2;
    }
    return 0;
}

std::string_view to_string(PlaneFormat f);

// The plane format of an image's color buffer; throws CodecError for
// ColorFormat::none, which has no plane.
PlaneFormat plane_format(ColorFormat f);

struct PlaneShape {
    PlaneFormat format = PlaneFormat::rgba8;
    std::uint32_t width = 0;
    std::uint32_t height = 0;

    // 64-bit so that no declared width and height can overflow it.
    std::uint64_t size_bytes() const {
        return std::uint64_t{width} * height * bytes_per_pixel(format);
    }
    friend bool operator==(const PlaneShape&, const PlaneShape&) = default;
};

struct PlaneView {
    PlaneShape shape;
    // shape.size_bytes() bytes; codecs check the span's size.
    std::span<const std::uint8_t> pixels;
};

}  // namespace tessera::composite
