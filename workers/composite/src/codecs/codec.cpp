#include "tessera/composite/codec.hpp"

#include <string>

#include "codecs/codec_kinds.hpp"
#include "tessera/composite/codec_header.hpp"

namespace tessera::composite {

namespace {

std::string describe(const PlaneShape& shape) {
    return std::string(to_string(shape.format)) + " " + std::to_string(shape.width) + "x" +
           std::to_string(shape.height);
}

}  // namespace

void codec_fail(std::string_view codec, std::string_view stage, const std::string& message) {
    throw CodecError(std::string(codec) + " " + std::string(stage) + ": " + message);
}

std::vector<std::uint8_t> Codec::encode(const PlaneView& plane) const {
    if (!accepts(plane.shape.format)) {
        codec_fail(name(), "encode",
                   "cannot take " + std::string(to_string(plane.shape.format)) + " planes");
    }
    if (plane.pixels.size() != plane.shape.size_bytes()) {
        codec_fail(name(), "encode",
                   "pixels of a " + describe(plane.shape) + " plane: got " +
                       std::to_string(plane.pixels.size()) + " bytes, expected " +
                       std::to_string(plane.shape.size_bytes()));
    }
    std::vector<std::uint8_t> out(encoded_header_size);
    // An empty plane has an empty payload, so no codec sees zero pixels.
    if (plane.shape.size_bytes() != 0) {
        encode_payload(plane, out);
    }
    const EncodedHeader header{.codec = kind(),
                               .shape = plane.shape,
                               .detail = detail(),
                               .payload_size = out.size() - encoded_header_size};
    write_header(header,
                 std::span<std::uint8_t, encoded_header_size>(out.data(), encoded_header_size));
    return out;
}

void Codec::decode(std::span<const std::uint8_t> encoded, const PlaneShape& expected,
                   std::span<std::uint8_t> out) const {
    const std::string_view codec = to_string(kind());
    EncodedHeader header;
    try {
        header = read_header(encoded);
    } catch (const CodecError& e) {
        codec_fail(codec, "decode", e.what());
    }
    if (header.codec != kind()) {
        codec_fail(codec, "decode",
                   "header names codec " + std::string(to_string(header.codec)) + ", expected " +
                       std::string(codec));
    }
    if (header.shape != expected) {
        codec_fail(codec, "decode",
                   "header describes a " + describe(header.shape) + " plane, expected " +
                       describe(expected));
    }
    if (!accepts(expected.format)) {
        codec_fail(codec, "decode",
                   "cannot take " + std::string(to_string(expected.format)) + " planes");
    }
    if (out.size() != expected.size_bytes()) {
        codec_fail(codec, "decode",
                   "output for a " + describe(expected) + " plane: got " +
                       std::to_string(out.size()) + " bytes, expected " +
                       std::to_string(expected.size_bytes()));
    }
    const auto payload = encoded.subspan(encoded_header_size);
    if (expected.size_bytes() == 0) {
        if (!payload.empty()) {
            codec_fail(codec, "decode",
                       "payload of an empty plane: got " + std::to_string(payload.size()) +
                           " bytes, expected 0");
        }
        return;
    }
    decode_payload(payload, expected, header.detail, out);
}

std::vector<std::uint8_t> Codec::decode(std::span<const std::uint8_t> encoded,
                                        const PlaneShape& expected) const {
    // The output is sized by the caller's expectation, never by the header.
    std::vector<std::uint8_t> out(expected.size_bytes());
    decode(encoded, expected, out);
    return out;
}

std::unique_ptr<Codec> make_codec(const CodecSpec& spec) {
    const auto in_range = [](std::string_view field, int value, int low, int high) {
        if (value < low || value > high) {
            codec_fail("codec spec", "check",
                       std::string(field) + " is " + std::to_string(value) + ", expected " +
                           std::to_string(low) + " to " + std::to_string(high));
        }
    };
    switch (spec.kind) {
        case CodecKind::raw:
            return make_raw_codec();
        case CodecKind::rle:
            return make_rle_codec();
        case CodecKind::lz4:
            return make_lz4_codec();
        case CodecKind::zstd:
            in_range("zstd level", spec.level, 1, 22);
            return make_zstd_codec(spec.level);
        case CodecKind::jpeg:
            in_range("jpeg quality", spec.quality, 1, 100);
            return make_jpeg_codec(spec.quality);
        case CodecKind::depth: {
            if (spec.bits != 16 && spec.bits != 24 && spec.bits != 32) {
                codec_fail(
                    "codec spec", "check",
                    "depth bits is " + std::to_string(spec.bits) + ", expected 16, 24 or 32");
            }
            if (spec.then == CodecKind::depth || spec.then == CodecKind::jpeg) {
                codec_fail("codec spec", "check",
                           "depth is followed by " + std::string(to_string(spec.then)) +
                               ", expected a lossless codec (raw, rle, lz4, zstd)");
            }
            auto then = make_codec(CodecSpec{.kind = spec.then, .level = spec.level});
            return make_depth_codec(spec.bits, std::move(then));
        }
    }
    codec_fail("codec spec", "check",
               "codec kind " + std::to_string(static_cast<int>(spec.kind)) +
                   " is unknown, expected raw, rle, lz4, zstd, jpeg or depth");
}

}  // namespace tessera::composite
