// The viewers of a session's frames, as stream sources: a WebSocket viewer
// (binary frames out, acks, camera events and quality requests in) and an
// MJPEG viewer (multipart/x-mixed-replace). While its camera moves, a
// WebSocket viewer gets interactive frames (JPEG 60 at half size by
// default); once the camera rested for a moment, the latest frame again as
// a full-size still (JPEG 95, or PNG when asked).
//
// A WebSocket frame message: a 4-byte big-endian length n, n bytes of JSON
// {"frame","width","height","format":"jpeg"|"png","still","interactive"},
// the file: `still` in the viewer's still format, `interactive` drawn at
// the session's interactive quality (a frame with `still` and not
// `interactive` is the full-quality still of a rest). Text
// messages in: {"ack":N} once frame N is drawn,
// {"camera":{...SetCamera fields...}} and
// {"quality":{"interactive":"jpeg:60/2","still":"png"}}.
//
// Acks pace every WebSocket viewer, as a browser cannot push back on a
// WebSocket (a write completes into kernel buffers): at most one frame is
// in flight, unacknowledged; the newest frame taken meanwhile waits,
// replacing older ones, and goes out with the ack. A frame unacknowledged
// for a second (ViewerOptions::ack) counts as acknowledged, so a client
// that never acks gets a frame about every second, and a lost ack stalls
// nobody. An ack of an older frame than the one in flight (late, after
// that) is ignored; of a frame never sent, answered as an error. The
// viewer is ready for a newer frame while none waits, so that the next is
// fetched while the client draws and goes out with the ack; that paces a
// continuous session to its fastest viewer (frame_hub.hpp). An MJPEG
// viewer is paced by its connection: a frame waiting for it is replaced.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "tessera/server/frame_hub.hpp"
#include "tessera/server/stream.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {

struct ViewerOptions {
    FrameFormat interactive{true, 60, true};
    FrameFormat still{true, 95, false};
    // No camera event for this long: the camera rests.
    std::chrono::milliseconds rest{300};
    // No ack of the frame in flight for this long: the next goes anyway.
    std::chrono::milliseconds ack{1000};
};

// Moves the session's camera on the viewer's behalf; throws ApiError.
using CameraCall = std::function<void(const v1::SetCameraRequest&)>;

std::shared_ptr<StreamSource> websocket_viewer(FrameHub& hub, std::string session,
                                               CameraCall camera, ViewerOptions options);

// "--BOUNDARY" parts of `format` frames, each with its Content-Type,
// Content-Length and Tessera-Frame headers.
std::shared_ptr<StreamSource> mjpeg_viewer(FrameHub& hub, std::string session, FrameFormat format,
                                           std::string boundary);

// The message a WebSocket viewer sends for `frame`.
std::string websocket_message(const HubFrame& frame, bool still);

}  // namespace tessera::server
