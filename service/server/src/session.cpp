#include "tessera/server/session.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tessera/core/default_name.hpp"
#include "tessera/core/frame_plan_proto.hpp"

namespace tessera::server {
namespace {

// How many finished frames the statistics keep.
constexpr std::size_t history_length = 64;

double seconds_between(TimePoint from, TimePoint to) {
    return std::chrono::duration<double>(to - from).count();
}

double length(const core::Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

core::Vec3 cross(const core::Vec3& a, const core::Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// `v` turned about the unit vector `k` by `degrees` (Rodrigues).
core::Vec3 rotated(const core::Vec3& v, const core::Vec3& k, double degrees) {
    const double a = degrees * std::numbers::pi / 180;
    const double dot = k.x * v.x + k.y * v.y + k.z * v.z;
    const core::Vec3 c = cross(k, v);
    const double cs = std::cos(a), sn = std::sin(a);
    return {v.x * cs + c.x * sn + k.x * dot * (1 - cs), v.y * cs + c.y * sn + k.y * dot * (1 - cs),
            v.z * cs + c.z * sn + k.z * dot * (1 - cs)};
}

core::Vec3 unit(const core::Vec3& v) {
    const double len = length(v);
    return {v.x / len, v.y / len, v.z / len};
}

// The camera of frame `n` on a session's fixed path: the start camera
// turned about its focal point and view up by n × degrees.
core::Camera orbit(const core::Camera& start, double degrees) {
    if (degrees == 0 || length(start.view_up) == 0) return start;
    const auto& f = start.focal_point;
    const core::Vec3 v{start.position.x - f.x, start.position.y - f.y, start.position.z - f.z};
    const core::Vec3 r = rotated(v, unit(start.view_up), degrees);
    core::Camera out = start;
    out.position = {f.x + r.x, f.y + r.y, f.z + r.z};
    return out;
}

core::Vec3 from_proto(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

namespace {

bool finite(const core::Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

void check_finite(const core::Vec3& v, const char* field) {
    if (!finite(v)) {
        throw CameraInvalid(
            fmt::format("{}: ({}, {}, {}), expected finite coordinates", field, v.x, v.y, v.z),
            field);
    }
}

// `field`: the request's field that made the distance `d` (before any
// zoom, the position; after it, the zoom).
void check_distance(const core::Vec3& v, const char* field, const char* when) {
    const double d = length(v);
    if (!(d >= min_camera_distance && d <= max_camera_distance)) {
        throw CameraInvalid(fmt::format("{}: the position {} from the focal point {}, "
                                        "expected from {} to {}",
                                        field, d, when, min_camera_distance, max_camera_distance),
                            field);
    }
}

}  // namespace

core::Camera moved_camera(const core::Camera& camera, const v1::SetCamera& request) {
    core::Camera out = camera;
    if (request.has_position()) out.position = from_proto(request.position());
    if (request.has_focal_point()) out.focal_point = from_proto(request.focal_point());
    if (request.has_view_up()) out.view_up = from_proto(request.view_up());
    check_finite(out.position, "position");
    check_finite(out.focal_point, "focal_point");
    check_finite(out.view_up, "view_up");
    const double zoom = request.has_zoom() ? request.zoom() : 1.0;
    if (!(zoom >= 1 / max_zoom_factor && zoom <= max_zoom_factor)) {
        throw CameraInvalid(fmt::format("zoom {}: expected a factor from {} to {}", zoom,
                                        1 / max_zoom_factor, max_zoom_factor),
                            "zoom");
    }
    if (!std::isfinite(request.azimuth())) {
        throw CameraInvalid(fmt::format("azimuth {}: expected finite degrees", request.azimuth()),
                            "azimuth");
    }
    if (!std::isfinite(request.elevation())) {
        throw CameraInvalid(
            fmt::format("elevation {}: expected finite degrees", request.elevation()), "elevation");
    }
    const auto& f = out.focal_point;
    core::Vec3 v{out.position.x - f.x, out.position.y - f.y, out.position.z - f.z};
    check_distance(v, "position", "before the move");
    const core::Vec3 right = cross(core::Vec3{-v.x, -v.y, -v.z}, out.view_up);
    if (!(length(right) > 0)) {
        throw CameraInvalid(
            "view_up: zero or along the view direction, expected a direction across it", "view_up");
    }
    v = rotated(v, unit(out.view_up), request.azimuth());
    // The right axis after the azimuth turn: elevation tilts the view up
    // with the position so that the two stay at right angles.
    const core::Vec3 k = unit(cross(core::Vec3{-v.x, -v.y, -v.z}, out.view_up));
    // Positive elevation raises the position: a turn against the right axis.
    v = rotated(v, k, -request.elevation());
    out.view_up = rotated(out.view_up, k, -request.elevation());
    const core::Vec3 zoomed{v.x / zoom, v.y / zoom, v.z / zoom};
    check_distance(zoomed, "zoom", "after the zoom");
    out.position = {f.x + zoomed.x, f.y + zoomed.y, f.z + zoomed.z};
    check_finite(out.position, "position");
    return out;
}

Session::Session(std::string id, SessionSetup setup, Placement placement)
    : id_(std::move(id)), setup_(std::move(setup)), placement_(std::move(placement)) {
    next_frame_ = frames_reserved_ = setup_.first_frame;
    place_channels();
    framerate_ = core::framerate_equalizers(setup_.config.configs.front());
    view_ = core::view_equalizers(setup_.config.configs.front());
    if (!setup_.request.continuous()) requested_ = 1;  // the first frame, then on demand
}

void Session::place_channels() {
    // Channels are named as the planner names them, so that every plan's
    // channels find the agent their pipe was placed on.
    channel_agents_.clear();
    const core::Config& config = setup_.config.configs.front();
    std::size_t channels = 0;
    for (std::size_t n = 0; n < config.nodes.size(); ++n) {
        const auto& node = config.nodes[n];
        for (std::size_t p = 0; p < node.pipes.size(); ++p) {
            const auto& pipe = node.pipes[p];
            const std::string node_name = core::default_name(node.name, "node", n);
            const std::string pipe_name = core::default_name(pipe.name, "pipe", p);
            const auto placed = std::find_if(
                placement_.pipes.begin(), placement_.pipes.end(), [&](const PipePlacement& pp) {
                    return pp.node == node_name && pp.pipe == pipe_name;
                });
            if (placed == placement_.pipes.end()) {
                throw std::invalid_argument("session " + id_ + ": pipe " + node_name + "/" +
                                            pipe_name + " was not placed");
            }
            for (const auto& window : pipe.windows) {
                for (const auto& channel : window.channels) {
                    channel_agents_[core::default_name(channel.name, "channel", channels++)] =
                        placed->agent_id;
                }
            }
        }
    }
}

std::vector<std::string> Session::agents() const {
    std::vector<std::string> ids;
    for (const auto& p : placement_.pipes) {
        if (std::find(ids.begin(), ids.end(), p.agent_id) == ids.end()) ids.push_back(p.agent_id);
    }
    return ids;
}

v1::StartSession Session::start_message(const std::string& agent_id,
                                        const std::string& report_endpoint) const {
    const auto& r = setup_.request;
    v1::StartSession start;
    start.set_session_id(id_);
    start.set_config_name(r.config_name());
    start.set_config_text(r.config_text());
    start.set_scene_name(r.scene_name());
    start.set_scene_json(r.scene_json());
    start.set_scene_directory(r.scene_directory());
    start.set_color_codec(r.color_codec().empty() ? "lz4" : r.color_codec());
    start.set_depth_codec(r.depth_codec().empty() ? "raw" : r.depth_codec());
    start.set_report_endpoint(report_endpoint);
    start.set_max_message_bytes(setup_.max_part_bytes);
    if (r.has_interactive()) *start.mutable_interactive() = r.interactive();
    for (const auto& p : placement_.pipes) {
        if (p.agent_id != agent_id) continue;
        auto* assignment = start.add_pipes();
        assignment->set_node(p.node);
        assignment->set_pipe(p.pipe);
        assignment->set_pipe_index(static_cast<std::uint32_t>(p.pipe_index));
    }
    return start;
}

bool Session::started(const std::string& agent_id, const v1::SessionStarted& started) {
    const auto ids = agents();
    if (std::find(ids.begin(), ids.end(), agent_id) == ids.end()) {
        throw std::invalid_argument("agent " + agent_id + " runs no part of session " + id_);
    }
    if (state_ != v1::SESSION_STATE_STARTING) return false;
    if (started.inbox_endpoint().empty()) {
        throw std::invalid_argument("agent " + agent_id + " started session " + id_ +
                                    " without an inbox");
    }
    clients_[agent_id] = started;
    if (clients_.size() < ids.size()) return false;
    state_ = v1::SESSION_STATE_RUNNING;
    if (replaced_) {
        record(v1::SESSION_EVENT_KIND_RESUMED, {}, "running again", WallClock::now());
        replaced_ = false;
    }
    return true;
}

v1::SessionPeers Session::peers() const {
    v1::SessionPeers peers;
    peers.set_session_id(id_);
    for (const auto& [channel, agent] : channel_agents_) {
        const v1::SessionStarted& client = clients_.at(agent);
        (*peers.mutable_channel_inboxes())[channel] = client.inbox_endpoint();
        if (!client.local_inbox_endpoint().empty() && !client.host().empty()) {
            (*peers.mutable_channel_local_inboxes())[channel] = client.local_inbox_endpoint();
            (*peers.mutable_channel_hosts())[channel] = client.host();
        }
    }
    return peers;
}

void Session::request_frames(std::uint32_t count) { requested_ += count; }

std::uint64_t Session::set_camera(const core::Camera& camera, TimePoint now) {
    setup_.camera = camera;
    moved_ = now;
    if (!setup_.request.continuous()) requested_ = std::max<std::uint64_t>(requested_, 1);
    return next_frame_;
}

void Session::watched(const std::string& format, std::uint32_t viewers,
                      std::optional<std::uint64_t> taken, int destination) {
    if (viewers == 0) {
        watched_.erase(format);
        return;
    }
    // Viewers new to the format take the latest frame: it is answered at once.
    const auto latest = published_.find(destination);
    auto& newest = watched_[format];
    if (taken) {
        newest = taken;
    } else if (latest != published_.end()) {
        newest = latest->second.frame;
    } else {
        newest.reset();
    }
}

std::optional<TimePoint> Session::paced_until() const {
    std::optional<double> rate;
    for (const auto& equalizer : framerate_) {
        if (const auto r = equalizer.max_rate()) rate = std::min(rate.value_or(*r), *r);
    }
    if (!rate || !last_issued_) return std::nullopt;
    return *last_issued_ + std::chrono::duration_cast<TimePoint::duration>(
                               std::chrono::duration<double>(1 / *rate));
}

bool Session::wants_frame(TimePoint now) const {
    if (state_ != v1::SESSION_STATE_RUNNING) return false;
    if (under_way_.size() > setup_.latency) return false;
    if (const auto due = paced_until(); due && now < *due) return false;
    if (requested_ > 0) return true;
    if (!setup_.request.continuous()) return false;
    // The viewers' pace: one frame past the newest one the fastest took
    // (which it holds for its client while the client draws the one
    // before), ready when it asks again.
    std::optional<std::uint64_t> taken;
    for (const auto& [format, frame] : watched_) {
        if (!frame) return true;
        taken = std::max(taken.value_or(0), *frame);
    }
    return !taken || next_frame_ <= *taken + 1;
}

bool Session::orbiting() const {
    return setup_.request.continuous() && setup_.request.orbit_degrees_per_frame() != 0;
}

// A continuous session needs no asking: its next frame after the rest is
// the still.
std::optional<TimePoint> Session::still_due() const {
    if (!setup_.request.has_interactive() || setup_.request.continuous() || !issued_interactive_ ||
        still_asked_ || !moved_) {
        return std::nullopt;
    }
    return *moved_ + setup_.rest;
}

void Session::rest(TimePoint now) {
    const auto due = still_due();
    if (!due || now < *due) return;
    requested_ = std::max<std::uint64_t>(requested_, 1);
    still_asked_ = true;
}

std::map<std::string, v1::FrameTasks> Session::issue(TimePoint now) {
    core::PlanRequest request;
    const bool interactive =
        setup_.request.has_interactive() && (orbiting() || (moved_ && now - *moved_ < setup_.rest));
    if (interactive) {
        request.interactive = true;
        request.resolution_scale = setup_.resolution_scale;
    }
    issued_interactive_ = interactive;
    still_asked_ = false;
    request.frame = next_frame_;
    request.camera =
        orbit(setup_.camera, setup_.request.orbit_degrees_per_frame() * double(next_frame_));
    if (setup_.request.width() > 0 && setup_.request.height() > 0) {
        request.window =
            core::PixelViewport{0, 0, int(setup_.request.width()), int(setup_.request.height())};
    }
    request.splits = splits_;
    request.usage = usage_;
    request.data = setup_.data;
    request.destination_depth = setup_.destination_depth;
    FrameUnderWay frame;
    frame.plan = core::plan_frame(setup_.config, request);
    frame.usage = usage_;
    frame.issued = now;
    const auto consumers = core::frame_consumers(frame.plan);
    std::map<std::string, v1::FrameTasks> tasks;
    for (const auto& agent : agents()) {
        v1::FrameTasks& t = tasks[agent];
        t.set_session_id(id_);
        *t.mutable_plan() =
            core::to_proto(frame.plan, consumers, [&](const core::ChannelPlan& channel) {
                const auto found = channel_agents_.find(channel.channel);
                return found != channel_agents_.end() && found->second == agent;
            });
    }
    under_way_.emplace(next_frame_, std::move(frame));
    last_issued_ = now;
    ++next_frame_;
    if (requested_ > 0) --requested_;
    return tasks;
}

void Session::final_image(const v1::FinalImage& header, transport::FrameMessage image) {
    const std::uint64_t number = header.frame().frame_number();
    auto found = under_way_.find(number);
    if (found == under_way_.end()) {
        throw std::invalid_argument("session " + id_ + ": final image of frame " +
                                    std::to_string(number) + ", which is not under way");
    }
    const int destination = header.destination();
    if (destination < 0 || std::size_t(destination) >= found->second.plan.destinations.size()) {
        throw std::invalid_argument("session " + id_ + ": final image of destination " +
                                    std::to_string(destination) + ", the plan has " +
                                    std::to_string(found->second.plan.destinations.size()));
    }
    const auto& size = found->second.plan.destinations[std::size_t(destination)].size;
    const auto& v = image.header.viewport();
    if (v.x() != 0 || v.y() != 0 || v.w() != size.w || v.h() != size.h) {
        throw std::invalid_argument(
            "session " + id_ + ": final image of destination " + std::to_string(destination) +
            " is " + std::to_string(v.w()) + "x" + std::to_string(v.h()) + " at " +
            std::to_string(v.x()) + "," + std::to_string(v.y()) + ", expected " +
            std::to_string(size.w) + "x" + std::to_string(size.h) + " at 0,0");
    }
    // A stereo destination sends both eyes; the stream shows the left one.
    if (header.eye() == v1::EYE_RIGHT && found->second.finals.count(destination)) return;
    found->second.finals[destination] =
        std::make_shared<const transport::FrameMessage>(std::move(image));
    publish(found->second);
}

void Session::publish(FrameUnderWay& frame) {
    const auto& plan = frame.plan;
    auto in_barrier = [&](const std::string& channel) -> const std::vector<std::string>* {
        for (const auto& barrier : plan.swap_barriers) {
            if (std::find(barrier.begin(), barrier.end(), channel) != barrier.end()) {
                return &barrier;
            }
        }
        return nullptr;
    };
    auto arrived = [&](const std::string& channel) {
        for (const auto& [d, image] : frame.finals) {
            if (plan.destinations[std::size_t(d)].channel == channel) return true;
        }
        // A barrier member that is no destination of this frame holds
        // nothing back.
        return std::none_of(plan.destinations.begin(), plan.destinations.end(),
                            [&](const core::Destination& dd) { return dd.channel == channel; });
    };
    for (auto& [d, image] : frame.finals) {
        const auto* barrier = in_barrier(plan.destinations[std::size_t(d)].channel);
        if (barrier && !std::all_of(barrier->begin(), barrier->end(), arrived)) continue;
        auto& latest = published_[d];
        if (latest.image && latest.frame >= plan.frame) continue;
        latest = Published{plan.frame, image, plan.interactive};
    }
}

std::optional<std::uint64_t> Session::report(const std::string& agent_id,
                                             const v1::FrameReport& report, TimePoint now) {
    auto found = under_way_.find(report.frame());
    if (found == under_way_.end()) {
        throw std::invalid_argument("session " + id_ + ": report of frame " +
                                    std::to_string(report.frame()) + ", which is not under way");
    }
    if (!report.error().empty()) {
        fail("frame " + std::to_string(report.frame()) + " failed on '" + report.client() +
             "': " + report.error());
        return std::nullopt;
    }
    FrameUnderWay& frame = found->second;
    if (!frame.reported.insert(agent_id).second) {
        throw std::invalid_argument("session " + id_ + ": agent " + agent_id + " reported frame " +
                                    std::to_string(report.frame()) + " twice");
    }
    frame.reports.push_back(report);
    if (frame.reported.size() < agents().size()) return std::nullopt;
    const std::uint64_t number = report.frame();
    finish(frame, now);
    under_way_.erase(found);
    return number;
}

void Session::finish(FrameUnderWay& frame, TimePoint now) {
    const core::FramePlan& plan = frame.plan;
    std::map<std::string, std::size_t> channel_index;
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        channel_index[plan.channels[c].channel] = c;
    }
    v1::FrameReportSummary summary;
    summary.set_frame(plan.frame);
    summary.set_seconds(seconds_between(frame.issued, now));
    summary.set_interactive(plan.interactive);
    // Per stage, the busiest channel's time: channels run in parallel.
    std::map<std::string, std::map<std::string, double>> stages;
    std::vector<core::TaskTime> times;  // of the draws, for the load equalizers
    std::vector<core::TaskTime> busy;   // of every task, for the framerate equalizers
    std::vector<core::TaskTime> loads;  // of every task drawn anew, for the view equalizers
    std::uint64_t bytes = 0;
    for (const auto& r : frame.reports) {
        std::map<std::string, std::size_t> next_task;
        for (const auto& t : r.tasks()) {
            auto& per = stages[t.kind()];
            per[t.channel()] += t.seconds();
            stages["compress"][t.channel()] += t.compress_seconds();
            stages["wait"][t.channel()] += t.wait_seconds();
            bytes += t.bytes_sent();
            auto& channel = (*summary.mutable_channels())[t.channel()];
            auto& own = *channel.mutable_stages();
            own[t.kind()] += t.seconds();
            if (t.kind() == "readback") own["compress"] += t.compress_seconds();
            if (t.kind() == "assemble") own["wait"] += t.wait_seconds();
            channel.set_bytes(channel.bytes() + t.bytes_sent());
            const auto c = channel_index.find(t.channel());
            if (c != channel_index.end()) {
                busy.push_back({c->second, t.task(), t.seconds() + t.compress_seconds()});
                if (t.kind() != "draw" || !t.unchanged()) loads.push_back(busy.back());
            }
            if (t.kind() == "draw" && c != channel_index.end() && !t.unchanged()) {
                times.push_back({c->second, t.task(), t.seconds()});
                (*summary.mutable_channel_draw())[t.channel()] += t.seconds();
            }
        }
        stages["decompress"][r.client()] += r.decompress_seconds();
        stages["final"][r.client()] += r.final_seconds();
    }
    for (const auto& [stage, per] : stages) {
        double busiest = 0;
        for (const auto& [who, s] : per) busiest = std::max(busiest, s);
        (*summary.mutable_stages())[stage] = busiest;
    }
    summary.set_bytes(bytes);
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (task.kind != core::TaskKind::draw) continue;
            auto* share = summary.add_shares();
            share->set_channel(channel.channel);
            share->set_destination(static_cast<std::uint32_t>(task.destination));
            const auto& v = task.destination_viewport;
            share->mutable_viewport()->set_x(v.x);
            share->mutable_viewport()->set_y(v.y);
            share->mutable_viewport()->set_w(v.w);
            share->mutable_viewport()->set_h(v.h);
            share->mutable_range()->set_start(task.range.start);
            share->mutable_range()->set_end(task.range.end);
            share->set_eye(task.eye == core::Eye::left    ? v1::EYE_LEFT
                           : task.eye == core::Eye::right ? v1::EYE_RIGHT
                                                          : v1::EYE_CYCLOP);
        }
    }
    equalize(frame, times, busy, loads, summary);
    publish(frame);
    ++frames_done_;
    history_.push_back(std::move(summary));
    if (history_.size() > history_length) history_.pop_front();
    finished_at_.push_back(now);
    if (finished_at_.size() > history_length) finished_at_.pop_front();
}

void Session::fail(const std::string& reason) {
    if (state_ == v1::SESSION_STATE_FAILED || state_ == v1::SESSION_STATE_CLOSED) return;
    state_ = v1::SESSION_STATE_FAILED;
    error_ = reason;
    under_way_.clear();
}

void Session::close() {
    state_ = v1::SESSION_STATE_CLOSED;
    under_way_.clear();
}

google::protobuf::Timestamp to_timestamp(WallTime time) {
    return google::protobuf::util::TimeUtil::NanosecondsToTimestamp(
        std::chrono::duration_cast<std::chrono::nanoseconds>(time.time_since_epoch()).count());
}

WallTime to_wall(const google::protobuf::Timestamp& time) {
    return WallTime(std::chrono::duration_cast<WallClock::duration>(
        std::chrono::nanoseconds(google::protobuf::util::TimeUtil::TimestampToNanoseconds(time))));
}

v1::SessionInfo setup_info(const std::string& id, const SessionSetup& setup) {
    v1::SessionInfo info;
    info.set_session_id(id);
    info.set_latency(setup.latency);
    info.set_application(setup.request.application());
    info.set_reservation(setup.request.reservation());
    info.set_config_name(setup.request.config_name());
    info.set_share_pipes(setup.request.share_pipes());
    info.set_on_lost_agent(setup.request.on_lost_agent());
    info.set_config_text(setup.request.config_text());
    return info;
}

v1::SessionInfo Session::info(bool with_history) const {
    v1::SessionInfo info = setup_info(id_, setup_);
    info.set_state(state_);
    info.set_error(error_);
    info.set_frames_done(frames_done_);
    if (until_) *info.mutable_until() = to_timestamp(*until_);
    info.set_borrowed_from(borrowed_from_);
    for (const auto& agent : agents()) info.add_agents(agent);
    if (finished_at_.size() >= 2) {
        const double span = seconds_between(finished_at_.front(), finished_at_.back());
        if (span > 0) info.set_frames_per_second(double(finished_at_.size() - 1) / span);
    }
    if (!history_.empty()) *info.mutable_last_frame() = history_.back();
    for (const auto& event : events_) *info.add_events() = event;
    if (with_history) {
        for (const auto& frame : history_) *info.add_history() = frame;
    }
    return info;
}

}  // namespace tessera::server
