// The shortest text that reads back to the same double, shared by the
// printer and by messages that quote a value.
#pragma once

#include <charconv>
#include <string>

#include "tessera/core/config.hpp"

namespace tessera::core::detail {

inline std::string number_text(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

inline std::string number_text(const Vec3& v) {
    return "[" + number_text(v.x) + " " + number_text(v.y) + " " + number_text(v.z) + "]";
}

inline std::string number_text(const Viewport& v) {
    return "[" + number_text(v.x) + " " + number_text(v.y) + " " + number_text(v.w) + " " +
           number_text(v.h) + "]";
}

}  // namespace tessera::core::detail
