// Frames over HTTP: a frame request, answered by the frame broker, and
// the streams (a WebSocket, MJPEG) of a session's frames, fed by the hub.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/frame_stream.hpp"
#include "tessera/server/key_table.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// One frame request, which may wait, counted in `waiting` for as long as it
// lives; throws unavailable when `most` are counted already.
class WaitingFrame {
public:
    WaitingFrame(std::atomic<int>& waiting, int most) : waiting_(waiting) {
        if (waiting_.fetch_add(1) >= most) {
            waiting_.fetch_sub(1);
            throw ApiError(ApiCode::unavailable,
                           fmt::format("{} frame requests and watches wait for frames already, "
                                       "the most this server lets wait at once; ask again, or "
                                       "watch the session's stream (ws or stream.mjpeg)",
                                       most));
        }
    }
    ~WaitingFrame() { waiting_.fetch_sub(1); }
    WaitingFrame(const WaitingFrame&) = delete;
    WaitingFrame& operator=(const WaitingFrame&) = delete;

private:
    std::atomic<int>& waiting_;
};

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

}  // namespace

std::optional<StreamAnswer> Routes::Impl::stream(const HttpRequest& request) const {
    if (request.method != "GET") return std::nullopt;
    Target target = parse_target(request.target);
    auto ws = match("/v1/sessions/{id}/ws", target.path);
    auto mjpeg = match("/v1/sessions/{id}/stream.mjpeg", target.path);
    if (!ws && !mjpeg) return std::nullopt;
    const Bearer caller = judged(stream_credential(request, target));
    std::map<std::string, std::string> query(target.query.begin(), target.query.end());
    const std::string id = (ws ? *ws : *mjpeg).at("id");
    // Seen by this caller, or not found, before anything is held.
    (void)session(caller, id, false);
    StreamAnswer answer;
    if (ws) {
        if (!request.websocket) {
            throw ApiError(ApiCode::invalid_argument,
                           target.path + ": expected a WebSocket upgrade");
        }
        ViewerOptions viewer;
        for (const auto& [key, value] : query) {
            if (key == "interactive") {
                viewer.interactive = format_of(value, key);
            } else if (key == "still") {
                viewer.still = format_of(value, key);
            } else {
                throw ApiError(ApiCode::invalid_argument,
                               key + ": unknown query parameter of the WebSocket", key);
            }
        }
        answer.websocket = true;
        answer.source = websocket_viewer(
            hub, id,
            [this, caller](const v1::SetCameraRequest& camera) {
                (void)set_camera(caller, camera);
            },
            viewer);
        return answer;
    }
    FrameFormat format{true, 80, false};
    for (const auto& [key, value] : query) {
        if (key == "quality") {
            format = format_of("jpeg:" + value, key);
        } else if (key == "half" && (value == "true" || value == "false")) {
            format.half = value == "true";
        } else {
            throw ApiError(ApiCode::invalid_argument,
                           key + "=" + value + ": expected quality=1..100 or half=true|false", key);
        }
    }
    const std::string boundary = "tessera-frame";
    answer.content_type = "multipart/x-mixed-replace; boundary=" + boundary;
    answer.source = mjpeg_viewer(hub, id, format, boundary);
    return answer;
}

void Routes::Impl::watch_frames(const Bearer& caller, const v1::WatchFramesRequest& r,
                                const StreamCall& call) const {
    if (!r.format().empty() && r.format() != "png" && r.format() != "jpeg") {
        throw ApiError(ApiCode::invalid_argument,
                       "format \"" + r.format() + "\": expected png or jpeg", "format");
    }
    if (r.quality() > 100) {
        throw ApiError(
            ApiCode::invalid_argument,
            fmt::format("quality {}: expected 1 to 100 (0: the default, 90)", r.quality()),
            "quality");
    }
    if (!std::isfinite(r.max_rate()) || r.max_rate() < 0) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("max_rate {}: expected frames per second, 0 or more (0: as "
                                   "they come)",
                                   r.max_rate()),
                       "max_rate");
    }
    // Seen by this caller, or not found, before anything is held.
    (void)session(caller, r.id(), false);
    FrameFormat format;
    format.jpeg = r.format() == "jpeg";
    format.quality = r.quality() == 0 ? 90 : int(r.quality());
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
        const auto started = clock::now();
        if (!call.send(out.SerializeAsString())) return;
        // At most max_rate: the next frame no sooner than a period after
        // this one was sent.
        while (clock::now() < started + period) {
            if (call.gone()) return;
            std::this_thread::sleep_for(
                std::min<clock::duration>(gone_check, started + period - clock::now()));
        }
        subscription->ready(clock::now() - started);
    }
}

FrameFormat Routes::Impl::format_of(const std::string& text, const std::string& field) {
    try {
        return FrameFormat::parse(text);
    } catch (const std::invalid_argument& e) {
        throw ApiError(ApiCode::invalid_argument, field + ": " + e.what(), field);
    }
}

v1::GetFrameResponse Routes::Impl::get_frame(const Bearer& caller,
                                             const v1::GetFrameRequest& r) const {
    const auto max_wait = std::uint32_t(options.max_frame_wait.count());
    if (r.timeout_ms() > max_wait) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("timeout_ms {}: expected at most {}", r.timeout_ms(), max_wait),
                       "timeout_ms");
    }
    const std::uint32_t wait = r.timeout_ms() == 0 ? default_frame_wait_ms : r.timeout_ms();
    // Any frame request may wait (for a newer frame, or for the first of
    // a session that is queued or starting): each counts while it is
    // answered, so that waiting never takes every handler thread.
    if (!r.format().empty() && r.format() != "png" && r.format() != "jpeg") {
        throw ApiError(ApiCode::invalid_argument,
                       "format \"" + r.format() + "\": expected png or jpeg", "format");
    }
    if (r.quality() > 100) {
        throw ApiError(
            ApiCode::invalid_argument,
            fmt::format("quality {}: expected 1 to 100 (0: the default, 90)", r.quality()),
            "quality");
    }
    FrameQuery query;
    query.session = r.id();
    query.destination = r.destination();
    if (r.has_after()) query.after = r.after();
    query.format.jpeg = r.format() == "jpeg";
    query.format.quality = r.quality() == 0 ? 90 : int(r.quality());
    const WaitingFrame waiting(waiting_frames, options.max_waiting_frames);
    const auto got = frames.wait(query, caller.caller, std::chrono::milliseconds(wait));
    v1::GetFrameResponse out;
    out.set_id(got.session);
    out.set_frame(got.frame);
    out.set_width(got.width);
    out.set_height(got.height);
    out.set_content_type(got.format.content_type());
    out.set_image(reinterpret_cast<const char*>(got.file->data()), got.file->size());
    return out;
}

}  // namespace tessera::server
