// The framing the Connect protocol's streams (envelopes) and gRPC-Web
// (frames) share: a flags byte, the data's length in 4 bytes, big endian,
// the data. Private to the server library.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace tessera::server {

struct LengthPrefixed {
    char flags = 0;
    std::string data;
};

inline std::string length_prefixed(char flags, const std::string& data) {
    const auto n = static_cast<std::uint32_t>(data.size());
    return std::string{flags, char(n >> 24), char(n >> 16), char(n >> 8), char(n)} + data;
}

// A body that is exactly one such message, or nothing.
inline std::optional<LengthPrefixed> one_length_prefixed(const std::string& body) {
    if (body.size() < 5) return std::nullopt;
    const std::uint32_t n =
        std::uint32_t(std::uint8_t(body[1])) << 24 | std::uint32_t(std::uint8_t(body[2])) << 16 |
        std::uint32_t(std::uint8_t(body[3])) << 8 | std::uint32_t(std::uint8_t(body[4]));
    if (body.size() - 5 != n) return std::nullopt;
    return LengthPrefixed{body[0], body.substr(5)};
}

}  // namespace tessera::server
