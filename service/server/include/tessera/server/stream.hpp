// A long-lived answer: frames pushed to one client until either side ends
// it (a WebSocket, or a multipart/x-mixed-replace MJPEG response), or a
// response body written as it goes (the Connect protocol's server streams).
// The HTTP server owns the connection and is the sink; the API side decides
// what to send and is the source.
#pragma once

#include <functional>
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

// The client's end of a server stream, as its transport gives it.
struct StreamCall {
    // Writes one message in binary protobuf, blocking while the transport's
    // flow control holds it back (the stream's backpressure); false: the
    // client is gone.
    std::function<bool(const std::string& message)> send;
    // Whether the client is gone (cancelled, disconnected, past its
    // deadline), asked between messages.
    std::function<bool()> gone;
};

struct StreamAnswer {
    bool websocket = false;
    // Multipart: the response's content type with its boundary; a body:
    // its content type.
    std::string content_type;
    std::shared_ptr<StreamSource> source;
    // Else the response's body, written by this function through its call
    // on a handler thread, for as long as it runs (each send returns once
    // written); the response ends, closed, when it returns.
    std::function<void(const StreamCall&)> body;
};

}  // namespace tessera::server
