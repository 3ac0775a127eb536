// The plane's bytes as they are: the baseline every other codec is measured
// against, and the right choice on links faster than any compressor.
#include <cstring>
#include <string>

#include "codecs/codec_kinds.hpp"

namespace tessera::composite {

namespace {

class RawCodec final : public Codec {
public:
    CodecKind kind() const override { return CodecKind::raw; }
    std::string name() const override { return "raw"; }
    bool lossless() const override { return true; }
    bool accepts(PlaneFormat) const override { return true; }

protected:
    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        out.insert(out.end(), plane.pixels.begin(), plane.pixels.end());
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape&, std::uint8_t,
                        std::span<std::uint8_t> out) const override {
        if (payload.size() != out.size()) {
            codec_fail("raw", "decode",
                       "payload of " + std::to_string(payload.size()) + " bytes, expected " +
                           std::to_string(out.size()));
        }
        std::memcpy(out.data(), payload.data(), out.size());
    }
};

}  // namespace

std::unique_ptr<Codec> make_raw_codec() { return std::make_unique<RawCodec>(); }

}  // namespace tessera::composite
