// What every decoder harness does with one input: decode it as the plane
// its header names when that plane is small, else as a fixed small plane,
// and require that a successful lossless decode survives a second round
// trip. A CodecError is the expected answer to bad input; anything else
// (another exception, a sanitizer report, an abort) is a finding.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <span>

#include "tessera/composite/codec.hpp"

namespace tessera::fuzz {

// Planes the harness will size from a header: enough for every header
// field to matter, small enough that a run stays fast.
inline constexpr std::uint64_t max_plane_bytes = 1 << 20;

inline composite::PlaneShape expected_shape(std::span<const std::uint8_t> input,
                                            composite::PlaneFormat fallback) {
    using composite::PlaneFormat;
    const composite::PlaneShape fixed{fallback, 16, 16};
    if (input.size() < 16 || input[6] < static_cast<std::uint8_t>(PlaneFormat::rgba8) ||
        input[6] > static_cast<std::uint8_t>(PlaneFormat::depth16)) {
        return fixed;
    }
    const auto u32 = [&](std::size_t at) {
        return std::uint32_t{input[at]} | std::uint32_t{input[at + 1]} << 8 |
               std::uint32_t{input[at + 2]} << 16 | std::uint32_t{input[at + 3]} << 24;
    };
    const composite::PlaneShape declared{static_cast<PlaneFormat>(input[6]), u32(8), u32(12)};
    return declared.size_bytes() <= max_plane_bytes ? declared : fixed;
}

inline int decode_one(const composite::Codec& codec, composite::PlaneFormat fallback,
                      const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> input(data, size);
    const composite::PlaneShape shape = expected_shape(input, fallback);
    std::vector<std::uint8_t> plane;
    try {
        plane = codec.decode(input, shape);
    } catch (const composite::CodecError&) {
        return 0;
    }
    if (codec.lossless() && codec.decode(codec.encode({shape, plane}), shape) != plane) {
        std::abort();
    }
    return 0;
}

}  // namespace tessera::fuzz
