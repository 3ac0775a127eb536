#include "tessera/transport/frame_transfer.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cstring>
#include <memory>
#include <span>
#include <string>

#include "frame_planes.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/core/color_format_proto.hpp"

namespace tessera::transport {

using composite::CodecError;
using composite::ColorFormat;
using composite::Image;
using composite::PixelViewport;
using composite::PlaneFormat;
using composite::PlaneShape;
using composite::SparseImage;

// Run lengths travel as the host lays them out.
static_assert(std::endian::native == std::endian::little,
              "frame transfer writes run lengths little-endian");

namespace {

using detail::decode_plane;
using detail::describe;
using detail::encode_plane;
using detail::fail;
using detail::lendable;

void set_rect(v1::PixelRect& out, const PixelViewport& v) {
    out.set_x(v.x);
    out.set_y(v.y);
    out.set_w(v.w);
    out.set_h(v.h);
}

PixelViewport rect_of(const v1::PixelRect& r) { return {r.x(), r.y(), r.w(), r.h()}; }

void check_label(const v1::FramePart& header, const FrameExpectations& expected) {
    if (expected.session_id && header.session_id() != *expected.session_id) {
        fail("session '" + header.session_id() + "', expected '" + *expected.session_id + "'");
    }
    if (expected.frame_number && header.frame_number() != *expected.frame_number) {
        fail("frame " + std::to_string(header.frame_number()) + ", expected " +
             std::to_string(*expected.frame_number));
    }
    if (expected.output_frame && header.output_frame() != *expected.output_frame) {
        fail("output frame '" + header.output_frame() + "', expected '" + *expected.output_frame +
             "'");
    }
}

std::string describe_planes(bool color, bool depth) {
    if (color && depth) return "color depth";
    if (color) return "color";
    return depth ? "depth" : "none";
}

bool inside(const PixelViewport& v, const PixelViewport& outer) {
    const auto right = static_cast<long long>(v.x) + v.w;
    const auto top = static_cast<long long>(v.y) + v.h;
    return v.x >= outer.x && v.y >= outer.y && right <= static_cast<long long>(outer.x) + outer.w &&
           top <= static_cast<long long>(outer.y) + outer.h;
}

// The active pixels of `image` alone, when they are few enough to pay and
// the codecs keep pixels apart; false, and nothing added, otherwise.
bool encode_active(const Image& image, const composite::CodecSpec& color,
                   const composite::CodecSpec& depth, FrameMessage& message) {
    if (image.has_color() && color.kind == composite::CodecKind::jpeg) return false;
    auto found = composite::to_sparse(image, active_worth);
    if (!found || found->active_pixels() > static_cast<std::size_t>(INT_MAX)) return false;
    v1::FramePart& header = message.header;
    const auto count = static_cast<int>(found->active_pixels());
    if (count == 0) {
        // A region of interest kept as a bound, with nothing in it.
        set_rect(*header.mutable_roi(), PixelViewport{});
        return true;
    }
    const auto owner = std::make_shared<const SparseImage>(std::move(*found));
    const std::shared_ptr<const void> keep = owner;
    std::vector<std::uint8_t> runs(owner->runs.size() * sizeof(std::uint32_t));
    std::memcpy(runs.data(), owner->runs.data(), runs.size());
    v1::PlaneTransfer& runs_plane = *header.mutable_runs_plane();
    runs_plane.set_codec("raw");
    runs_plane.set_raw_size(runs.size());
    runs_plane.set_encoded_size(runs.size());
    message.payloads.push_back(make_payload(std::move(runs)));
    // One pixel high: every pixel of the plane is a whole row of it.
    const PixelViewport line{0, 0, count, 1};
    if (owner->has_color()) {
        encode_plane(color, composite::plane_format(owner->color_format), owner->color.data(), line,
                     line, &keep, *header.mutable_color_plane(), message.payloads);
    }
    if (owner->depth) {
        encode_plane(depth, PlaneFormat::depth32f,
                     reinterpret_cast<const std::uint8_t*>(owner->depth_values.data()), line, line,
                     &keep, *header.mutable_depth_plane(), message.payloads);
    }
    return true;
}

FrameMessage encode(const Image& image, const std::shared_ptr<const Image>* owner,
                    const composite::CodecSpec& color, const composite::CodecSpec& depth,
                    const FrameLabel& label, Layout layout) {
    composite::validate(image, "encode_frame");
    FrameMessage message;
    v1::FramePart& header = message.header;
    header.set_session_id(label.session_id);
    header.set_frame_number(label.frame_number);
    header.set_output_frame(label.output_frame);
    header.set_channel(label.channel);
    header.set_eye(label.eye);
    set_rect(*header.mutable_viewport(), image.viewport);
    header.set_color_format(core::to_proto(image.color_format));
    header.set_premultiplied(image.premultiplied);
    // Planes written into memory lent for sending (a shared-memory
    // segment) go from there, uncopied, only as whole rows: raw, they are
    // sent as the rows the region of interest spans, every column. The
    // pixels beside the box hold the clear value, so the wider region is
    // one still.
    PixelViewport roi = image.roi;
    const auto raw = [](const composite::CodecSpec& spec) {
        return spec.kind == composite::CodecKind::raw;
    };
    if (owner && layout == Layout::roi && !roi.empty() && raw(color) &&
        (!image.has_color() || image.color.lent()) &&
        (!image.has_depth() || (raw(depth) && image.depth.lent()))) {
        roi = {0, roi.y, image.viewport.w, roi.h};
    }
    set_rect(*header.mutable_roi(), roi);
    header.set_depth(image.has_depth());
    v1::ClearValue& clear = *header.mutable_clear();
    clear.set_red(image.clear.color[0]);
    clear.set_green(image.clear.color[1]);
    clear.set_blue(image.clear.color[2]);
    clear.set_alpha(image.clear.color[3]);
    clear.set_depth(image.clear.depth);
    if (roi.empty()) return message;
    if (layout == Layout::active && encode_active(image, color, depth, message)) return message;
    const std::shared_ptr<const void> keep = owner ? *owner : nullptr;
    const std::shared_ptr<const void>* kept = owner ? &keep : nullptr;
    if (image.has_color()) {
        encode_plane(color, composite::plane_format(image.color_format), image.color.data(), roi,
                     image.viewport, kept, *header.mutable_color_plane(), message.payloads);
    }
    if (image.has_depth()) {
        encode_plane(depth, PlaneFormat::depth32f,
                     reinterpret_cast<const std::uint8_t*>(image.depth.data()), roi, image.viewport,
                     kept, *header.mutable_depth_plane(), message.payloads);
    }
    return message;
}

// The fields of a frame's header, checked against what is expected.
struct Checked {
    PixelViewport viewport;
    ColorFormat format = ColorFormat::none;
    bool depth = false;
    PixelViewport roi;
    composite::ClearValue clear;
    bool color_plane = false;
    bool depth_plane = false;
};

Checked check_header(const FrameMessage& message, const FrameExpectations& expected) {
    const v1::FramePart& header = message.header;
    check_label(header, expected);
    Checked checked;
    const PixelViewport viewport = rect_of(header.viewport());
    if (viewport.w < 0 || viewport.h < 0 || !inside(viewport, expected.destination)) {
        fail("viewport " + describe(viewport) + ", expected one inside the destination " +
             describe(expected.destination));
    }
    const auto format = core::color_format_of(header.color_format());
    if (!format) {
        fail("color format " + std::to_string(header.color_format()) +
             ", expected none, rgba8, rgba16f or rgba32f");
    }
    if (std::find(expected.color_formats.begin(), expected.color_formats.end(), *format) ==
        expected.color_formats.end()) {
        std::string accepted;
        for (const ColorFormat f : expected.color_formats) {
            accepted += (accepted.empty() ? "" : " or ") + std::string(composite::to_string(f));
        }
        fail("color format " + std::string(composite::to_string(*format)) + ", expected " +
             (accepted.empty() ? std::string("no frame") : accepted));
    }
    const bool depth = expected.depth && !viewport.empty();
    if (header.depth() != depth) {
        fail(std::string(header.depth() ? "depth" : "no depth") + " in a frame of " +
             describe(viewport) + ", expected " + (depth ? "depth" : "none"));
    }
    const PixelViewport roi = rect_of(header.roi());
    if (roi.w < 0 || roi.h < 0 ||
        (!roi.empty() && !inside(roi, PixelViewport{0, 0, viewport.w, viewport.h}))) {
        fail("region of interest " + describe(roi) + " leaves the frame of size " +
             std::to_string(viewport.w) + "x" + std::to_string(viewport.h));
    }
    const bool color_plane = *format != ColorFormat::none && !roi.empty();
    const bool depth_plane = depth && !roi.empty();
    if (header.has_color_plane() != color_plane || header.has_depth_plane() != depth_plane) {
        fail("planes " + describe_planes(header.has_color_plane(), header.has_depth_plane()) +
             ", expected " + describe_planes(color_plane, depth_plane) +
             " for region of interest " + describe(roi));
    }
    if (header.has_runs_plane() && roi.empty()) {
        fail("runs of active pixels for an empty region of interest");
    }
    const std::size_t planes =
        (header.has_runs_plane() ? 1 : 0) + (color_plane ? 1 : 0) + (depth_plane ? 1 : 0);
    if (message.payloads.size() != planes) {
        fail(std::to_string(message.payloads.size()) + " payloads, expected " +
             std::to_string(planes) + ", one per plane");
    }
    const v1::ClearValue& c = header.clear();
    checked.viewport = viewport;
    checked.format = *format;
    checked.depth = depth;
    checked.roi = roi;
    checked.clear = {{c.red(), c.green(), c.blue(), c.alpha()}, c.depth()};
    checked.color_plane = color_plane;
    checked.depth_plane = depth_plane;
    return checked;
}

// The runs plane: raw pairs of run lengths that cover the region of
// interest exactly.
std::vector<std::uint32_t> decode_runs(const v1::PlaneTransfer& transfer,
                                       const zmq::message_t& payload, const PixelViewport& roi) {
    if (transfer.has_shared()) {
        fail("runs plane names shared memory " + transfer.shared().path() +
             ", expected its bytes in the payload");
    }
    if (transfer.codec() != "raw")
        fail("runs plane of codec " + transfer.codec() + ", expected raw");
    const std::size_t size = payload.size();
    if (transfer.raw_size() != size || transfer.encoded_size() != size) {
        fail("runs plane of " + std::to_string(transfer.raw_size()) + " raw and " +
             std::to_string(transfer.encoded_size()) + " encoded bytes, its payload holds " +
             std::to_string(size));
    }
    constexpr std::size_t pair = 2 * sizeof(std::uint32_t);
    // A pair covers a pixel at least, but where a run is split past what a
    // run length holds.
    const auto area = static_cast<std::uint64_t>(roi.area());
    if (size % pair != 0 || size / pair > area + area / UINT32_MAX + 1) {
        fail("runs plane of " + std::to_string(size) +
             " bytes, expected pairs of uint32, at most " + std::to_string(area + 1) +
             " for region of interest " + describe(roi));
    }
    std::vector<std::uint32_t> runs(size / sizeof(std::uint32_t));
    std::memcpy(runs.data(), payload.data(), size);
    std::uint64_t covered = 0;
    for (const std::uint32_t run : runs) covered += run;
    if (covered != area) {
        fail("runs cover " + std::to_string(covered) + " pixels, expected the " +
             std::to_string(area) + " of region of interest " + describe(roi));
    }
    return runs;
}

SparseImage decode_active(const FrameMessage& message, const FrameExpectations& expected,
                          const std::shared_ptr<const FrameMessage>* keep) {
    const v1::FramePart& header = message.header;
    const Checked checked = check_header(message, expected);
    if (!header.has_runs_plane()) fail("every pixel of the region of interest, expected runs");
    SparseImage sparse;
    sparse.viewport = checked.viewport;
    sparse.color_format = checked.format;
    sparse.premultiplied = header.premultiplied();
    sparse.depth = checked.depth;
    sparse.clear = checked.clear;
    sparse.roi = checked.roi;
    sparse.runs = decode_runs(header.runs_plane(), message.payloads[0], checked.roi);
    const std::size_t active = sparse.active_pixels();
    if (active == 0 || active > static_cast<std::size_t>(INT_MAX)) {
        fail("runs of " + std::to_string(active) + " active pixels, expected 1 to " +
             std::to_string(INT_MAX));
    }
    const PixelViewport line{0, 0, static_cast<int>(active), 1};
    const std::shared_ptr<const void> held = keep ? *keep : nullptr;
    std::size_t next = 1;
    if (checked.color_plane) {
        const PlaneFormat format = composite::plane_format(checked.format);
        const zmq::message_t& payload = message.payloads[next++];
        if (keep && lendable(header.color_plane(), format, payload, line, line, 1)) {
            sparse.color = composite::ImageBuffer<std::uint8_t>::borrow(
                static_cast<const std::uint8_t*>(payload.data()), payload.size(), held);
        } else {
            sparse.color.resize(active * composite::bytes_per_pixel(checked.format));
            decode_plane("color", header.color_plane(), format, payload, sparse.color.data(), line,
                         line);
        }
    }
    if (checked.depth_plane) {
        const zmq::message_t& payload = message.payloads[next];
        if (keep && lendable(header.depth_plane(), PlaneFormat::depth32f, payload, line, line,
                             alignof(float))) {
            sparse.depth_values = composite::ImageBuffer<float>::borrow(
                static_cast<const float*>(payload.data()), active, held);
        } else {
            sparse.depth_values.resize(active);
            decode_plane("depth", header.depth_plane(), PlaneFormat::depth32f, payload,
                         reinterpret_cast<std::uint8_t*>(sparse.depth_values.data()), line, line);
        }
    }
    return sparse;
}

void decode(const FrameMessage& message, const FrameExpectations& expected, Image& image,
            const std::shared_ptr<const FrameMessage>* keep) {
    const v1::FramePart& header = message.header;
    if (header.has_runs_plane()) {
        // Expanded into buffers of the image's own, so the active pixels
        // are read where they lie for as long as this call runs.
        const std::shared_ptr<const FrameMessage> here(std::shared_ptr<const FrameMessage>{},
                                                       &message);
        composite::to_dense(decode_active(message, expected, &here), image);
        return;
    }
    const Checked checked = check_header(message, expected);
    const PixelViewport& viewport = checked.viewport;
    const PixelViewport& roi = checked.roi;
    const ColorFormat format = checked.format;
    const bool color_plane = checked.color_plane;
    const bool depth_plane = checked.depth_plane;
    const auto pixels = static_cast<std::size_t>(viewport.area());
    image.viewport = viewport;
    image.color_format = format;
    image.premultiplied = header.premultiplied();
    image.roi = roi;
    image.clear = checked.clear;
    const zmq::message_t* color_payload = color_plane ? &message.payloads[0] : nullptr;
    const zmq::message_t* depth_payload =
        depth_plane ? &message.payloads[color_plane ? 1 : 0] : nullptr;
    const bool lend_color = keep && color_plane &&
                            lendable(header.color_plane(), composite::plane_format(format),
                                     *color_payload, roi, viewport, 1);
    const bool lend_depth = keep && depth_plane &&
                            lendable(header.depth_plane(), PlaneFormat::depth32f, *depth_payload,
                                     roi, viewport, alignof(float));
    // A buffer lent by the last frame goes, not copied to be resized.
    composite::drop_borrowed(image);
    const std::shared_ptr<const void> held = keep ? *keep : nullptr;
    if (lend_color) {
        image.color = composite::ImageBuffer<std::uint8_t>::borrow(
            static_cast<const std::uint8_t*>(color_payload->data()), color_payload->size(), held);
    } else {
        image.color.resize(pixels * composite::bytes_per_pixel(format));
    }
    if (lend_depth) {
        image.depth = composite::ImageBuffer<float>::borrow(
            static_cast<const float*>(depth_payload->data()), pixels, held);
    } else if (checked.depth) {
        image.depth.resize(pixels);
    } else {
        image.depth.clear();
    }
    // A lent plane covers every pixel: there is nothing outside it to clear.
    composite::clear_outside_roi(image);
    if (color_plane && !lend_color) {
        decode_plane("color", header.color_plane(), composite::plane_format(format), *color_payload,
                     image.color.data(), roi, viewport);
    }
    if (depth_plane && !lend_depth) {
        decode_plane("depth", header.depth_plane(), PlaneFormat::depth32f, *depth_payload,
                     reinterpret_cast<std::uint8_t*>(image.depth.data()), roi, viewport);
    }
}

}  // namespace

FrameMessage encode_frame(const Image& image, const composite::CodecSpec& color,
                          const composite::CodecSpec& depth, const FrameLabel& label,
                          Layout layout) {
    return encode(image, nullptr, color, depth, label, layout);
}

FrameMessage encode_frame(std::shared_ptr<const Image> image, const composite::CodecSpec& color,
                          const composite::CodecSpec& depth, const FrameLabel& label,
                          Layout layout) {
    if (!image) throw std::invalid_argument("encode_frame: no image");
    return encode(*image, &image, color, depth, label, layout);
}

bool carries_active_pixels(const FrameMessage& message) { return message.header.has_runs_plane(); }

void decode_frame(const FrameMessage& message, const FrameExpectations& expected, Image& image) {
    decode(message, expected, image, nullptr);
}

void decode_frame(std::shared_ptr<const FrameMessage> message, const FrameExpectations& expected,
                  Image& image) {
    if (!message) throw std::invalid_argument("decode_frame: no message");
    decode(*message, expected, image, &message);
}

Image decode_frame(const FrameMessage& message, const FrameExpectations& expected) {
    Image image;
    decode_frame(message, expected, image);
    return image;
}

SparseImage decode_sparse_frame(std::shared_ptr<const FrameMessage> message,
                                const FrameExpectations& expected) {
    if (!message) throw std::invalid_argument("decode_sparse_frame: no message");
    return decode_active(*message, expected, &message);
}

}  // namespace tessera::transport
