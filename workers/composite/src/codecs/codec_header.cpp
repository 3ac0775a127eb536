#include "tessera/composite/codec_header.hpp"

#include <algorithm>
#include <array>
#include <string>

#include "codecs/codec_bytes.hpp"
#include "codecs/codec_kinds.hpp"

namespace tessera::composite {

namespace {

constexpr std::array<std::uint8_t, 4> magic = {'T', 'S', 'P', 'L'};

[[noreturn]] void header_fail(const std::string& message) { codec_fail("header", "read", message); }

bool known_codec(std::uint8_t v) {
    return v >= static_cast<std::uint8_t>(CodecKind::raw) &&
           v <= static_cast<std::uint8_t>(CodecKind::depth);
}

bool known_format(std::uint8_t v) {
    return v >= static_cast<std::uint8_t>(PlaneFormat::rgba8) &&
           v <= static_cast<std::uint8_t>(PlaneFormat::depth16);
}

}  // namespace

void write_header(const EncodedHeader& header, std::span<std::uint8_t, encoded_header_size> out) {
    std::copy(magic.begin(), magic.end(), out.begin());
    out[4] = encoded_header_version;
    out[5] = static_cast<std::uint8_t>(header.codec);
    out[6] = static_cast<std::uint8_t>(header.shape.format);
    out[7] = header.detail;
    bytes::store_le(out.data() + 8, header.shape.width);
    bytes::store_le(out.data() + 12, header.shape.height);
    bytes::store_le(out.data() + 16, header.payload_size);
}

EncodedHeader read_header(std::span<const std::uint8_t> encoded) {
    if (encoded.size() < encoded_header_size) {
        header_fail("truncated: got " + std::to_string(encoded.size()) +
                    " bytes, expected at least " + std::to_string(encoded_header_size));
    }
    if (!std::equal(magic.begin(), magic.end(), encoded.begin())) {
        header_fail("bad magic: expected \"TSPL\"");
    }
    if (encoded[4] != encoded_header_version) {
        header_fail("version " + std::to_string(encoded[4]) + ", expected " +
                    std::to_string(encoded_header_version));
    }
    if (!known_codec(encoded[5])) {
        header_fail("unknown codec " + std::to_string(encoded[5]) + ", expected 1 to " +
                    std::to_string(static_cast<int>(CodecKind::depth)));
    }
    if (!known_format(encoded[6])) {
        header_fail("unknown plane format " + std::to_string(encoded[6]) + ", expected 1 to " +
                    std::to_string(static_cast<int>(PlaneFormat::depth16)));
    }
    EncodedHeader header;
    header.codec = static_cast<CodecKind>(encoded[5]);
    header.shape.format = static_cast<PlaneFormat>(encoded[6]);
    header.detail = encoded[7];
    header.shape.width = bytes::load_le<std::uint32_t>(encoded.data() + 8);
    header.shape.height = bytes::load_le<std::uint32_t>(encoded.data() + 12);
    header.payload_size = bytes::load_le<std::uint64_t>(encoded.data() + 16);
    const std::uint64_t follows = encoded.size() - encoded_header_size;
    if (header.payload_size > follows) {
        header_fail("truncated: header declares " + std::to_string(header.payload_size) +
                    " payload bytes, got " + std::to_string(follows));
    }
    if (header.payload_size < follows) {
        header_fail("trailing bytes: header declares " + std::to_string(header.payload_size) +
                    " payload bytes, got " + std::to_string(follows));
    }
    return header;
}

}  // namespace tessera::composite
