// The codecs behind make_codec(), one source file each, and the error
// helper they share.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "tessera/composite/codec.hpp"

namespace tessera::composite {

std::unique_ptr<Codec> make_raw_codec();
std::unique_ptr<Codec> make_rle_codec();
std::unique_ptr<Codec> make_lz4_codec();
std::unique_ptr<Codec> make_zstd_codec(int level);
std::unique_ptr<Codec> make_jpeg_codec(int quality);
// then: a lossless codec for the quantized (or, at 32 bits, float) plane.
std::unique_ptr<Codec> make_depth_codec(int bits, std::unique_ptr<Codec> then);

// Throws CodecError "<codec> <stage>: <message>", e.g.
// "lz4 decode: payload truncated: got 11 bytes, expected 12".
[[noreturn]] void codec_fail(std::string_view codec, std::string_view stage,
                             const std::string& message);

}  // namespace tessera::composite
