// Final images made files (PNG, JPEG, halved or not) on a bounded pool of
// threads of their own, so that nobody who hands an image over spends its
// encoding time.
//
// Owner: the encoder's threads touch only the jobs; a job's `done` runs on
// the thread that encoded it. The images are immutable and shared, so
// handing one over is a pointer copy.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tessera/server/frame_format.hpp"
#include "tessera/transport/frame_transfer.hpp"

namespace tessera::server {

using File = std::shared_ptr<const std::vector<std::uint8_t>>;

class FrameEncoder {
public:
    // The file, or (file empty) why the image made none.
    using Done = std::function<void(File file, const std::string& error)>;

    // `threads` encode at once; at most `max_jobs` wait for one.
    FrameEncoder(int threads, std::size_t max_jobs);
    // Finishes the job each thread is on; those waiting are dropped, their
    // `done` never called.
    ~FrameEncoder();
    FrameEncoder(const FrameEncoder&) = delete;
    FrameEncoder& operator=(const FrameEncoder&) = delete;

    // False, and nothing queued, when `max_jobs` wait already.
    bool submit(std::shared_ptr<const transport::FrameMessage> image, FrameFormat format,
                Done done);

private:
    struct Job {
        std::shared_ptr<const transport::FrameMessage> image;
        FrameFormat format;
        Done done;
    };
    void work();

    const std::size_t max_jobs_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<Job> jobs_;
    bool stopping_ = false;
    std::vector<std::thread> threads_;
};

// The file of `image` in `format`; throws with the reason when it has none
// (no RGBA8 color, a corrupt payload). A raw frame is encoded where it lies
// in the message, not copied out first.
File encode_file(std::shared_ptr<const transport::FrameMessage> image, const FrameFormat& format);

}  // namespace tessera::server
