// The shortest text that reads back to the same double, shared by the
// printer and by messages that quote a value.
#pragma once

#include <charconv>
#include <string>

namespace tessera::core::detail {

inline std::string number_text(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

}  // namespace tessera::core::detail
