// Depth: float32 kept as is, or quantized to 24- or 16-bit unsigned
// normalized, then any lossless codec. Quantization is the only loss:
// q = round(d * (2^bits - 1)), so a decoded depth is off by at most half a
// step (plus float32 rounding), i.e. within 1 / (2^bits - 1) of the range.
//
// Quantized depth is defined for window depth in [0, 1]; anything else
// (NaN, infinities, out of range) is refused at encode rather than clamped,
// because compositing gives NaN a meaning that no quantized value has.
// float32 carries such depth unchanged.
//
// The header's detail byte is the bit depth; the payload is the following
// codec's complete encoding (its own header included) of the depth32f,
// depth24 or depth16 plane.
#include <cmath>
#include <cstring>
#include <string>

#include "codecs/codec_kinds.hpp"
#include "tessera/composite/codec_header.hpp"

namespace tessera::composite {

namespace {

PlaneFormat quantized_format(int bits) {
    switch (bits) {
        case 16:
            return PlaneFormat::depth16;
        case 24:
            return PlaneFormat::depth24;
        default:
            return PlaneFormat::depth32f;
    }
}

class DepthCodec final : public Codec {
public:
    DepthCodec(int bits, std::unique_ptr<Codec> then) : bits_(bits), then_(std::move(then)) {}

    CodecKind kind() const override { return CodecKind::depth; }
    std::string name() const override {
        return "depth" + std::to_string(bits_) + "+" + then_->name();
    }
    bool lossless() const override { return bits_ == 32; }
    bool accepts(PlaneFormat format) const override { return format == PlaneFormat::depth32f; }

protected:
    std::uint8_t detail() const override { return static_cast<std::uint8_t>(bits_); }

    void encode_payload(const PlaneView& plane, std::vector<std::uint8_t>& out) const override {
        std::vector<std::uint8_t> encoded;
        if (bits_ == 32) {
            encoded = then_->encode(plane);
        } else {
            const PlaneShape shape{quantized_format(bits_), plane.shape.width, plane.shape.height};
            const std::vector<std::uint8_t> quantized = quantize(plane, shape);
            encoded = then_->encode(PlaneView{shape, quantized});
        }
        out.insert(out.end(), encoded.begin(), encoded.end());
    }

    void decode_payload(std::span<const std::uint8_t> payload, const PlaneShape& shape,
                        std::uint8_t detail, std::span<std::uint8_t> out) const override {
        if (detail != 16 && detail != 24 && detail != 32) {
            codec_fail("depth", "decode",
                       "header states " + std::to_string(detail) + " bits, expected 16, 24 or 32");
        }
        EncodedHeader inner;
        try {
            inner = read_header(payload);
        } catch (const CodecError& e) {
            codec_fail("depth", "decode", std::string("inner encoding: ") + e.what());
        }
        if (inner.codec == CodecKind::depth || inner.codec == CodecKind::jpeg) {
            codec_fail("depth", "decode",
                       "inner codec " + std::string(to_string(inner.codec)) +
                           ", expected raw, rle, lz4 or zstd");
        }
        const int bits = detail;
        const PlaneShape quantized{quantized_format(bits), shape.width, shape.height};
        const auto decoder = make_codec(CodecSpec{.kind = inner.codec});
        std::vector<std::uint8_t> q;
        try {
            if (bits == 32) {
                decoder->decode(payload, quantized, out);
                return;
            }
            q = decoder->decode(payload, quantized);
        } catch (const CodecError& e) {
            codec_fail("depth", "decode", std::string("inner encoding: ") + e.what());
        }
        dequantize(q, bits, out);
    }

private:
    std::vector<std::uint8_t> quantize(const PlaneView& plane, const PlaneShape& shape) const {
        const std::size_t pixels = std::size_t{plane.shape.width} * plane.shape.height;
        const std::uint8_t* bytes = plane.pixels.data();
        const auto depth = [bytes](std::size_t i) {
            float d;
            std::memcpy(&d, bytes + 4 * i, sizeof d);
            return d;
        };
        // Checked in a pass of its own, so the quantizing loops below have
        // no branch and vectorize.
        bool in_range = true;
        for (std::size_t i = 0; i < pixels; ++i) in_range &= depth(i) >= 0.0f && depth(i) <= 1.0f;
        if (!in_range) {
            std::size_t i = 0;
            while (depth(i) >= 0.0f && depth(i) <= 1.0f) ++i;
            codec_fail(name(), "encode",
                       "depth " + std::to_string(depth(i)) + " at pixel (" +
                           std::to_string(i % plane.shape.width) + ", " +
                           std::to_string(i / plane.shape.width) +
                           "), expected window depth in [0, 1]; depth32 carries any float");
        }
        const double scale = std::ldexp(1.0, bits_) - 1.0;
        std::vector<std::uint8_t> q(pixels * bytes_per_pixel(shape.format));
        // d >= 0, so adding a half and truncating rounds to nearest; every
        // value fits an int32, which converts from double in SIMD.
        const auto quantized = [&](std::size_t i) {
            return static_cast<std::uint32_t>(
                static_cast<std::int32_t>(static_cast<double>(depth(i)) * scale + 0.5));
        };
        if (bits_ == 16) {
            for (std::size_t i = 0; i < pixels; ++i) {
                const std::uint32_t v = quantized(i);
                q[2 * i] = static_cast<std::uint8_t>(v);
                q[2 * i + 1] = static_cast<std::uint8_t>(v >> 8);
            }
        } else {
            for (std::size_t i = 0; i < pixels; ++i) {
                const std::uint32_t v = quantized(i);
                q[3 * i] = static_cast<std::uint8_t>(v);
                q[3 * i + 1] = static_cast<std::uint8_t>(v >> 8);
                q[3 * i + 2] = static_cast<std::uint8_t>(v >> 16);
            }
        }
        return q;
    }

    static void dequantize(const std::vector<std::uint8_t>& q, int bits,
                           std::span<std::uint8_t> out) {
        const std::size_t pixels = out.size() / 4;
        const double scale = std::ldexp(1.0, bits) - 1.0;
        const auto store = [&out](std::size_t i, std::uint32_t v, double s) {
            const auto d =
                static_cast<float>(static_cast<double>(static_cast<std::int32_t>(v)) / s);
            std::memcpy(out.data() + 4 * i, &d, sizeof d);
        };
        if (bits == 16) {
            for (std::size_t i = 0; i < pixels; ++i) {
                store(i, std::uint32_t{q[2 * i]} | std::uint32_t{q[2 * i + 1]} << 8, scale);
            }
        } else {
            for (std::size_t i = 0; i < pixels; ++i) {
                store(i,
                      std::uint32_t{q[3 * i]} | std::uint32_t{q[3 * i + 1]} << 8 |
                          std::uint32_t{q[3 * i + 2]} << 16,
                      scale);
            }
        }
    }

    int bits_;
    std::unique_ptr<Codec> then_;
};

}  // namespace

std::unique_ptr<Codec> make_depth_codec(int bits, std::unique_ptr<Codec> then) {
    return std::make_unique<DepthCodec>(bits, std::move(then));
}

}  // namespace tessera::composite
