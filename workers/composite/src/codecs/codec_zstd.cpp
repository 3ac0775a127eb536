// zstd over the interleaved plane, level a setting: from near LZ4 speed at
// level 1 to the smallest transfers at high levels, for slow links.
#include <zstd.h>

#include <string>

#include "codecs/codec_kinds.hpp"

namespace tessera::composite {

namespace {

class ZstdCodec final : public Codec {
public:
    explicit ZstdCodec(int level) : level_(level) {}

    CodecKind kind() const override { return CodecKind::zstd; }
    std::string name() const override { return "zstd:" + std::to_string(level_); }
    bool lossless() const override { return true; }
    bool accepts(PlaneFormat) const override { return true; }

protected:
    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        const std::size_t at = out.size();
        const std::size_t bound = ZSTD_compressBound(plane.pixels.size());
        out.resize(at + bound);
        const std::size_t written =
            ZSTD_compress(out.data() + at, bound, plane.pixels.data(), plane.pixels.size(), level_);
        if (ZSTD_isError(written)) {
            codec_fail(name(), "encode",
                       std::string("ZSTD_compress: ") + ZSTD_getErrorName(written));
        }
        out.resize(at + written);
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape&, std::uint8_t,
                        std::span<std::uint8_t> out) const override {
        const unsigned long long content = ZSTD_getFrameContentSize(payload.data(), payload.size());
        if (content == ZSTD_CONTENTSIZE_ERROR) {
            codec_fail("zstd", "decode", "payload is not a zstd frame");
        }
        if (content == ZSTD_CONTENTSIZE_UNKNOWN) {
            codec_fail("zstd", "decode",
                       "zstd frame does not declare its size, expected " +
                           std::to_string(out.size()) + " bytes");
        }
        if (content != out.size()) {
            codec_fail("zstd", "decode",
                       "zstd frame declares " + std::to_string(content) + " bytes, expected " +
                           std::to_string(out.size()));
        }
        const std::size_t decoded =
            ZSTD_decompress(out.data(), out.size(), payload.data(), payload.size());
        if (ZSTD_isError(decoded)) {
            codec_fail("zstd", "decode",
                       std::string("malformed zstd frame: ") + ZSTD_getErrorName(decoded));
        }
        if (decoded != out.size()) {
            codec_fail("zstd", "decode",
                       "frame decodes to " + std::to_string(decoded) + " bytes, expected " +
                           std::to_string(out.size()));
        }
    }

private:
    int level_;
};

}  // namespace

std::unique_ptr<Codec> make_zstd_codec(int level) { return std::make_unique<ZstdCodec>(level); }

}  // namespace tessera::composite
