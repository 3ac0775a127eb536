// Run-length coding per component byte, as Equalizer's default compressor:
// each byte position of a pixel (R, G, B, A of rgba8; each byte of each
// float of the float formats) is one run-length stream. Cleared background
// and flat shading give long runs in every stream; noise costs at most one
// control byte per 128.
//
// Payload: one u32 stream length per byte position, then the streams.
#include <string>

#include "codecs/codec_bytes.hpp"
#include "codecs/codec_kinds.hpp"
#include "tessera/composite/codec_run_length.hpp"

namespace tessera::composite {

namespace {

class RleCodec final : public Codec {
public:
    CodecKind kind() const override { return CodecKind::rle; }
    std::string name() const override { return "rle"; }
    bool lossless() const override { return true; }
    bool accepts(PlaneFormat) const override { return true; }

protected:
    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        const std::size_t stride = bytes_per_pixel(plane.shape.format);
        const std::size_t pixels = plane.pixels.size() / stride;
        const std::size_t table = out.size();
        out.resize(table + 4 * stride);
        for (std::size_t c = 0; c < stride; ++c) {
            const std::size_t begin = out.size();
            run_length::encode(plane.pixels.data() + c, pixels, stride, out);
            bytes::store_le(out.data() + table + 4 * c,
                            static_cast<std::uint32_t>(out.size() - begin));
        }
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape& shape,
                        std::uint8_t, std::span<std::uint8_t> out) const override {
        const std::size_t stride = bytes_per_pixel(shape.format);
        const std::size_t pixels = out.size() / stride;
        const std::size_t table = 4 * stride;
        if (payload.size() < table) {
            codec_fail("rle", "decode",
                       "payload of " + std::to_string(payload.size()) +
                           " bytes is shorter than its stream table of " + std::to_string(table));
        }
        std::size_t at = table;
        for (std::size_t c = 0; c < stride; ++c) {
            const std::size_t length = bytes::load_le<std::uint32_t>(payload.data() + 4 * c);
            if (length > payload.size() - at) {
                codec_fail("rle", "decode",
                           "stream " + std::to_string(c) + " declares " + std::to_string(length) +
                               " bytes, got " + std::to_string(payload.size() - at));
            }
            run_length::decode(payload.subspan(at, length), out.data() + c, pixels, stride, "rle");
            at += length;
        }
        if (at != payload.size()) {
            codec_fail("rle", "decode",
                       "payload has " + std::to_string(payload.size() - at) +
                           " trailing bytes after its " + std::to_string(stride) + " streams");
        }
    }
};

}  // namespace

std::unique_ptr<Codec> make_rle_codec() { return std::make_unique<RleCodec>(); }

}  // namespace tessera::composite
