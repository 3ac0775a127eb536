// LZ4 over the interleaved plane: the fastest general compressor, for links
// where compression must cost less than the bytes it saves.
#include <lz4.h>

#include <string>

#include "codecs/codec_kinds.hpp"

namespace tessera::composite {

namespace {

class Lz4Codec final : public Codec {
public:
    CodecKind kind() const override { return CodecKind::lz4; }
    std::string name() const override { return "lz4"; }
    bool lossless() const override { return true; }
    bool accepts(PlaneFormat) const override { return true; }

protected:
    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        if (plane.pixels.size() > LZ4_MAX_INPUT_SIZE) {
            codec_fail(name(), "encode",
                       "plane of " + std::to_string(plane.pixels.size()) +
                           " bytes, expected at most " + std::to_string(LZ4_MAX_INPUT_SIZE));
        }
        const int size = static_cast<int>(plane.pixels.size());
        const std::size_t at = out.size();
        out.resize(at + static_cast<std::size_t>(LZ4_compressBound(size)));
        const int written = LZ4_compress_default(reinterpret_cast<const char*>(plane.pixels.data()),
                                                 reinterpret_cast<char*>(out.data() + at), size,
                                                 LZ4_compressBound(size));
        if (written <= 0) {
            codec_fail(name(), "encode",
                       "LZ4_compress_default failed on " + std::to_string(size) + " bytes");
        }
        out.resize(at + static_cast<std::size_t>(written));
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape&, std::uint8_t,
                        std::span<std::uint8_t> out) const override {
        if (out.size() > LZ4_MAX_INPUT_SIZE) {
            codec_fail("lz4", "decode",
                       "plane of " + std::to_string(out.size()) + " bytes, expected at most " +
                           std::to_string(LZ4_MAX_INPUT_SIZE));
        }
        const int bound = LZ4_compressBound(static_cast<int>(out.size()));
        if (payload.size() > static_cast<std::size_t>(bound)) {
            codec_fail("lz4", "decode",
                       "payload of " + std::to_string(payload.size()) +
                           " bytes, expected at most " + std::to_string(bound) +
                           " for a plane of " + std::to_string(out.size()));
        }
        const int decoded = LZ4_decompress_safe(
            reinterpret_cast<const char*>(payload.data()), reinterpret_cast<char*>(out.data()),
            static_cast<int>(payload.size()), static_cast<int>(out.size()));
        if (decoded < 0) {
            codec_fail("lz4", "decode",
                       "malformed lz4 block of " + std::to_string(payload.size()) + " bytes");
        }
        if (static_cast<std::size_t>(decoded) != out.size()) {
            codec_fail("lz4", "decode",
                       "block decodes to " + std::to_string(decoded) + " bytes, expected " +
                           std::to_string(out.size()));
        }
    }
};

}  // namespace

std::unique_ptr<Codec> make_lz4_codec() { return std::make_unique<Lz4Codec>(); }

}  // namespace tessera::composite
