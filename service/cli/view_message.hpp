// The messages of a session's WebSocket as the viewer speaks them. In, a
// frame: a 4-byte big-endian length n, n bytes of JSON {"frame", "width",
// "height", "format": "jpeg"|"png", "still"}, then the image file. Out:
// {"ack": N} once frame N is on screen, and {"quality": {...}}.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tessera::cli {

enum class ImageFormat { jpeg, png };

std::string_view format_name(ImageFormat format);

struct FrameHeader {
    std::uint64_t frame = 0;
    int width = 0;
    int height = 0;
    ImageFormat format = ImageFormat::jpeg;
    bool still = false;
};

struct FrameMessage {
    FrameHeader header;
    std::string_view image;  // into the message's bytes
};

// Throws std::invalid_argument saying which part of the message is wrong
// and what was expected.
FrameMessage parse_frame_message(std::string_view bytes);

std::string ack_message(std::uint64_t frame);

// Formats as the server spells them ("jpeg:60/2", "png"); an unset one is
// left as the server has it. Nothing set: no message.
std::string quality_message(const std::optional<std::string>& interactive,
                            const std::optional<std::string>& still);

}  // namespace tessera::cli
