// ColorFormat <-> its message enum (api/tessera/v1/config.proto): one
// table for the plan's messages and the frames' headers. Header only, as
// color_format.hpp, for libraries that carry frames without the planner.
#pragma once

#include <optional>
#include <utility>

#include "tessera/core/color_format.hpp"
#include "tessera/v1/config.pb.h"

namespace tessera::core {

inline constexpr std::pair<ColorFormat, v1::ColorFormat> color_format_messages[] = {
    {ColorFormat::none, v1::COLOR_FORMAT_NONE},
    {ColorFormat::rgba8, v1::COLOR_FORMAT_RGBA8},
    {ColorFormat::rgba16f, v1::COLOR_FORMAT_RGBA16F},
    {ColorFormat::rgba32f, v1::COLOR_FORMAT_RGBA32F},
};

constexpr v1::ColorFormat to_proto(ColorFormat format) {
    for (const auto& [f, message] : color_format_messages) {
        if (f == format) return message;
    }
    return v1::COLOR_FORMAT_UNSPECIFIED;
}

// None for values this build does not know (a newer peer's, or garbage).
constexpr std::optional<ColorFormat> color_format_of(int value) {
    for (const auto& [f, message] : color_format_messages) {
        if (message == value) return f;
    }
    return std::nullopt;
}

}  // namespace tessera::core
