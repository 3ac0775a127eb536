// Output frames between peers: an Image as a FramePart header and one
// encoded payload per buffer, cropped to the region of interest so empty
// space is not sent. The receiver trusts nothing the sender states: every
// field is checked against what it expects before a pixel is decoded.
//
// A raw plane's payload is its pixels alone, without the codec header: the
// plane's PlaneTransfer already names the codec and the size, so the sender
// can send the image's own memory and the receiver read the bytes in place.
//
// Where most of the region of interest is background, only its active
// pixels travel, with their runs (composite/sparse_image.hpp): the receiver
// composites them as they came, or expands them into an image.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tessera/composite/codec.hpp"
#include "tessera/composite/image.hpp"
#include "tessera/composite/sparse_image.hpp"
#include "tessera/transport/message.hpp"
#include "tessera/v1/frame_transfer.pb.h"

namespace tessera::transport {

using FrameMessage = Message<v1::FramePart>;

// The payload parts a frame has at most: runs, color and depth.
inline constexpr std::size_t max_frame_payloads = 3;

// Which output frame of which session and frame an image is.
struct FrameLabel {
    std::string session_id;
    std::uint64_t frame_number = 0;
    std::string output_frame;
    std::string channel;
    std::string eye;  // the eye pass, as frame_plan_json names eyes
};

// How the pixels of the region of interest travel.
enum class Layout : std::uint8_t {
    // All of them, row by row.
    roi,
    // Only the active ones and their runs, where active_worth says so and
    // the color codec keeps pixels apart (JPEG, which codes blocks of an
    // image, does not); else all, as roi.
    active,
};

// When Layout::active sends the active pixels alone. Past 90 % of the
// region of interest's bytes (a disc in its bounding box takes 79 %, a
// frame drawn full 100 %) it saves too little to pay for the sender's scan;
// with active runs shorter than 64 pixels on average (pixels scattered
// over the region) the scan, the packing and the kernel's steps run by run
// cost more than the rows, which go from the image's own memory.
inline constexpr composite::SparseWorth active_worth{0.9, 64};

// Encodes the region of interest of `image`'s color buffer with `color`
// and of its depth buffer with `depth`. Throws std::invalid_argument for
// an invalid image and composite::CodecError for a codec that does not
// take the buffer (JPEG of float color, a depth codec of color).
FrameMessage encode_frame(const composite::Image& image, const composite::CodecSpec& color,
                          const composite::CodecSpec& depth, const FrameLabel& label = {},
                          Layout layout = Layout::roi);

// The same message, but a raw plane whose region of interest is whole rows
// is not copied: its payload is `image`'s own buffer, and the message keeps
// `image` alive until ZeroMQ has sent the last copy of that payload.
FrameMessage encode_frame(std::shared_ptr<const composite::Image> image,
                          const composite::CodecSpec& color, const composite::CodecSpec& depth,
                          const FrameLabel& label = {}, Layout layout = Layout::roi);

// Whether `message` carries only its active pixels (Layout::active).
bool carries_active_pixels(const FrameMessage& message);

struct FrameExpectations {
    // The frame's viewport lies inside it.
    composite::PixelViewport destination;
    // The color formats accepted (ColorFormat::none for an image without
    // color).
    std::vector<composite::ColorFormat> color_formats;
    // Whether the image carries depth; an image of no pixels carries none.
    bool depth = false;
    // Checked when set.
    std::optional<std::string> session_id;
    std::optional<std::uint64_t> frame_number;
    std::optional<std::string> output_frame;
};

// The image `message` carries, pixels outside its region of interest set
// to its clear value, and inactive pixels too where only the active ones
// came. Throws TransportError naming the field, what came
// and what was expected, for anything but a frame that meets `expected`
// with well-formed encodings of exactly its region of interest.
composite::Image decode_frame(const FrameMessage& message, const FrameExpectations& expected);

// The same image written into `image`, whose buffers are kept when they
// have the right size already: an image reused from frame to frame is
// neither allocated nor cleared again, and only the pixels outside the
// region of interest are set to the clear value. Checks as above before a
// pixel is written; after a TransportError from a bad plane, `image` holds
// the right shape but unspecified pixels.
void decode_frame(const FrameMessage& message, const FrameExpectations& expected,
                  composite::Image& image);

// The same, but a raw plane that holds every pixel of the frame is not
// copied out: the image's buffer borrows it where it lies in the payload
// (socket memory, or a shared-memory segment that stays held), and the image
// and its copies keep `message` alive. For frames composited once and
// dropped, as a frame's inputs are; a plane of part of the frame is copied
// as above, into buffers of the image's own.
void decode_frame(std::shared_ptr<const FrameMessage> message, const FrameExpectations& expected,
                  composite::Image& image);

// The active pixels of a message that carries them alone, as they came: a
// raw plane is lent as it lies, as above. Checks as above, and that the
// runs cover the region of interest and the planes hold exactly its active
// pixels; TransportError otherwise, and for a message of every pixel.
composite::SparseImage decode_sparse_frame(std::shared_ptr<const FrameMessage> message,
                                           const FrameExpectations& expected);

}  // namespace tessera::transport
