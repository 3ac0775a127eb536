#include "tessera/server/frame_stream.hpp"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "tessera/core/json_limits.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// How often a viewer looks whether its camera came to rest or its
// client's ack is overdue.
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
            if (auto viewer = self.lock()) {
                viewer->check_ack();
                viewer->check_rest();
            }
        });
        watch(false);
    }

    void receive(const std::string& text) override {
        json message;
        try {
            core::check_json_depth(text, core::max_json_depth, "message");
            message = json::parse(text);
            if (!message.is_object()) throw std::invalid_argument("expected an object");
        } catch (const std::exception& e) {
            refuse(std::string("a message that is no JSON object: ") + e.what());
            return;
        }
        try {
            for (const auto& [key, value] : message.items()) {
                if (key != "ack" && key != "camera" && key != "quality") {
                    throw ApiError(ApiCode::invalid_argument,
                                   "\"" + key + "\": expected ack, camera or quality", key);
                }
            }
            if (message.contains("ack")) ack(message.at("ack"));
            if (message.contains("quality")) set_quality(message.at("quality"));
            if (message.contains("camera")) move(message.at("camera"));
        } catch (const std::exception& e) {
            refuse(e.what());
        }
    }

    void stop() override {
        std::shared_ptr<StreamSink> sink;
        std::shared_ptr<FrameHub::Subscription> subscription;
        std::shared_ptr<void> timer;
        {
            // Let go of outside the lock: the hub takes its own.
            std::lock_guard lock(mutex_);
            sink = std::move(sink_);
            subscription = std::move(subscription_);
            timer = std::move(timer_);
        }
    }

private:
    // The client drew frame `frame`: the frame waiting goes, or the feed
    // may fetch a newer one.
    void ack(const json& frame) {
        if (!frame.is_number_unsigned()) {
            throw ApiError(ApiCode::invalid_argument,
                           "ack: expected the number of the frame drawn, got " + frame.dump(),
                           "ack");
        }
        const auto number = frame.get<std::uint64_t>();
        std::unique_lock lock(mutex_);
        if (!sent_ || number > last_sent_) {
            const std::string sent =
                sent_ ? "the last sent is " + std::to_string(last_sent_) : "none was sent yet";
            lock.unlock();
            throw ApiError(ApiCode::invalid_argument,
                           "ack: frame " + std::to_string(number) + " was not sent; " + sent,
                           "ack");
        }
        // The ack of a frame older than the one in flight came late, after
        // its frame's ack was overdue: nothing to do.
        if (!in_flight_ || number != *in_flight_) return;
        in_flight_.reset();
        send_next(lock, Clock::now() - sent_at_);
    }

    // A client that has not acknowledged its frame for options_.ack is sent
    // the newest anyway, so that a lost or missing ack never stalls it.
    void check_ack() {
        std::unique_lock lock(mutex_);
        if (!in_flight_ || Clock::now() - sent_at_ < options_.ack) return;
        in_flight_.reset();
        // Its pace is not known: it did not say.
        send_next(lock, {});
    }

    // Nothing in flight: sends the frame waiting, if one does, and tells
    // the feed that this viewer has room for the next, and how long the
    // client `took` with the last. Unlocks.
    void send_next(std::unique_lock<std::mutex>& lock, Clock::duration took) {
        std::shared_ptr<const std::string> message = std::exchange(waiting_, nullptr);
        std::shared_ptr<StreamSink> sink = sink_;
        std::shared_ptr<FrameHub::Subscription> subscription = subscription_;
        if (message) sent(waiting_frame_);
        lock.unlock();
        if (message && sink) sink->offer(std::move(message));
        if (subscription) subscription->ready(took);
    }

    // Frame `frame` goes out now; under the lock.
    void sent(std::uint64_t frame) {
        in_flight_ = frame;
        sent_at_ = Clock::now();
        sent_ = true;
        last_sent_ = std::max(last_sent_, frame);
    }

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

    // New formats apply at once: the latest frame comes again in the
    // format of the mode watched.
    void set_quality(const json& quality) {
        auto format = [&](const char* key) {
            const auto& value = quality.at(key);
            if (!value.is_string()) {
                throw ApiError(ApiCode::invalid_argument,
                               std::string("quality.") + key +
                                   ": expected a format such as \"jpeg:60/2\" or \"png\"",
                               key);
            }
            return FrameFormat::parse(value.get<std::string>());
        };
        bool interactive = false;
        {
            std::lock_guard lock(mutex_);
            if (quality.contains("interactive")) options_.interactive = format("interactive");
            if (quality.contains("still")) options_.still = format("still");
            subscribed_.reset();
            accepted_ = false;
            // A frame of the old formats goes unsent.
            waiting_.reset();
            interactive = interactive_;
        }
        watch(interactive);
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
        waiting_.reset();
        std::weak_ptr<WebSocketViewer> self = shared_from_this();
        // Frames of the old mode are dropped from now on (the generation,
        // and the one waiting), and the subscription goes; the new one may
        // hand over its first frame at once, which takes the lock:
        // subscribed without it.
        auto old = std::move(subscription_);
        lock.unlock();
        old.reset();
        auto subscription = hub_.subscribe(
            session_, format,
            [self, generation, still = !interactive](const std::shared_ptr<const HubFrame>& frame) {
                const auto viewer = self.lock();
                return !viewer || viewer->offer(*frame, generation, still);
            },
            [self](const std::string& reason) {
                if (auto viewer = self.lock()) viewer->end(reason);
            });
        lock.lock();
        if (generation != generation_ || !subscription) return;
        subscription_ = subscription;
        // An ack that came before the subscription was kept found none to
        // tell: told now.
        const bool room = !waiting_;
        lock.unlock();
        if (room) subscription->ready({});
    }

    // Returns whether this viewer has room for a newer frame at once. A
    // frame taken goes out when none is in flight (leaving room for the
    // next, fetched while the client draws this one), or else waits for
    // the ack, replacing the one waiting (no room until the ack).
    bool offer(const HubFrame& frame, std::uint64_t generation, bool still) {
        std::shared_ptr<StreamSink> sink;
        std::shared_ptr<const std::string> message;
        {
            std::lock_guard lock(mutex_);
            if (generation != generation_) return true;
            // Never an older frame, nor the same one again, but for the
            // still of the frame last seen while moving.
            if (accepted_ && (frame.frame < last_frame_ ||
                              (frame.frame == last_frame_ && (!still || last_still_)))) {
                return true;
            }
            accepted_ = true;
            last_frame_ = frame.frame;
            last_still_ = still;
            message = frame.wire(still ? "websocket still" : "websocket",
                                 [&] { return websocket_message(frame, still); });
            if (in_flight_) {
                waiting_ = std::move(message);
                waiting_frame_ = frame.frame;
                return false;
            }
            sent(frame.frame);
            sink = sink_;
        }
        if (sink) sink->offer(std::move(message));
        return true;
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
    std::shared_ptr<FrameHub::Subscription> subscription_;
    std::shared_ptr<void> timer_;
    std::optional<FrameFormat> subscribed_;
    bool interactive_ = false;
    std::uint64_t generation_ = 0;
    // The newest frame taken (sent or waiting) of the formats watched.
    bool accepted_ = false;
    std::uint64_t last_frame_ = 0;
    bool last_still_ = false;
    // The newest frame ever sent, the one sent and not acknowledged, and
    // the newest taken meanwhile, waiting for the ack.
    bool sent_ = false;
    std::uint64_t last_sent_ = 0;
    std::optional<std::uint64_t> in_flight_;
    Clock::time_point sent_at_{};
    std::shared_ptr<const std::string> waiting_;
    std::uint64_t waiting_frame_ = 0;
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
        {
            std::lock_guard lock(mutex_);
            sink_ = std::move(sink);
        }
        // Subscribed without the lock: the first frame may come at once.
        auto subscription = hub_.subscribe(
            session_, format_,
            // Its connection takes frames as fast as it can; a frame that
            // waits for it is replaced by a newer one.
            [self](const std::shared_ptr<const HubFrame>& frame) {
                if (auto viewer = self.lock()) viewer->offer(*frame);
                return true;
            },
            [self](const std::string& reason) {
                if (auto viewer = self.lock()) viewer->end(reason);
            });
        std::lock_guard lock(mutex_);
        if (sink_) subscription_ = std::move(subscription);
    }

    void receive(const std::string&) override {}

    void stop() override {
        std::shared_ptr<StreamSink> sink;
        std::shared_ptr<FrameHub::Subscription> subscription;
        {
            // Let go of outside the lock: the hub takes its own.
            std::lock_guard lock(mutex_);
            sink = std::move(sink_);
            subscription = std::move(subscription_);
        }
    }

private:
    void offer(const HubFrame& frame) {
        auto part = frame.wire("mjpeg " + boundary_, [&] {
            std::string out = "--" + boundary_ +
                              "\r\nContent-Type: " + frame.format.content_type() +
                              "\r\nContent-Length: " + std::to_string(frame.file->size()) +
                              "\r\nTessera-Frame: " + std::to_string(frame.frame) + "\r\n\r\n";
            out.append(reinterpret_cast<const char*>(frame.file->data()), frame.file->size());
            out += "\r\n";
            return out;
        });
        std::shared_ptr<StreamSink> sink;
        {
            std::lock_guard lock(mutex_);
            sink = sink_;
        }
        if (sink) sink->offer(std::move(part));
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
    std::shared_ptr<FrameHub::Subscription> subscription_;
};

}  // namespace

std::string websocket_message(const HubFrame& frame, bool still) {
    const std::string header =
        json{{"frame", frame.frame},   {"width", frame.width},
             {"height", frame.height}, {"format", frame.format.jpeg ? "jpeg" : "png"},
             {"still", still},         {"interactive", frame.interactive}}
            .dump();
    std::string out;
    out.reserve(4 + header.size() + frame.file->size());
    const auto n = static_cast<std::uint32_t>(header.size());
    for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((n >> shift) & 0xff);
    out += header;
    out.append(reinterpret_cast<const char*>(frame.file->data()), frame.file->size());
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
