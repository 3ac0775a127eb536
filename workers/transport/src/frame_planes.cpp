#include "frame_planes.hpp"

#include <cstring>
#include <span>

namespace tessera::transport::detail {

using composite::CodecError;
using composite::PixelViewport;
using composite::PlaneFormat;
using composite::PlaneShape;

namespace {

// Where the region of interest starts in a buffer of the viewport's rows.
std::size_t offset_of(const PixelViewport& roi, const PixelViewport& viewport,
                      std::size_t pixel_bytes) {
    return (static_cast<std::size_t>(roi.y) * static_cast<std::size_t>(viewport.w) +
            static_cast<std::size_t>(roi.x)) *
           pixel_bytes;
}

void release_owner(void* /*data*/, void* hint) {
    delete static_cast<std::shared_ptr<const void>*>(hint);
}

// A payload that is `bytes` of `owner`'s buffers, which it keeps alive.
zmq::message_t borrowed_payload(const std::shared_ptr<const void>& owner, const std::uint8_t* bytes,
                                std::size_t size) {
    auto held = std::make_unique<std::shared_ptr<const void>>(owner);
    // ZeroMQ only reads a part it sends; it takes a mutable pointer all the same.
    zmq::message_t part(const_cast<std::uint8_t*>(bytes), size, release_owner, held.get());
    held.release();
    return part;
}

}  // namespace

std::string describe(const PixelViewport& v) {
    std::string text = "[";
    for (const int value : {v.x, v.y, v.w, v.h}) {
        if (text.size() > 1) text += ' ';
        text += std::to_string(value);
    }
    return text + "]";
}

[[noreturn]] void fail(const std::string& what) { throw TransportError("decode_frame: " + what); }

bool full_rows(const PixelViewport& roi, const PixelViewport& viewport) {
    return roi.x == 0 && roi.w == viewport.w;
}

void encode_plane(const composite::CodecSpec& spec, PlaneFormat format, const std::uint8_t* buffer,
                  const PixelViewport& roi, const PixelViewport& viewport,
                  const std::shared_ptr<const void>* owner, v1::PlaneTransfer& transfer,
                  std::vector<zmq::message_t>& payloads) {
    const auto codec = composite::make_codec(spec);
    const PlaneShape shape{format, static_cast<std::uint32_t>(roi.w),
                           static_cast<std::uint32_t>(roi.h)};
    const std::size_t pixel_bytes = composite::bytes_per_pixel(format);
    const std::size_t stride = static_cast<std::size_t>(viewport.w) * pixel_bytes;
    const std::size_t row_bytes = static_cast<std::size_t>(roi.w) * pixel_bytes;
    const std::size_t size = row_bytes * static_cast<std::size_t>(roi.h);
    const std::uint8_t* source = buffer + offset_of(roi, viewport, pixel_bytes);
    const bool raw = spec.kind == composite::CodecKind::raw;
    transfer.set_codec(codec->name());
    transfer.set_raw_size(size);
    if (raw && owner && full_rows(roi, viewport)) {
        transfer.set_encoded_size(size);
        payloads.push_back(borrowed_payload(*owner, source, size));
        return;
    }
    std::vector<std::uint8_t> cropped;
    std::span<const std::uint8_t> pixels;
    if (full_rows(roi, viewport)) {
        // Whole rows lie one after another: the codec reads them in place.
        pixels = {source, size};
    } else {
        cropped.resize(size);
        for (int y = 0; y < roi.h; ++y) {
            std::memcpy(cropped.data() + static_cast<std::size_t>(y) * row_bytes,
                        source + static_cast<std::size_t>(y) * stride, row_bytes);
        }
        if (raw) {
            transfer.set_encoded_size(size);
            payloads.push_back(make_payload(std::move(cropped)));
            return;
        }
        pixels = cropped;
    }
    std::vector<std::uint8_t> encoded =
        raw ? std::vector<std::uint8_t>(pixels.begin(), pixels.end())
            : codec->encode({shape, pixels});
    transfer.set_encoded_size(encoded.size());
    payloads.push_back(make_payload(std::move(encoded)));
}

void decode_plane(const char* plane, const v1::PlaneTransfer& transfer, PlaneFormat format,
                  const zmq::message_t& payload, std::uint8_t* buffer, const PixelViewport& roi,
                  const PixelViewport& viewport) {
    if (transfer.has_shared()) {
        // Only a SharedMemoryReader, on a link of this host, may take it.
        fail(std::string(plane) + " plane names shared memory " + transfer.shared().path() +
             ", expected its bytes in the payload");
    }
    const PlaneShape shape{format, static_cast<std::uint32_t>(roi.w),
                           static_cast<std::uint32_t>(roi.h)};
    if (transfer.raw_size() != shape.size_bytes()) {
        fail(std::string(plane) + " plane of " + std::to_string(transfer.raw_size()) +
             " raw bytes, expected " + std::to_string(shape.size_bytes()) + " for " +
             std::string(composite::to_string(format)) + " region of interest " + describe(roi));
    }
    if (transfer.encoded_size() != payload.size()) {
        fail(std::string(plane) + " plane of " + std::to_string(transfer.encoded_size()) +
             " encoded bytes, its payload holds " + std::to_string(payload.size()));
    }
    try {
        const auto codec = composite::make_codec(composite::parse_codec_spec(transfer.codec()));
        const bool raw = codec->kind() == composite::CodecKind::raw;
        if (raw && payload.size() != shape.size_bytes()) {
            fail(std::string(plane) + " plane: raw payload of " + std::to_string(payload.size()) +
                 " bytes, expected " + std::to_string(shape.size_bytes()) + ", the pixels alone");
        }
        const std::size_t pixel_bytes = composite::bytes_per_pixel(format);
        const std::size_t stride = static_cast<std::size_t>(viewport.w) * pixel_bytes;
        const std::size_t row_bytes = static_cast<std::size_t>(roi.w) * pixel_bytes;
        std::uint8_t* target = buffer + offset_of(roi, viewport, pixel_bytes);
        const auto bytes = payload_bytes(payload);
        if (raw) {
            for (int y = 0; y < roi.h; ++y) {
                std::memcpy(target + static_cast<std::size_t>(y) * stride,
                            bytes.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
            }
            return;
        }
        if (full_rows(roi, viewport)) {
            // Whole rows lie one after another: decode straight into place.
            codec->decode(bytes, shape, {target, shape.size_bytes()});
            return;
        }
        const std::vector<std::uint8_t> decoded = codec->decode(bytes, shape);
        for (int y = 0; y < roi.h; ++y) {
            std::memcpy(target + static_cast<std::size_t>(y) * stride,
                        decoded.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
        }
    } catch (const CodecError& e) {
        fail(std::string(plane) + " plane: " + e.what());
    }
}

bool lendable(const v1::PlaneTransfer& transfer, PlaneFormat format, const zmq::message_t& payload,
              const PixelViewport& roi, const PixelViewport& viewport, std::size_t alignment) {
    if (transfer.has_shared() || roi != PixelViewport{0, 0, viewport.w, viewport.h}) return false;
    const PlaneShape shape{format, static_cast<std::uint32_t>(roi.w),
                           static_cast<std::uint32_t>(roi.h)};
    if (transfer.raw_size() != shape.size_bytes() || transfer.encoded_size() != payload.size() ||
        payload.size() != shape.size_bytes()) {
        return false;
    }
    try {
        if (composite::parse_codec_spec(transfer.codec()).kind != composite::CodecKind::raw) {
            return false;
        }
    } catch (const CodecError&) {
        return false;
    }
    return reinterpret_cast<std::uintptr_t>(payload.data()) % alignment == 0;
}

}  // namespace tessera::transport::detail
