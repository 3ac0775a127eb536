// The network side of `tessera view`: a session's WebSocket on a thread of
// its own, which reads frames, decodes them there and hands the newest one
// over to the window's thread; the window's thread hands messages (camera,
// acks, quality) back. Nothing else passes between the two threads.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "view_image.hpp"
#include "view_message.hpp"
#include "view_url.hpp"

namespace tessera::cli {

struct ViewFrame {
    FrameHeader header;
    RgbaImage image;
};

// How a stream ended: the server closed it, saying why (the session's
// end), or the connection broke.
struct StreamEnd {
    bool closed = false;
    std::string reason;
};

class ViewStream {
public:
    // Connects and upgrades to the session's WebSocket within `timeout`.
    // Throws std::runtime_error saying what failed: no server, or the
    // server's answer (401: the key refused; 404: no such session).
    ViewStream(const SessionUrl& url, const std::string& api_key,
               std::chrono::milliseconds timeout);
    // Closes the WebSocket (within a few seconds) and joins the thread.
    ~ViewStream();
    ViewStream(const ViewStream&) = delete;
    ViewStream& operator=(const ViewStream&) = delete;

    // Starts reading; `wake` is called on the network thread whenever a
    // frame or the end came, so that the window's thread looks.
    void start(std::function<void()> wake);
    // Queues a text message; dropped once the stream ended.
    void send(std::string text);
    // The newest frame not taken yet (older ones are dropped for it).
    std::optional<ViewFrame> take_frame();
    // Nothing while the stream goes on.
    std::optional<StreamEnd> end() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::cli
