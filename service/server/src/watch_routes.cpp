// The typed API's streams, served over gRPC: a session's frames as they
// are finished, from the hub's feed, and a session's changes. Each holds
// its transport's thread for as long as it lasts, and counts among the
// frame requests that may wait at once.
#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"

namespace tessera::server {

namespace {

// How often a watch that waits notices its client has gone.
constexpr std::chrono::milliseconds gone_check{100};

// A watch's newest frame, at most one: the feed's thread puts, the
// watch's takes; a frame not taken yet is replaced, never queued.
struct Mailbox {
    std::mutex mutex;
    std::condition_variable changed;
    std::shared_ptr<const HubFrame> frame;
    bool ended = false;
};

// How often a session watch asks the control loop for the session: the
// loop publishes no change notices, and a question costs it a lookup.
constexpr std::chrono::milliseconds session_poll{250};

// Waits `period` unless the client goes first; whether it is still there.
bool stays(const StreamCall& call, std::chrono::steady_clock::duration period) {
    const auto until = std::chrono::steady_clock::now() + period;
    while (std::chrono::steady_clock::now() < until) {
        if (call.gone()) return false;
        std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
            gone_check, until - std::chrono::steady_clock::now()));
    }
    return !call.gone();
}

}  // namespace

void Routes::Impl::watch_frames(const Bearer& caller, const v1::WatchFramesRequest& r,
                                const StreamCall& call) const {
    const FrameFormat format = requested_format(r.format(), r.quality());
    if (!std::isfinite(r.max_rate()) || r.max_rate() < 0) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("max_rate {}: expected frames per second, 0 or more (0: as "
                                   "they come)",
                                   r.max_rate()),
                       "max_rate");
    }
    // Seen by this caller, or not found, before anything is held.
    (void)session(caller, r.id(), false);
    // A watch holds its transport's thread for as long as it lasts.
    const WaitingFrame waiting(waiting_frames, options.max_waiting_frames);
    auto box = std::make_shared<Mailbox>();
    const auto subscription = hub.subscribe(
        r.id(), format,
        [box](const std::shared_ptr<const HubFrame>& frame) {
            {
                std::lock_guard lock(box->mutex);
                box->frame = frame;
            }
            box->changed.notify_one();
            // Busy until the frame is sent: the feed fetches no newer one
            // for this watch meanwhile.
            return false;
        },
        [box](const std::string&) {
            {
                std::lock_guard lock(box->mutex);
                box->ended = true;
            }
            box->changed.notify_one();
        });
    using clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration_cast<clock::duration>(
        std::chrono::duration<double>(r.max_rate() > 0 ? 1 / r.max_rate() : 0));
    for (std::uint32_t sent = 0; r.max_frames() == 0 || sent < r.max_frames(); ++sent) {
        std::shared_ptr<const HubFrame> frame;
        {
            std::unique_lock lock(box->mutex);
            while (!box->frame && !box->ended) {
                if (call.gone()) return;
                box->changed.wait_for(lock, gone_check);
            }
            if (!box->frame) return;
            frame = std::move(box->frame);
        }
        v1::WatchFramesResponse out;
        out.set_id(r.id());
        out.set_frame(frame->frame);
        out.set_width(frame->width);
        out.set_height(frame->height);
        out.set_content_type(frame->format.content_type());
        out.set_image(reinterpret_cast<const char*>(frame->file->data()), frame->file->size());
        out.set_interactive(frame->interactive);
        if (auto report = report_of(caller, r.id(), frame->frame)) {
            *out.mutable_report() = std::move(*report);
        }
        const auto started = clock::now();
        if (!call.send(out.SerializeAsString())) return;
        // At most max_rate: the next frame no sooner than a period after
        // this one was sent.
        if (!stays(call, started + period - clock::now())) return;
        subscription->ready(clock::now() - started);
    }
}

std::optional<v1::FrameReportSummary> Routes::Impl::report_of(const Bearer& caller,
                                                              const std::string& id,
                                                              std::uint64_t frame) const {
    // A lookup on the control loop per frame sent, at most max_rate; the
    // history (the last frames' reports) only where the image waited for
    // its viewer while newer frames finished.
    const auto info = session(caller, id, false);
    if (!info.has_last_frame()) return std::nullopt;
    if (info.last_frame().frame() <= frame) return info.last_frame();
    const auto with_history = session(caller, id, true);
    const auto& history = with_history.history();
    const auto shown = std::find_if(history.rbegin(), history.rend(),
                                    [&](const auto& report) { return report.frame() <= frame; });
    if (shown == history.rend()) return std::nullopt;
    return *shown;
}

Routes::Impl::Body Routes::Impl::framed_stream(
    const StreamMethod& method, const Bearer& caller, std::shared_ptr<const pb::Message> message,
    std::function<std::string(const std::string&)> frame,
    std::function<std::string(const std::optional<ApiError>&)> end) {
    return [call = method.call, caller, message = std::move(message), frame = std::move(frame),
            end = std::move(end)](const StreamCall& client) {
        std::optional<ApiError> error;
        try {
            call(caller, *message,
                 StreamCall{[&](const std::string& bytes) { return client.send(frame(bytes)); },
                            client.gone});
        } catch (...) {
            error = api_error_of(std::current_exception());
        }
        client.send(end(error));
    };
}

void Routes::Impl::watch_session(const Bearer& caller, const v1::WatchSessionRequest& r,
                                 const StreamCall& call) const {
    const auto snapshot = [&] {
        const auto info = session(caller, r.id(), false);
        v1::WatchSessionResponse out;
        *out.mutable_session() = to_api(info);
        *out.mutable_splits() = info.last_frame().splits();
        return out;
    };
    // Seen by this caller, or not found, before anything is held.
    v1::WatchSessionResponse now = snapshot();
    const WaitingFrame waiting(waiting_frames, options.max_waiting_frames);
    std::optional<v1::WatchSessionResponse> sent;
    while (true) {
        // What a change is: anything but the counts every frame moves.
        v1::WatchSessionResponse changes = now;
        changes.mutable_session()->clear_frames_done();
        changes.mutable_session()->clear_frames_per_second();
        if (!sent || !pb::util::MessageDifferencer::Equals(changes, *sent)) {
            if (!call.send(now.SerializeAsString())) return;
            sent = std::move(changes);
        }
        const std::string& state = now.session().state();
        if (state == "closed" || state == "failed") return;
        if (!stays(call, session_poll)) return;
        now = snapshot();
    }
}

}  // namespace tessera::server
