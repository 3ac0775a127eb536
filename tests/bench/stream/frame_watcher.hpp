// One client of Sessions.WatchFrames over gRPC on a thread of its own: it
// reads a session's frames as fast as they come, parses each as a program
// would, and counts them, as a WebSocket viewer of ViewerCrowd does.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace grpc {
class ClientContext;
}

namespace tessera::bench {

class FrameWatcher {
public:
    // Watches `session` in `format` (png or jpeg) at `quality` at the
    // gRPC `address` (HOST:PORT) with `token` as bearer.
    FrameWatcher(const std::string& address, const std::string& token, std::string session,
                 std::string format, unsigned quality);
    // Cancels the call and waits for the thread.
    ~FrameWatcher();
    FrameWatcher(const FrameWatcher&) = delete;
    FrameWatcher& operator=(const FrameWatcher&) = delete;

    std::uint64_t frames() const { return frames_; }
    // Bytes of the frames' images so far.
    std::uint64_t bytes() const { return bytes_; }
    // Why the stream ended before it was cancelled; empty: it did not.
    std::string error() const;
    // Waits until a frame came; throws std::runtime_error saying why after
    // `timeout`.
    void wait_for_frames(std::chrono::milliseconds timeout) const;

private:
    void watch(const std::string& address, const std::string& token);

    const std::string session_, format_;
    const unsigned quality_;
    std::atomic<std::uint64_t> frames_{0}, bytes_{0};
    std::atomic<bool> stopping_{false};
    mutable std::mutex mutex_;
    std::unique_ptr<grpc::ClientContext> context_;  // under mutex_
    std::string error_;                             // under mutex_
    std::thread thread_;
};

}  // namespace tessera::bench
