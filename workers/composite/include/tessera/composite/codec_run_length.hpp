// Byte run-length coding of one component of interleaved pixels, the way
// Equalizer's default compressor treats each channel: a component's bytes
// repeat far more often than whole pixels do.
//
// A control byte c < 128 is followed by c + 1 literal bytes; c >= 128 by
// one byte that repeats c - 125 times (3 to 130). Runs of two stay literal,
// where a run token would not be shorter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace tessera::composite::run_length {

// The largest encoding of count bytes: every 128 bytes need one control.
constexpr std::size_t max_encoded_size(std::size_t count) { return count + (count + 127) / 128; }

// Appends the encoding of count bytes read at first, first + stride, ...
void encode(const std::uint8_t* first, std::size_t count, std::size_t stride,
            std::vector<std::uint8_t>& out);

// Decodes exactly count bytes to first, first + stride, ..., consuming all
// of in. Throws CodecError (naming codec) for a stream that is short, long
// or would write past count.
void decode(std::span<const std::uint8_t> in, std::uint8_t* first, std::size_t count,
            std::size_t stride, std::string_view codec);

}  // namespace tessera::composite::run_length
