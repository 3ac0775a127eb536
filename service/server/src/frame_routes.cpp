// Frames over HTTP: a frame request, answered by the frame broker, and
// the streams (a WebSocket, MJPEG) of a session's frames, fed by the hub.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "routes_impl.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/frame_stream.hpp"
#include "tessera/server/key_table.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::optional<StreamAnswer> Routes::Impl::stream(const HttpRequest& request) const {
    if (request.method == "POST") {
        if (auto web = grpc_web_stream(request)) return web;
        return connect_stream(request);
    }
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

FrameFormat Routes::Impl::format_of(const std::string& text, const std::string& field) {
    try {
        return FrameFormat::parse(text);
    } catch (const std::invalid_argument& e) {
        throw ApiError(ApiCode::invalid_argument, field + ": " + e.what(), field);
    }
}

FrameFormat Routes::Impl::requested_format(const std::string& format, std::uint32_t quality) {
    if (!format.empty() && format != "png" && format != "jpeg") {
        throw ApiError(ApiCode::invalid_argument, "format \"" + format + "\": expected png or jpeg",
                       "format");
    }
    if (quality > 100) {
        throw ApiError(ApiCode::invalid_argument,
                       fmt::format("quality {}: expected 1 to 100 (0: the default, 90)", quality),
                       "quality");
    }
    FrameFormat out;
    out.jpeg = format == "jpeg";
    out.quality = quality == 0 ? 90 : int(quality);
    return out;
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
    FrameQuery query;
    query.session = r.id();
    query.destination = r.destination();
    if (r.has_after()) query.after = r.after();
    query.format = requested_format(r.format(), r.quality());
    // Any frame request may wait (for a newer frame, or for the first of
    // a session that is queued or starting): each counts while it is
    // answered, so that waiting never takes every handler thread.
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
