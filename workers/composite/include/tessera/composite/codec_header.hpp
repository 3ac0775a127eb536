// The header in front of every encoded plane, so a receiver can check what
// it got before it touches the payload. 24 bytes, integers little-endian:
//
//   0  magic "TSPL"    4  version (1)   5  codec (CodecKind)
//   6  format (PlaneFormat)             7  detail (codec specific)
//   8  width (u32)    12  height (u32) 16  payload size in bytes (u64)
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tessera/composite/codec.hpp"

namespace tessera::composite {

inline constexpr std::size_t encoded_header_size = 24;
inline constexpr std::uint8_t encoded_header_version = 1;

struct EncodedHeader {
    CodecKind codec = CodecKind::raw;
    PlaneShape shape;
    std::uint8_t detail = 0;
    std::uint64_t payload_size = 0;
};

void write_header(const EncodedHeader& header, std::span<std::uint8_t, encoded_header_size> out);

// Parses and checks the header of a whole encoding: magic, version, known
// codec and format, and a payload size equal to the bytes that follow it.
// Throws CodecError naming the field, what came and what was expected.
EncodedHeader read_header(std::span<const std::uint8_t> encoded);

}  // namespace tessera::composite
