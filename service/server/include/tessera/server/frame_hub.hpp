// Frames for the viewers of the HTTP side: one feed per session and file
// format, however many viewers watch, waiting on the frame broker on a
// thread of its own, and each new frame handed to every viewer of that
// feed. The broker encodes a frame once per format; the feed takes it
// once; viewers share the bytes, and what each stream sends of them.
//
// Pacing: a viewer handed a frame may have no room for another (a
// WebSocket viewer holds one waiting until its client acknowledges the one
// before). A feed asks for a newer frame only while one of its viewers is
// ready for one, and tells the broker how many watch and which frame they
// took, from which the control loop paces a continuous session to its
// fastest viewer (Session::watched).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "tessera/server/frame_broker.hpp"
#include "tessera/server/frame_format.hpp"

namespace tessera::server {

struct HubFrame {
    std::uint64_t frame = 0;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    FrameFormat format;
    File file;                 // the broker's, shared
    bool interactive = false;  // drawn at the session's interactive quality

    // What a stream sends of this frame as `kind` (a WebSocket message, an
    // MJPEG part): made by the first viewer that sends it, by `make`, and
    // shared by every other, so that a frame costs one copy however many
    // watch.
    std::shared_ptr<const std::string> wire(const std::string& kind,
                                            const std::function<std::string()>& make) const;

private:
    mutable std::mutex mutex_;
    mutable std::map<std::string, std::shared_ptr<const std::string>> wire_;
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

    // `broker`: the control server's, which outlives this.
    explicit FrameHub(FrameBroker& broker);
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
