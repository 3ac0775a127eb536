// A long-lived answer: frames pushed to one client until either side ends
// it (a WebSocket, or a multipart/x-mixed-replace MJPEG response). The HTTP
// server owns the connection and is the sink; the API side decides what to
// send and is the source.
#pragma once

#include <memory>
#include <string>

namespace tessera::server {

class StreamSink {
public:
    virtual ~StreamSink() = default;
    // The next message to send. A frame still waiting to be sent is
    // replaced, never queued behind: a slow client gets the newest frame,
    // and the others are not held up by it. A text message (WebSockets:
    // an error for the client) is queued, not replaced.
    virtual void offer(std::shared_ptr<const std::string> message, bool text = false) = 0;
    // Ends the stream, saying why (a WebSocket close reason).
    virtual void end(const std::string& reason) = 0;
};

class StreamSource {
public:
    virtual ~StreamSource() = default;
    // The connection is ready: from now on send through `sink`.
    virtual void start(std::shared_ptr<StreamSink> sink) = 0;
    // A text message from the client (WebSockets only); called on a
    // handler thread, so it may wait on the control loop.
    virtual void receive(const std::string& text) = 0;
    // The client went away or the server stops: let go of the sink.
    virtual void stop() = 0;
};

struct StreamAnswer {
    bool websocket = false;
    // Multipart: the response's content type with its boundary.
    std::string content_type;
    std::shared_ptr<StreamSource> source;
};

}  // namespace tessera::server
