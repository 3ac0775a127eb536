// `tessera view`: a desktop window on a session's frames.
//   tessera view SESSION_URL [--api-key K] [--frames N] [--screenshot FILE.png]
//                [--still FORMAT] [--interactive FORMAT]
// SESSION_URL is http://HOST:PORT/v1/sessions/ID. The window shows the
// session's WebSocket stream, aspect kept, scaled to the window; a left
// drag orbits the camera and the wheel zooms. Escape or closing the window
// ends it (exit 0); the session's end ends it with the reason (exit 1).
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

namespace tessera::cli {

struct ViewOptions {
    std::string url;
    std::string api_key;
    std::optional<unsigned> frames;          // set: end once this many frames were shown
    std::string screenshot;                  // set: the window's last frame as this PNG at the end
    std::optional<std::string> still;        // the still frames' format, e.g. "png"
    std::optional<std::string> interactive;  // the moving frames', e.g. "jpeg:60/2"
    int timeout_ms = 10000;                  // connecting and upgrading
};

// Errors (a bad URL, 401, 404, no display) go to `err` as one line each,
// with exit code 1.
int run_view(const ViewOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tessera::cli
