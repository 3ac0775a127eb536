// Frames for the viewers of the HTTP side: one long poll of the control
// loop per session and file format, however many viewers watch, and each
// new frame handed to every viewer of that feed. The control loop encodes a
// frame once per format; the hub fetches it once; viewers share the bytes.
//
// Pacing: a viewer handed a frame may have no room for another (a
// WebSocket viewer holds one waiting until its client acknowledges the one
// before). A feed asks for a newer frame only while one of its viewers is
// ready for one, and its requests tell the control loop how many watch and
// which frame they took, from which it paces a continuous session to its
// fastest viewer (Session::watched).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "tessera/server/http_control.hpp"

namespace tessera::server {

// A frame as a file: "png", "jpeg:Q", and either with "/2" for half size.
struct FrameFormat {
    bool jpeg = false;
    int quality = 90;
    bool half = false;

    // Throws std::invalid_argument naming `text` when it is none of these.
    static FrameFormat parse(const std::string& text);
    std::string text() const;
    std::string content_type() const { return jpeg ? "image/jpeg" : "image/png"; }
};

struct HubFrame {
    std::uint64_t frame = 0;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    FrameFormat format;
    std::shared_ptr<const std::string> bytes;
};

class FrameHub {
public:
    // Returns whether the subscriber is ready for a newer frame at once
    // (it did not take this one, or took it whole); false: it is busy
    // until it calls Subscription::ready.
    using OnFrame = std::function<bool(const std::shared_ptr<const HubFrame>&)>;
    using OnEnd = std::function<void(const std::string& reason)>;

    // A subscriber's hold on a feed; letting go of it unsubscribes.
    class Subscription {
    public:
        virtual ~Subscription() = default;
        // Done with the frames handed over, after `took` with the last of
        // them (zero: unknown): the feed may fetch a newer one, no sooner
        // after the last fetch than its fastest subscriber takes.
        virtual void ready(std::chrono::steady_clock::duration took) = 0;
    };

    explicit FrameHub(const ControlChannel& control);
    // Ends every feed and waits for their threads.
    ~FrameHub();
    FrameHub(const FrameHub&) = delete;
    FrameHub& operator=(const FrameHub&) = delete;

    // Subscribes to the frames of `session` in `format` for as long as the
    // subscription lives: `on_frame` gets the latest frame at once when the
    // feed has one, then each newer one the feed fetches; `on_end` once,
    // when the session ended or the server stops. Both are called on the
    // feed's thread (or, the first frame, on the caller's) and must not
    // block. A new subscriber is ready. Nothing when the hub stops (after
    // `on_end`).
    std::shared_ptr<Subscription> subscribe(const std::string& session, const FrameFormat& format,
                                            OnFrame on_frame, OnEnd on_end);

    // Calls `tick` about every `period` on the hub's timer thread for as
    // long as the handle lives: the viewers' rest timers.
    std::shared_ptr<void> every(std::chrono::milliseconds period, std::function<void()> tick);

    // The feeds running now (for /metrics and tests).
    std::size_t feeds() const;

private:
    struct Impl;
    std::shared_ptr<Impl> impl_;
};

}  // namespace tessera::server
