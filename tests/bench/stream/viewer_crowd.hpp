// WebSocket viewers of one session, each on a thread of its own: it reads
// the frames, acknowledges each once it "drew" it (after a set time; none:
// the fastest a viewer can take frames) and counts them.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace tessera::bench {

class ViewerCrowd {
public:
    // Connects `viewers` viewers to `target` (a /v1/sessions/{id}/ws path
    // with its access_token) on the loopback port.
    ViewerCrowd(unsigned short port, std::string target, int viewers,
                std::chrono::milliseconds drawing);
    // Stops every viewer and waits for its thread: at the next frame, or
    // at the read timeout when none comes.
    ~ViewerCrowd();
    ViewerCrowd(const ViewerCrowd&) = delete;
    ViewerCrowd& operator=(const ViewerCrowd&) = delete;

    // Frames each viewer got so far.
    std::vector<std::uint64_t> frames() const;
    // Bytes of frame messages all viewers got so far.
    std::uint64_t bytes() const;
    // "viewer N: why" for each viewer that failed.
    std::vector<std::string> errors() const;
    // Waits until every viewer got a frame; throws std::runtime_error
    // naming the viewers without one (and why) after `timeout`.
    void wait_for_frames(std::chrono::milliseconds timeout) const;

private:
    struct Viewer {
        std::atomic<std::uint64_t> frames{0};
        std::atomic<std::uint64_t> bytes{0};
        std::atomic<bool> failed{false};
        std::string error;  // set before failed
        std::thread thread;
    };

    void watch(Viewer& viewer);

    const unsigned short port_;
    const std::string target_;
    const std::chrono::milliseconds drawing_;
    std::atomic<bool> stopping_{false};
    std::vector<std::unique_ptr<Viewer>> viewers_;
};

}  // namespace tessera::bench
