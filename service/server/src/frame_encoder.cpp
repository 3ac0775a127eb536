#include "tessera/server/frame_encoder.hpp"

#include <exception>
#include <stdexcept>
#include <utility>

#include "tessera/server/frame_encoding.hpp"
#include "tessera/transport/frame_transfer.hpp"

namespace tessera::server {

File encode_file(std::shared_ptr<const transport::FrameMessage> image, const FrameFormat& format) {
    if (!image) throw std::invalid_argument("encode_file: no image");
    transport::FrameExpectations expected;
    const auto& v = image->header.viewport();
    expected.destination = {0, 0, v.w(), v.h()};
    expected.color_formats = {composite::ColorFormat::rgba8};
    composite::Image decoded;
    transport::decode_frame(std::move(image), expected, decoded);
    if (format.half) decoded = halved(decoded);
    return std::make_shared<const std::vector<std::uint8_t>>(
        format.jpeg ? encode_jpeg(decoded, format.quality) : encode_png(decoded));
}

FrameEncoder::FrameEncoder(int threads, std::size_t max_jobs) : max_jobs_(max_jobs) {
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
}

FrameEncoder::~FrameEncoder() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
        jobs_.clear();
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
}

bool FrameEncoder::submit(std::shared_ptr<const transport::FrameMessage> image, FrameFormat format,
                          Done done) {
    {
        std::lock_guard lock(mutex_);
        if (jobs_.size() >= max_jobs_) return false;
        jobs_.push_back({std::move(image), format, std::move(done)});
    }
    wake_.notify_one();
    return true;
}

void FrameEncoder::work() {
    for (;;) {
        Job job;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
            if (stopping_) return;
            job = std::move(jobs_.front());
            jobs_.pop_front();
        }
        File file;
        std::string error;
        try {
            file = encode_file(job.image, job.format);
        } catch (const std::exception& e) {
            error = e.what();
        }
        job.done(std::move(file), error);
    }
}

}  // namespace tessera::server
