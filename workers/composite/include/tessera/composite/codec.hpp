// Codecs for pixel transfer: the one interface every codec implements, the
// error they throw, and the factory that picks one from a spec.
//
// An encoding is self-describing (see codec_header.hpp): a decoder checks
// the codec, format and size it gets against what the caller expects and
// never allocates more than the expected plane. Codecs hold no mutable
// state, so one instance may encode and decode on many threads at once.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/composite/codec_plane.hpp"

namespace tessera::composite {

// Bad input to a codec: malformed or unexpected encodings, planes a codec
// cannot take, invalid specs. what() names the codec, the stage, what came
// and what was expected.
class CodecError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The values are part of the encoded header; never renumber them.
enum class CodecKind : std::uint8_t { raw = 1, rle = 2, lz4 = 3, zstd = 4, jpeg = 5, depth = 6 };

std::string_view to_string(CodecKind kind);

// Which codec, with its settings. Fields a kind does not use are ignored
// by it; make_codec() checks the ones it uses.
struct CodecSpec {
    CodecKind kind = CodecKind::raw;
    // zstd, and zstd after depth quantization: 1 (fastest) to 22 (smallest).
    int level = 3;
    // jpeg: 1 to 100.
    int quality = 90;
    // depth: 32 keeps float32, 24 and 16 quantize to unsigned normalized.
    int bits = 32;
    // depth: the lossless codec that follows quantization (raw, rle, lz4, zstd).
    CodecKind then = CodecKind::lz4;
};

// The textual form, also each codec's name: "raw", "rle", "lz4", "zstd:3",
// "jpeg:90", "depth16+lz4", "depth24+zstd:5", "depth32+rle". Settings are
// always spelled out, so a name says exactly what ran.
CodecSpec parse_codec_spec(std::string_view text);
std::string to_string(const CodecSpec& spec);

class Codec {
public:
    virtual ~Codec() = default;

    virtual CodecKind kind() const = 0;
    virtual std::string name() const = 0;
    // Whether decode(encode(p)) == p bit for bit for every plane it accepts.
    virtual bool lossless() const = 0;
    virtual bool accepts(PlaneFormat format) const = 0;

    // Header plus payload. Throws CodecError when the plane's format is not
    // accepted or its pixel span does not match its shape.
    std::vector<std::uint8_t> encode(const PlaneView& plane) const;

    // Decodes an encoding of this codec's kind into out, which must hold
    // expected.size_bytes() bytes. Settings that decoding needs travel in
    // the header, so any codec of a kind decodes every encoding of that
    // kind. Throws CodecError for anything but a well-formed encoding of a
    // plane of exactly the expected shape.
    void decode(std::span<const std::uint8_t> encoded, const PlaneShape& expected,
                std::span<std::uint8_t> out) const;
    std::vector<std::uint8_t> decode(std::span<const std::uint8_t> encoded,
                                     const PlaneShape& expected) const;

protected:
    // Appends the payload for a plane with at least one pixel, already
    // checked against accepts() and its shape.
    virtual void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const = 0;
    // The byte the header carries for the decoder (depth: the bit depth).
    virtual std::uint8_t detail() const { return 0; }
    // Fills out (shape.size_bytes() bytes, at least one pixel) from a
    // payload whose header has been checked against the expected shape.
    virtual void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape& shape,
                                std::uint8_t detail, std::span<std::uint8_t> out) const = 0;
};

// Throws CodecError for settings out of range, naming the field and range.
std::unique_ptr<Codec> make_codec(const CodecSpec& spec);

}  // namespace tessera::composite
