// The framing the Connect protocol's streams (envelopes) and gRPC-Web
// (frames) share: a flags byte, the data's length in 4 bytes, big endian,
// the data. Private to the server library.
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <optional>
#include <string>

#include "tessera/server/api_error.hpp"
#include "tessera/server/gzip.hpp"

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

// The message `one` carries: its data, inflated where its flags' lowest bit
// says compressed, in the encoding that `header` names (gzip, as much as
// `limit` bytes). A compressed message with no encoding named, or with
// identity, is a client's fault; another encoding is one this server lacks.
inline std::string message_of(const LengthPrefixed& one, const std::string& encoding,
                              const char* header, std::size_t limit) {
    if (!(one.flags & 0x01)) return one.data;
    if (encoding == "gzip") return gunzip(one.data, limit);
    if (encoding.empty() || encoding == "identity") {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("body: a compressed message, and {} names no compression "
                                   "(expected gzip)",
                                   header));
    }
    throw ApiError(ApiCode::unimplemented,
                   fmt::format("{}: got \"{}\", expected gzip or identity", header, encoding));
}

}  // namespace tessera::server
