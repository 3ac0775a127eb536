// The output frames of one frame on their way to the assemble tasks that
// take them: filled by the pipe threads' readbacks and, on a render client,
// by the thread that receives frames from peers; read by assemble tasks.
// Its mutex is the one owner of the frames; an image, once in, does not move
// or change until the exchange goes, so readers hold references without it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tessera/composite/image.hpp"
#include "tessera/composite/sparse_image.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::render {

class FrameExchange {
public:
    // An output frame of `channel` drawn in eye pass `eye`; a second one of
    // the same name and eye replaces nothing and is refused
    // (std::invalid_argument): a plan reads each back once per eye.
    void put(const std::string& channel, const std::string& frame, core::Eye eye,
             composite::Image image);
    // The same for an image others hold too (a payload on its way to a
    // peer, an image pool's): the exchange keeps a reference, not a copy.
    void put(const std::string& channel, const std::string& frame, core::Eye eye,
             std::shared_ptr<const composite::Image> image);
    // A frame that came as its active pixels alone (a peer's), kept so.
    void put(const std::string& channel, const std::string& frame, core::Eye eye,
             std::shared_ptr<const composite::SparseImage> image);

    // The inputs of an assemble task of eye pass `eye`.
    bool has_all(const std::vector<core::FrameInput>& inputs, core::Eye eye) const;
    // The image of an input. A frame that came sparse is expanded, anew
    // each time: take sparse() first where a kernel reads it as it is.
    // Throws std::out_of_range when the frame is not in (yet).
    std::shared_ptr<const composite::Image> share(const core::FrameInput& input,
                                                  core::Eye eye) const;
    // The frame's active pixels when it came as them alone, else null.
    std::shared_ptr<const composite::SparseImage> sparse(const core::FrameInput& input,
                                                         core::Eye eye) const;

    // How many frames are in: what wait() compares with.
    std::size_t size() const;
    // Waits until more than `seen` frames are in or the exchange failed;
    // false when `timeout` passed first.
    bool wait(std::size_t seen, std::chrono::milliseconds timeout) const;

    // Wakes every waiter for good: a pipe failed, or the frame was given up
    // (a peer lost). The reason is what waiters report.
    void fail(const std::string& reason);
    bool failed() const;
    std::string failure() const;

private:
    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    // One of the two is set.
    struct Frame {
        std::shared_ptr<const composite::Image> image;
        std::shared_ptr<const composite::SparseImage> sparse;
    };
    void put(const std::string& channel, const std::string& frame, core::Eye eye, Frame entry);
    Frame find(const core::FrameInput& input, core::Eye eye) const;

    std::map<std::string, Frame> frames_;
    std::string failure_;
    bool failed_ = false;
};

}  // namespace tessera::render
