#include "tessera/server/frame_stream.hpp"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// How often a viewer looks whether its camera came to rest.
constexpr std::chrono::milliseconds rest_check{50};

class WebSocketViewer : public StreamSource, public std::enable_shared_from_this<WebSocketViewer> {
public:
    WebSocketViewer(FrameHub& hub, std::string session, CameraCall camera, ViewerOptions options)
        : hub_(hub), session_(std::move(session)), camera_(std::move(camera)), options_(options) {}

    void start(std::shared_ptr<StreamSink> sink) override {
        std::weak_ptr<WebSocketViewer> self = shared_from_this();
        {
            std::lock_guard lock(mutex_);
            sink_ = std::move(sink);
        }
        timer_ = hub_.every(rest_check, [self] {
            if (auto viewer = self.lock()) viewer->check_rest();
        });
        watch(false);
    }

    void receive(const std::string& text) override {
        json message;
        try {
            message = json::parse(text);
            if (!message.is_object()) throw std::invalid_argument("expected an object");
        } catch (const std::exception& e) {
            refuse(std::string("a message that is no JSON object: ") + e.what());
            return;
        }
        try {
            if (message.contains("quality")) set_quality(message.at("quality"));
            if (message.contains("camera")) move(message.at("camera"));
            for (const auto& [key, value] : message.items()) {
                if (key != "camera" && key != "quality") {
                    throw ApiError(ApiCode::invalid_argument,
                                   "\"" + key + "\": expected camera or quality", key);
                }
            }
        } catch (const std::exception& e) {
            refuse(e.what());
        }
    }

    void stop() override {
        std::lock_guard lock(mutex_);
        sink_.reset();
        subscription_.reset();
        timer_.reset();
    }

private:
    void move(const json& camera) {
        v1::SetCameraRequest request;
        google::protobuf::util::JsonParseOptions parse;
        const auto status =
            google::protobuf::util::JsonStringToMessage(camera.dump(), &request, parse);
        if (!status.ok()) {
            throw ApiError(ApiCode::invalid_argument, "camera: " + std::string(status.message()),
                           "camera");
        }
        request.set_id(session_);
        {
            std::lock_guard lock(mutex_);
            last_move_ = Clock::now();
        }
        watch(true);
        camera_(request);
    }

    void set_quality(const json& quality) {
        std::lock_guard lock(mutex_);
        if (quality.contains("interactive")) {
            options_.interactive = FrameFormat::parse(quality.at("interactive").get<std::string>());
        }
        if (quality.contains("still")) {
            options_.still = FrameFormat::parse(quality.at("still").get<std::string>());
        }
        subscribed_.reset();  // the next watch subscribes anew
    }

    void check_rest() {
        bool rested = false;
        {
            std::lock_guard lock(mutex_);
            rested = interactive_ && Clock::now() - last_move_ >= options_.rest;
        }
        if (rested) watch(false);
    }

    // Subscribes to the frames of the mode asked for, unless it is the
    // mode already watched.
    void watch(bool interactive) {
        std::unique_lock lock(mutex_);
        if (!sink_) return;
        const FrameFormat format = interactive ? options_.interactive : options_.still;
        if (subscribed_ && subscribed_->text() == format.text() && interactive_ == interactive) {
            return;
        }
        interactive_ = interactive;
        subscribed_ = format;
        const std::uint64_t generation = ++generation_;
        std::weak_ptr<WebSocketViewer> self = shared_from_this();
        // Frames of the old mode are dropped from now on (the generation),
        // and the subscription goes; the new one may hand over its first
        // frame at once, which takes the lock: subscribed without it.
        auto old = std::move(subscription_);
        lock.unlock();
        old.reset();
        auto subscription = hub_.subscribe(
            session_, format,
            [self, generation, still = !interactive](const std::shared_ptr<const HubFrame>& frame) {
                if (auto viewer = self.lock()) viewer->offer(*frame, generation, still);
            },
            [self](const std::string& reason) {
                if (auto viewer = self.lock()) viewer->end(reason);
            });
        lock.lock();
        if (generation == generation_) subscription_ = std::move(subscription);
    }

    void offer(const HubFrame& frame, std::uint64_t generation, bool still) {
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            if (generation != generation_) return;
            // Never an older frame, nor the same one again, but for the
            // still of the frame last seen while moving.
            if (sent_ && (frame.frame < last_frame_ ||
                          (frame.frame == last_frame_ && (!still || last_still_)))) {
                return;
            }
            sent_ = true;
            last_frame_ = frame.frame;
            last_still_ = still;
            sink = sink_;
        }
        if (sink) sink->offer(std::make_shared<const std::string>(websocket_message(frame, still)));
    }

    void end(const std::string& reason) {
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            sink = sink_;
        }
        if (sink) sink->end(reason);
    }

    // A bad message is answered and dropped; the stream goes on.
    void refuse(const std::string& why) {
        spdlog::debug("viewer of {}: {}", session_, why);
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            sink = sink_;
        }
        // A text message, which the page tells from a frame by its type.
        if (sink) {
            sink->offer(std::make_shared<const std::string>(json{{"error", why}}.dump()), true);
        }
    }

    FrameHub& hub_;
    const std::string session_;
    const CameraCall camera_;
    std::mutex mutex_;
    ViewerOptions options_;
    std::shared_ptr<StreamSink> sink_;
    std::shared_ptr<void> subscription_;
    std::shared_ptr<void> timer_;
    std::optional<FrameFormat> subscribed_;
    bool interactive_ = false;
    std::uint64_t generation_ = 0;
    bool sent_ = false;
    std::uint64_t last_frame_ = 0;
    bool last_still_ = false;
    Clock::time_point last_move_{};
};

class MjpegViewer : public StreamSource, public std::enable_shared_from_this<MjpegViewer> {
public:
    MjpegViewer(FrameHub& hub, std::string session, FrameFormat format, std::string boundary)
        : hub_(hub),
          session_(std::move(session)),
          format_(format),
          boundary_(std::move(boundary)) {}

    void start(std::shared_ptr<StreamSink> sink) override {
        std::weak_ptr<MjpegViewer> self = shared_from_this();
        std::lock_guard lock(mutex_);
        sink_ = std::move(sink);
        subscription_ = hub_.subscribe(
            session_, format_,
            [self](const std::shared_ptr<const HubFrame>& frame) {
                if (auto viewer = self.lock()) viewer->offer(*frame);
            },
            [self](const std::string& reason) {
                if (auto viewer = self.lock()) viewer->end(reason);
            });
    }

    void receive(const std::string&) override {}

    void stop() override {
        std::lock_guard lock(mutex_);
        sink_.reset();
        subscription_.reset();
    }

private:
    void offer(const HubFrame& frame) {
        std::string part = "--" + boundary_ + "\r\nContent-Type: " + frame.format.content_type() +
                           "\r\nContent-Length: " + std::to_string(frame.bytes->size()) +
                           "\r\nTessera-Frame: " + std::to_string(frame.frame) + "\r\n\r\n";
        part += *frame.bytes;
        part += "\r\n";
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            sink = sink_;
        }
        if (sink) sink->offer(std::make_shared<const std::string>(std::move(part)));
    }

    void end(const std::string& reason) {
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            sink = sink_;
        }
        if (sink) sink->end(reason);
    }

    FrameHub& hub_;
    const std::string session_;
    const FrameFormat format_;
    const std::string boundary_;
    std::mutex mutex_;
    std::shared_ptr<StreamSink> sink_;
    std::shared_ptr<void> subscription_;
};

}  // namespace

std::string websocket_message(const HubFrame& frame, bool still) {
    const std::string header = json{
        {"frame", frame.frame},
        {"width", frame.width},
        {"height", frame.height},
        {"format", frame.format.jpeg ? "jpeg" : "png"},
        {"still", still}}.dump();
    std::string out;
    out.reserve(4 + header.size() + frame.bytes->size());
    const auto n = static_cast<std::uint32_t>(header.size());
    for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((n >> shift) & 0xff);
    out += header;
    out += *frame.bytes;
    return out;
}

std::shared_ptr<StreamSource> websocket_viewer(FrameHub& hub, std::string session,
                                               CameraCall camera, ViewerOptions options) {
    return std::make_shared<WebSocketViewer>(hub, std::move(session), std::move(camera), options);
}

std::shared_ptr<StreamSource> mjpeg_viewer(FrameHub& hub, std::string session, FrameFormat format,
                                           std::string boundary) {
    return std::make_shared<MjpegViewer>(hub, std::move(session), format, std::move(boundary));
}

}  // namespace tessera::server
