// JPEG through libjpeg-turbo's TurboJPEG API, quality a setting: the
// smallest transfers, for rgba8 color only, and lossy only in R, G and B.
//
// JPEG has no alpha, and compositing needs it exact (an alpha of 0 marks
// a pixel that must not cover anything), so alpha travels losslessly
// beside the JPEG: as one byte when the whole plane has one alpha (every
// opaque frame), else as a run-length stream of the alpha bytes. Chroma is
// not subsampled (4:4:4): subsampling smears color across the hard edges
// that tile and depth compositing put side by side.
//
// Payload: u8 alpha form (0 constant, 1 run-length), u8 constant alpha,
// u32 JPEG size, the JPEG, then the alpha stream for form 1.
#include <turbojpeg.h>

#include <memory>
#include <string>

#include "codecs/codec_bytes.hpp"
#include "codecs/codec_kinds.hpp"
#include "tessera/composite/codec_run_length.hpp"

namespace tessera::composite {

namespace {

constexpr std::size_t prefix_size = 6;
constexpr std::uint8_t alpha_constant = 0;
constexpr std::uint8_t alpha_run_length = 1;
// The largest side a JPEG frame header can state.
constexpr std::uint32_t max_side = 65535;
// The rows of a plane run bottom-up; so the JPEG itself stands upright.
constexpr int row_order = TJFLAG_BOTTOMUP;

struct TjDestroy {
    void operator()(void* handle) const { tjDestroy(handle); }
};
using TjHandle = std::unique_ptr<void, TjDestroy>;

class JpegCodec final : public Codec {
public:
    explicit JpegCodec(int quality) : quality_(quality) {}

    CodecKind kind() const override { return CodecKind::jpeg; }
    std::string name() const override { return "jpeg:" + std::to_string(quality_); }
    bool lossless() const override { return false; }
    bool accepts(PlaneFormat format) const override { return format == PlaneFormat::rgba8; }

protected:
    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        const auto [format, width, height] = plane.shape;
        if (width > max_side || height > max_side) {
            codec_fail(name(), "encode",
                       "plane of " + std::to_string(width) + "x" + std::to_string(height) +
                           ", expected at most 65535 on a side");
        }
        const TjHandle handle(tjInitCompress());
        if (!handle)
            codec_fail(name(), "encode", std::string("tjInitCompress: ") + tjGetErrorStr2(nullptr));

        const std::size_t at = out.size();
        const unsigned long bound =
            tjBufSize(static_cast<int>(width), static_cast<int>(height), TJSAMP_444);
        out.resize(at + prefix_size + bound);
        unsigned char* jpeg = out.data() + at + prefix_size;
        unsigned long jpeg_size = bound;
        // NOREALLOC: TurboJPEG writes into our buffer, sized by tjBufSize.
        if (tjCompress2(handle.get(), plane.pixels.data(), static_cast<int>(width),
                        static_cast<int>(width) * 4, static_cast<int>(height), TJPF_RGBA, &jpeg,
                        &jpeg_size, TJSAMP_444, quality_, TJFLAG_NOREALLOC | row_order) != 0) {
            codec_fail(name(), "encode",
                       std::string("tjCompress2: ") + tjGetErrorStr2(handle.get()));
        }
        out.resize(at + prefix_size + jpeg_size);
        bytes::store_le(out.data() + at + 2, static_cast<std::uint32_t>(jpeg_size));

        const std::uint8_t* alpha = plane.pixels.data() + 3;
        const std::size_t pixels = plane.pixels.size() / 4;
        bool constant = true;
        for (std::size_t i = 1; i < pixels && constant; ++i) constant = alpha[4 * i] == alpha[0];
        out[at] = constant ? alpha_constant : alpha_run_length;
        out[at + 1] = constant ? alpha[0] : 0;
        if (!constant) run_length::encode(alpha, pixels, 4, out);
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape& shape,
                        std::uint8_t, std::span<std::uint8_t> out) const override {
        if (payload.size() < prefix_size) {
            codec_fail("jpeg", "decode",
                       "payload of " + std::to_string(payload.size()) +
                           " bytes, expected at least " + std::to_string(prefix_size));
        }
        const std::uint8_t form = payload[0];
        if (form != alpha_constant && form != alpha_run_length) {
            codec_fail(
                "jpeg", "decode",
                "alpha form " + std::to_string(form) + ", expected 0 (constant) or 1 (run-length)");
        }
        const std::size_t jpeg_size = bytes::load_le<std::uint32_t>(payload.data() + 2);
        if (jpeg_size > payload.size() - prefix_size) {
            codec_fail("jpeg", "decode",
                       "JPEG truncated: declares " + std::to_string(jpeg_size) + " bytes, got " +
                           std::to_string(payload.size() - prefix_size));
        }
        if (shape.width > max_side || shape.height > max_side) {
            codec_fail("jpeg", "decode",
                       "plane of " + std::to_string(shape.width) + "x" +
                           std::to_string(shape.height) + ", expected at most 65535 on a side");
        }
        const auto jpeg = payload.subspan(prefix_size, jpeg_size);
        const auto alpha = payload.subspan(prefix_size + jpeg_size);

        const TjHandle handle(tjInitDecompress());
        if (!handle)
            codec_fail("jpeg", "decode",
                       std::string("tjInitDecompress: ") + tjGetErrorStr2(nullptr));
        int width = 0, height = 0, subsampling = 0, colorspace = 0;
        if (tjDecompressHeader3(handle.get(), jpeg.data(), jpeg.size(), &width, &height,
                                &subsampling, &colorspace) != 0) {
            codec_fail("jpeg", "decode",
                       std::string("malformed JPEG header: ") + tjGetErrorStr2(handle.get()));
        }
        if (static_cast<std::uint32_t>(width) != shape.width ||
            static_cast<std::uint32_t>(height) != shape.height) {
            codec_fail("jpeg", "decode",
                       "JPEG of " + std::to_string(width) + "x" + std::to_string(height) +
                           ", expected " + std::to_string(shape.width) + "x" +
                           std::to_string(shape.height));
        }
        // A corrupt stream must fail, not decode to a plausible image, and
        // a hostile progressive one must not take unbounded time.
        const int flags = row_order | TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS;
        if (tjDecompress2(handle.get(), jpeg.data(), jpeg.size(), out.data(), width, width * 4,
                          height, TJPF_RGBA, flags) != 0) {
            codec_fail("jpeg", "decode",
                       std::string("malformed JPEG: ") + tjGetErrorStr2(handle.get()));
        }

        const std::size_t pixels = out.size() / 4;
        if (form == alpha_constant) {
            if (!alpha.empty()) {
                codec_fail("jpeg", "decode",
                           std::to_string(alpha.size()) +
                               " trailing bytes after the JPEG of a constant-alpha plane");
            }
            for (std::size_t i = 0; i < pixels; ++i) out[4 * i + 3] = payload[1];
        } else {
            run_length::decode(alpha, out.data() + 3, pixels, 4, "jpeg");
        }
    }

private:
    int quality_;
};

}  // namespace

std::unique_ptr<Codec> make_jpeg_codec(int quality) { return std::make_unique<JpegCodec>(quality); }

}  // namespace tessera::composite
