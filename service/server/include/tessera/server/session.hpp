// A session: one application's config running on placed pipes. Pure state
// driven by the messages of its render clients and by time points the
// caller passes in; the control server owns the sockets and sends what this
// says to send.
//
// Life: starting (the render clients load the scene) → running → failed
// or closed. An agent lost under the replace or degrade policy takes a
// starting or running session back to starting on its new placement (and,
// degraded, its new compound), its frame numbers going on from where they
// were.
//
// Quality: with an interactive quality, a frame planned while the camera
// moves (an orbit, or a move less than its rest ago) is drawn at it; once
// the camera rested, the next frame is drawn at full quality (an on-demand
// session asks for that one itself: the still).
//
// Frames: frame n is planned and sent while at most `latency` older frames
// are still under way (the paper's config latency; 0 is strict frame
// synchronization). A frame is done when every render client reported it;
// its draw times then drive the load equalizers for the frames planned
// after, and its tasks' times the framerate equalizers, which pace how
// often a frame is sent. A destination's final image is published when it arrives, unless
// its channel is in a swap barrier: then the barrier's images are
// published together, once all of them arrived.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/core/framerate_equalizer.hpp"
#include "tessera/core/load_equalizer.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/view_equalizer.hpp"
#include "tessera/server/field_error.hpp"
#include "tessera/server/inventory.hpp"
#include "tessera/server/placement.hpp"
#include "tessera/server/reservation_book.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/v1/session.pb.h"

namespace tessera::server {

// What a session was opened with, checked: the config parsed and planned
// once, the scene parsed, the camera chosen.
struct SessionSetup {
    v1::OpenSession request;
    core::ConfigFile config;
    core::Camera camera;
    core::DataLayout data;
    std::uint32_t latency = 0;
    // The largest message one of the session's render clients may receive:
    // a frame of its largest window, uncompressed, with its header.
    std::uint64_t max_part_bytes = 0;
    // The interactive quality's resolution scale and rest, defaults filled
    // in (request.interactive, when set, holds the rest).
    double resolution_scale = 1;
    std::chrono::milliseconds rest{300};
    // Every frame read back carries depth (render::plan_for): the scene's
    // ambient occlusion darkens the composited frame by it.
    bool destination_depth = false;
    // The number of its first frame: a resumed session's goes on past
    // every number it may have issued before.
    std::uint64_t first_frame = 0;
};

// A wall-clock time as the API carries it, and back.
google::protobuf::Timestamp to_timestamp(WallTime time);
WallTime to_wall(const google::protobuf::Timestamp& time);

// Everything a session needs checked before any pipe is held: the config
// parses, validates and plans; the scene parses and has the camera asked
// for; its windows and latency are within the bounds. Throws with the
// place of the fault (a FieldError where a field is at fault).
SessionSetup make_setup(const v1::OpenSession& request, std::uint32_t max_window_side,
                        std::uint32_t max_latency);

// What a session's listing says of how it was opened, started or not.
v1::SessionInfo setup_info(const std::string& id, const SessionSetup& setup);

// A destination's latest final image, as it came: decoded only when a
// viewer asks (FrameBroker), so that frames nobody looks at cost no
// decoding.
struct Published {
    std::uint64_t frame = 0;
    std::shared_ptr<const transport::FrameMessage> image;
    bool interactive = false;  // drawn at the session's interactive quality
};

// `camera` moved as `request` says (its set fields, then its orbit deltas).
// A camera move that gives no camera; `field` names the request's field.
class CameraInvalid : public FieldError {
public:
    using FieldError::FieldError;
};

// The nearest and farthest a moved camera may be from its focal point:
// nearer, the near plane cuts through everything; farther, the scene is
// below a pixel and the renderer's squared distances approach overflow.
inline constexpr double min_camera_distance = 1e-12;
inline constexpr double max_camera_distance = 1e12;
// The most one request may zoom in or out.
inline constexpr double max_zoom_factor = 1e6;

// Throws CameraInvalid when the request or its result is no camera: a
// value not finite, a zoom factor beyond max_zoom_factor either way, a
// view up along the view direction, a position on the focal point or
// farther from it than max_camera_distance.
core::Camera moved_camera(const core::Camera& camera, const v1::SetCamera& request);

class Session {
public:
    Session(std::string id, SessionSetup setup, Placement placement);

    const std::string& id() const { return id_; }
    v1::SessionState state() const { return state_; }
    const std::string& error() const { return error_; }
    const Placement& placement() const { return placement_; }
    // Starting or running: its placement's pipes are held for it.
    bool holds_pipes() const {
        return state_ == v1::SESSION_STATE_STARTING || state_ == v1::SESSION_STATE_RUNNING;
    }
    // When its pipes are to be handed over to a reservation; unset: never.
    const std::optional<WallTime>& until() const { return until_; }
    void set_until(std::optional<WallTime> until) { until_ = until; }
    // The reservation of another application whose idle pipes it runs on;
    // empty: none.
    const std::string& borrowed_from() const { return borrowed_from_; }
    void set_borrowed_from(std::string reservation) { borrowed_from_ = std::move(reservation); }
    // Says once per deadline, at `now`, that its pipes go to a reservation
    // at `until`.
    void warn_of_handover(WallTime now);
    // What it was opened with, as accepted (its application and reservation set).
    const v1::OpenSession& request() const { return setup_.request; }
    // Its reservation ended: it runs on, on pipes like any session's.
    void outlive_reservation() { setup_.request.clear_reservation(); }
    const core::Config& config() const { return setup_.config.configs.front(); }
    const core::ConfigFile& config_file() const { return setup_.config; }

    // The agents it runs on, in placement order.
    std::vector<std::string> agents() const;
    v1::StartSession start_message(const std::string& agent_id,
                                   const std::string& report_endpoint) const;
    // Returns true when this made every render client ready: the session
    // runs, and each client gets peers() before its first frame.
    bool started(const std::string& agent_id, const v1::SessionStarted& started);
    // Where each agent's render client receives, as it said: agent id →
    // its SessionStarted.
    const std::map<std::string, v1::SessionStarted>& render_clients() const { return clients_; }
    // Every channel's inboxes and host, for all the session's render
    // clients alike: each picks the local inbox of a peer on its own host.
    v1::SessionPeers peers() const;

    // Frames on demand: `count` more.
    void request_frames(std::uint32_t count);
    // The camera of the frames planned from now on, moved at `now`; an
    // on-demand session renders one frame with it. Returns the first frame
    // that shows it.
    std::uint64_t set_camera(const core::Camera& camera, TimePoint now);
    // When an on-demand session's camera will have rested after the
    // interactive frames issued: the time to call rest(). None without an
    // interactive quality, for a continuous session (its next frame after
    // the rest is the still), once the still is asked for, or when the last
    // frame issued was at full quality.
    std::optional<TimePoint> still_due() const;
    // At or after still_due(): an on-demand session asks for its still.
    void rest(TimePoint now);
    const core::Camera& camera() const { return setup_.camera; }
    // The `viewers` of a stream of `format` (FrameFormat::text()) took
    // frame `taken` of `destination` (none: the latest published) and have
    // room for a newer one; 0 viewers: the last of them left. A continuous
    // session that viewers watch renders no frame more than one past the
    // newest frame they took, so that it renders no faster than its fastest
    // viewer takes frames; unwatched, as fast as its latency window allows.
    void watched(const std::string& format, std::uint32_t viewers,
                 std::optional<std::uint64_t> taken, int destination = 0);
    // Whether the next frame may be sent at `now`: its latency window has
    // room, a frame is asked for, and a framerate equalizer's pace lets it.
    bool wants_frame(TimePoint now) const;
    // When the framerate equalizers' pace lets the next frame go: a
    // period of their slowest rate after the last frame went; none while
    // they set no pace (no framerate equalizer, or nothing measured yet).
    std::optional<TimePoint> paced_until() const;
    std::size_t frames_under_way() const { return under_way_.size(); }
    // The number of the next frame issued.
    std::uint64_t next_frame() const { return next_frame_; }
    // Frame numbers below this are written in the state store as maybe
    // issued; the server reserves a block more before it issues past it.
    std::uint64_t frames_reserved() const { return frames_reserved_; }
    void reserve_frames(std::uint64_t below) { frames_reserved_ = below; }
    // Plans the next frame; per agent id, its tasks.
    std::map<std::string, v1::FrameTasks> issue(TimePoint now);

    // A final image of a frame under way (its FramePart and payloads);
    // throws std::invalid_argument for one that is not (an unknown frame or
    // destination) or whose size is not the destination's.
    void final_image(const v1::FinalImage& header, transport::FrameMessage image);
    // A render client's report. Returns the frame when this finished it.
    // A report with an error fails the session.
    std::optional<std::uint64_t> report(const std::string& agent_id, const v1::FrameReport& report,
                                        TimePoint now);

    void fail(const std::string& reason);
    void close();

    // The agent `node` (its name), which runs part of the session, was
    // lost at `now`: said in the session's events.
    void lost(const std::string& node, const std::string& why, WallTime now);
    // Its render client on the agent `node` crashed at `now`; the agent
    // lives on.
    void crashed(const std::string& node, const std::string& why, WallTime now);
    // A running session's oldest frame under way that was issued more than
    // `timeout` before `now`, and the agents that have not reported it,
    // in placement order.
    struct Overdue {
        std::uint64_t frame = 0;
        std::vector<std::string> silent;
    };
    std::optional<Overdue> overdue(TimePoint now, std::chrono::milliseconds timeout) const;
    // A frame of it timed out at `now`, `node` the first silent agent.
    void timed_out(const std::string& node, const std::string& why, WallTime now);
    // The session placed again on `placement` after `node` was lost: the
    // frames under way are dropped, none of them published half
    // composited; the images published stay until newer ones come; the
    // next frame issued is the one that would have come next. Starting
    // again: its render clients load the scene where they were placed.
    void replace(const std::string& node, Placement placement, WallTime now);
    // As replace, off the pipes that reservation `reservation` keeps from
    // now on.
    void hand_over(const std::string& reservation, Placement placement, WallTime now);
    // The session going on without the nodes `node` ran: as replace, on
    // `setup`, which holds the compound degraded (core/degrade.hpp) and
    // its request, and `placement` of it; `changes` say what moved. The
    // camera stays where it was; the equalizers start again from their
    // even split.
    void degrade(const std::string& node, SessionSetup setup, Placement placement,
                 const std::vector<std::string>& changes, WallTime now);
    // What happened to it, oldest first: the last `max_events`.
    static constexpr std::size_t max_events = 32;
    const std::deque<v1::SessionEvent>& events() const { return events_; }

    // Channel → the agent its pipe was placed on.
    const std::map<std::string, std::string>& channel_agents() const { return channel_agents_; }
    // Destination index → its latest published image.
    const std::map<int, Published>& published() const { return published_; }
    std::uint64_t frames_done() const { return frames_done_; }
    // Maps the segments that final images from render clients of this host
    // name; the control thread's. It goes with the session, and the
    // segments' memory with it.
    transport::SharedMemoryReader& final_memory() { return *final_memory_; }
    v1::SessionInfo info(bool with_history = false) const;
    const std::deque<v1::FrameReportSummary>& history() const { return history_; }

private:
    struct FrameUnderWay {
        core::FramePlan plan;
        std::map<std::string, double> usage;  // the view equalizers' the plan was made with
        TimePoint issued;
        std::set<std::string> reported;  // agent ids
        std::vector<v1::FrameReport> reports;
        std::map<int, std::shared_ptr<const transport::FrameMessage>> finals;  // by destination
    };

    // The equalizers' step after `frame` finished (session_equalizers.cpp):
    // draw times for the load equalizers, every task's for the framerate
    // ones, every task drawn anew for the view ones; the splits and usage
    // the next frames are planned with go into `summary` too.
    void equalize(const FrameUnderWay& frame, std::span<const core::TaskTime> draws,
                  std::span<const core::TaskTime> busy, std::span<const core::TaskTime> loads,
                  v1::FrameReportSummary& summary);
    // Channel → agent, from the placement.
    void place_channels();
    // Starting again on `placement`, the frames under way dropped; returns
    // where its pipes went, for its events.
    std::string restart(Placement placement);
    void record(v1::SessionEventKind kind, const std::string& node, const std::string& detail,
                WallTime now);
    void finish(FrameUnderWay& frame, TimePoint now);
    // A continuous session whose camera orbits: it moves every frame.
    bool orbiting() const;
    void publish(FrameUnderWay& frame);

    std::string id_;
    SessionSetup setup_;
    Placement placement_;
    std::optional<WallTime> until_;
    std::string borrowed_from_;
    std::optional<WallTime> warned_until_;
    v1::SessionState state_ = v1::SESSION_STATE_STARTING;
    std::string error_;
    std::map<std::string, v1::SessionStarted> clients_;  // agent id → where it receives
    std::map<std::string, std::string> channel_agents_;  // channel → agent id

    std::uint64_t next_frame_ = 0;
    std::uint64_t frames_reserved_ = 0;
    std::uint64_t frames_done_ = 0;
    std::uint64_t requested_ = 0;
    std::map<std::uint64_t, FrameUnderWay> under_way_;
    // Per stream format watched, the newest frame its viewers took (none
    // yet: they hold back nothing).
    std::map<std::string, std::optional<std::uint64_t>> watched_;
    // The last camera move, whether the last frame issued was
    // interactive, and whether its still is asked for.
    std::optional<TimePoint> moved_;
    bool issued_interactive_ = false;
    bool still_asked_ = false;
    std::map<std::string, core::EqualizerSplit> splits_;
    core::LoadHistory load_history_;
    // The config's framerate equalizers (DPlex) and when the last frame went.
    std::vector<core::FramerateEqualizer> framerate_;
    // The config's view equalizers and the usage of leaves they decided last.
    std::vector<core::ViewEqualizer> view_;
    std::map<std::string, double> usage_;
    std::optional<TimePoint> last_issued_;
    std::map<int, Published> published_;
    std::deque<v1::FrameReportSummary> history_;  // the last frames, newest last
    std::deque<TimePoint> finished_at_;
    std::deque<v1::SessionEvent> events_;
    // Replaced since it last ran: its next start is a resume.
    bool replaced_ = false;
    std::unique_ptr<transport::SharedMemoryReader> final_memory_ =
        std::make_unique<transport::SharedMemoryReader>();
};

}  // namespace tessera::server
