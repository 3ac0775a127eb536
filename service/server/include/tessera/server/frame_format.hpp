// What file a frame is asked for as: PNG, or JPEG of a quality; either at
// full size or halved (an interactive frame). One type for the HTTP side's
// frame requests, the viewers' feeds and the encoder's jobs.
#pragma once

#include <string>

namespace tessera::server {

struct FrameFormat {
    bool jpeg = false;
    int quality = 90;  // JPEG only
    bool half = false;

    // "png", "jpeg:Q", either with "/2" for half size. Throws
    // std::invalid_argument naming `text` when it is none of these.
    static FrameFormat parse(const std::string& text);
    // The form parse() reads; also the key of a frame's file in this format.
    std::string text() const;
    std::string content_type() const { return jpeg ? "image/jpeg" : "image/png"; }
    bool operator==(const FrameFormat&) const = default;
};

}  // namespace tessera::server
