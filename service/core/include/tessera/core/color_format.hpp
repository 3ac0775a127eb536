// The formats a frame's color is drawn, read back and carried in, shared by
// the planner (which picks them) and the compositing kernels and codecs
// (which take them). Header only, as pixel_viewport.hpp: the kernels see no
// more of tessera_core than these plain types.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace tessera::core {

// Premultiplied RGBA: 8-bit unsigned normalized, or IEEE half or single
// floats per channel.
enum class ColorFormat : std::uint8_t { none, rgba8, rgba16f, rgba32f };

constexpr std::size_t bytes_per_pixel(ColorFormat f) {
    switch (f) {
        case ColorFormat::none:
            return 0;
        case ColorFormat::rgba8:
            return 4;
        case ColorFormat::rgba16f:
            return 8;
        case ColorFormat::rgba32f:
            return 16;
    }
    return 0;
}

// The one name table of the formats, both ways.
constexpr const char* to_string(ColorFormat f) {
    switch (f) {
        case ColorFormat::none:
            return "none";
        case ColorFormat::rgba8:
            return "rgba8";
        case ColorFormat::rgba16f:
            return "rgba16f";
        case ColorFormat::rgba32f:
            return "rgba32f";
    }
    return "unknown";
}

constexpr std::optional<ColorFormat> parse_color_format(std::string_view name) {
    for (ColorFormat f :
         {ColorFormat::none, ColorFormat::rgba8, ColorFormat::rgba16f, ColorFormat::rgba32f}) {
        if (name == to_string(f)) return f;
    }
    return std::nullopt;
}

// The format that keeps both: the more bits per channel.
constexpr ColorFormat wider(ColorFormat a, ColorFormat b) { return a < b ? b : a; }

}  // namespace tessera::core
