#include "tessera/render/frame_exchange.hpp"

#include <algorithm>
#include <stdexcept>

namespace tessera::render {
namespace {

std::string key(const std::string& channel, const std::string& frame, core::Eye eye) {
    return channel + "/" + frame + "/" + std::to_string(int(eye));
}

}  // namespace

void FrameExchange::put(const std::string& channel, const std::string& frame, core::Eye eye,
                        composite::Image image) {
    put(channel, frame, eye, std::make_shared<const composite::Image>(std::move(image)));
}

void FrameExchange::put(const std::string& channel, const std::string& frame, core::Eye eye,
                        std::shared_ptr<const composite::Image> image) {
    if (!image) {
        throw std::invalid_argument("output frame \"" + frame + "\" of channel " + channel +
                                    " came without an image");
    }
    put(channel, frame, eye, Frame{std::move(image), nullptr});
}

void FrameExchange::put(const std::string& channel, const std::string& frame, core::Eye eye,
                        std::shared_ptr<const composite::SparseImage> image) {
    if (!image) {
        throw std::invalid_argument("output frame \"" + frame + "\" of channel " + channel +
                                    " came without an image");
    }
    put(channel, frame, eye, Frame{nullptr, std::move(image)});
}

void FrameExchange::put(const std::string& channel, const std::string& frame, core::Eye eye,
                        Frame entry) {
    {
        std::lock_guard lock(mutex_);
        if (!frames_.emplace(key(channel, frame, eye), std::move(entry)).second) {
            throw std::invalid_argument("output frame \"" + frame + "\" of channel " + channel +
                                        " came twice in one eye pass of one frame");
        }
    }
    changed_.notify_all();
}

bool FrameExchange::has_all(const std::vector<core::FrameInput>& inputs, core::Eye eye) const {
    std::lock_guard lock(mutex_);
    return std::all_of(inputs.begin(), inputs.end(), [&](const core::FrameInput& in) {
        return frames_.count(key(in.from_channel, in.name, eye)) > 0;
    });
}

FrameExchange::Frame FrameExchange::find(const core::FrameInput& input, core::Eye eye) const {
    std::lock_guard lock(mutex_);
    const auto found = frames_.find(key(input.from_channel, input.name, eye));
    if (found == frames_.end()) {
        throw std::out_of_range("input frame \"" + input.name + "\" from " + input.from_channel +
                                " is not in");
    }
    return found->second;
}

std::shared_ptr<const composite::Image> FrameExchange::share(const core::FrameInput& input,
                                                             core::Eye eye) const {
    Frame frame = find(input, eye);
    // Expanded outside the lock: the receiving thread puts frames meanwhile.
    if (frame.sparse) return std::make_shared<const composite::Image>(to_dense(*frame.sparse));
    return std::move(frame.image);
}

std::shared_ptr<const composite::SparseImage> FrameExchange::sparse(const core::FrameInput& input,
                                                                    core::Eye eye) const {
    return find(input, eye).sparse;
}

std::size_t FrameExchange::size() const {
    std::lock_guard lock(mutex_);
    return frames_.size();
}

bool FrameExchange::wait(std::size_t seen, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return failed_ || frames_.size() != seen; });
}

void FrameExchange::fail(const std::string& reason) {
    {
        std::lock_guard lock(mutex_);
        if (!failed_) failure_ = reason;
        failed_ = true;
    }
    changed_.notify_all();
}

bool FrameExchange::failed() const {
    std::lock_guard lock(mutex_);
    return failed_;
}

std::string FrameExchange::failure() const {
    std::lock_guard lock(mutex_);
    return failure_;
}

}  // namespace tessera::render
