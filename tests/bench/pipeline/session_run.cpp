#include "session_run.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "api_call.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::bench {
namespace {

namespace fs = std::filesystem;
namespace v1 = tessera::v1;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// The frames the server's history holds (session.cpp's history_length).
constexpr std::size_t history_length = 64;
// The longest a frame request may wait (the API's bound on timeout_ms).
constexpr milliseconds longest_frame_wait{60000};
// Polling faster than this loads the server more than it helps.
constexpr milliseconds min_poll{40};

std::string read_text(const fs::path& file, const char* what) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot open the " + what);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

template <class Out>
Out call(const Api& api, const std::string& method, const std::string& target,
         const std::string& body = {}) {
    return api_call<Out>(api.port, api.token, method, target, body);
}

v1::SessionState state_of(const std::string& name) {
    for (auto state :
         {v1::SESSION_STATE_QUEUED, v1::SESSION_STATE_STARTING, v1::SESSION_STATE_RUNNING,
          v1::SESSION_STATE_FAILED, v1::SESSION_STATE_CLOSED}) {
        std::string text =
            v1::SessionState_Name(state).substr(std::string("SESSION_STATE_").size());
        for (auto& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (text == name) return state;
    }
    return v1::SESSION_STATE_UNSPECIFIED;
}

struct Poll {
    v1::SessionInfo info;
    Clock::time_point at;  // half way through the requests
};

// The session's state and its frame history, as the HTTP API gives them.
Poll poll(const Api& api, const std::string& id) {
    const auto sent = Clock::now();
    const auto session = call<v1::Session>(api, "GET", "/v1/sessions/" + id);
    const auto stats = call<v1::SessionStats>(api, "GET", "/v1/sessions/" + id + "/stats");
    const auto received = Clock::now();
    Poll out{{}, sent + (received - sent) / 2};
    out.info.set_session_id(id);
    out.info.set_state(state_of(session.state()));
    out.info.set_error(session.error());
    out.info.set_frames_done(stats.frames_done());
    for (const auto& frame : stats.frames()) *out.info.add_history() = frame;
    if (stats.frames_size() > 0)
        *out.info.mutable_last_frame() = stats.frames(stats.frames_size() - 1);
    return out;
}

void collect(const v1::SessionInfo& info, std::map<std::uint64_t, FrameRecord>& frames) {
    for (const auto& h : info.history()) {
        if (frames.contains(h.frame())) continue;
        FrameRecord r;
        r.frame = h.frame();
        r.seconds = h.seconds();
        r.stages = {h.stages().begin(), h.stages().end()};
        r.bytes = h.bytes();
        r.channel_draw = {h.channel_draw().begin(), h.channel_draw().end()};
        r.splits = {h.splits().begin(), h.splits().end()};
        frames.emplace(r.frame, std::move(r));
    }
}

// The newest frame the server finished, if any.
std::optional<std::uint64_t> newest(const v1::SessionInfo& info) {
    if (info.frames_done() == 0) return std::nullopt;
    return info.last_frame().frame();
}

class OpenedSession {
public:
    OpenedSession(const Api& api, const SessionSpec& spec, bool continuous = true) : api_(api) {
        nlohmann::json body = {{"config_text", read_text(spec.config, "config")},
                               {"scene_inline", read_text(spec.scene, "scene")},
                               {"width", spec.width},
                               {"height", spec.height},
                               {"continuous", continuous}};
        if (continuous) body["orbit_degrees_per_frame"] = spec.orbit_degrees_per_frame;
        if (const auto& q = spec.interactive) {
            body["interactive"] = {{"resolution_scale", q->resolution_scale},
                                   {"lod", q->lod},
                                   {"sample_distance_scale", q->sample_distance_scale},
                                   {"still_after_ms", q->still_after_ms}};
        }
        if (!spec.camera.empty()) body["camera"] = spec.camera;
        if (!spec.color_codec.empty()) body["codec"] = spec.color_codec;
        if (!spec.depth_codec.empty()) body["depth_codec"] = spec.depth_codec;
        if (spec.latency) body["latency"] = *spec.latency;
        id_ = call<v1::Session>(api, "POST", "/v1/sessions", body.dump()).id();
    }

    ~OpenedSession() {
        try {
            (void)call<v1::Session>(api_, "DELETE", "/v1/sessions/" + id_);
        } catch (const std::exception& e) {
            spdlog::warn("close {}: {}", id_, e.what());
        }
    }
    OpenedSession(const OpenedSession&) = delete;
    OpenedSession& operator=(const OpenedSession&) = delete;

    const std::string& id() const { return id_; }

private:
    Api api_;
    std::string id_;
};

void check_state(const v1::SessionInfo& info, const SessionSpec& spec) {
    if (info.state() == v1::SESSION_STATE_FAILED || info.state() == v1::SESSION_STATE_CLOSED) {
        throw std::runtime_error(fmt::format(
            "session {} of {}: {}{}", info.session_id(), spec.config.filename().string(),
            info.state() == v1::SESSION_STATE_FAILED ? "failed: " : "closed by the server",
            info.error()));
    }
}

}  // namespace

SessionResult run_session(const Api& api, const SessionSpec& spec, const RunTiming& timing,
                          const CpuProbe& cpu) {
    const OpenedSession session(api, spec);
    const std::string what =
        fmt::format("session {} of {}", session.id(), spec.config.filename().string());
    SessionResult result;

    // Started: the first frame finished.
    const auto opened = Clock::now();
    Poll p = poll(api, session.id());
    while (p.info.frames_done() == 0) {
        check_state(p.info, spec);
        if (Clock::now() - opened > timing.start_timeout) {
            throw std::runtime_error(
                fmt::format("{}: no frame within {} ms", what, timing.start_timeout.count()));
        }
        std::this_thread::sleep_for(timing.poll);
        p = poll(api, session.id());
    }
    collect(p.info, result.frames);

    // Waits `length` from `from`, polling, and returns the last poll; throws
    // when the session fails or finishes no frame for too long.
    const auto watch = [&](Clock::time_point from, std::chrono::duration<double> length,
                           std::uint64_t frames_from, std::uint64_t min_frames) {
        Poll last = p;
        auto progress = Clock::now();
        std::uint64_t done = last.info.frames_done();
        auto interval = timing.poll;
        while (last.at - from < length || last.info.frames_done() - frames_from < min_frames) {
            std::this_thread::sleep_for(interval);
            const Poll before = last;
            last = poll(api, session.id());
            // Polls come while the history still holds the frames since the
            // last one: half its length at the rate just seen.
            const double rate =
                double(last.info.frames_done() - before.info.frames_done()) /
                std::max(1e-3, std::chrono::duration<double>(last.at - before.at).count());
            interval = std::clamp(milliseconds(std::int64_t(1000.0 * double(history_length) / 2 /
                                                            std::max(rate, 1.0))),
                                  min_poll, timing.poll);
            check_state(last.info, spec);
            collect(last.info, result.frames);
            if (last.info.frames_done() != done) {
                done = last.info.frames_done();
                progress = Clock::now();
            } else if (Clock::now() - progress > timing.stall_timeout) {
                throw std::runtime_error(fmt::format("{}: no frame for {} ms after frame {}", what,
                                                     timing.stall_timeout.count(), done));
            }
        }
        return last;
    };

    p = watch(p.at, timing.warmup, 0, 0);
    const Poll start = p;
    const CpuTimes cpu_start = cpu ? cpu() : CpuTimes{};
    const Poll end = watch(start.at, timing.measure, start.info.frames_done(), timing.min_frames);
    const CpuTimes cpu_end = cpu ? cpu() : CpuTimes{};

    result.window_frames = end.info.frames_done() - start.info.frames_done();
    result.window_seconds = std::chrono::duration<double>(end.at - start.at).count();
    result.fps =
        result.window_seconds > 0 ? double(result.window_frames) / result.window_seconds : 0;
    if (result.window_frames > 0) {
        result.server_cpu_ms =
            (cpu_end.server - cpu_start.server) * 1000 / double(result.window_frames);
        result.agents_cpu_ms =
            (cpu_end.agents - cpu_start.agents) * 1000 / double(result.window_frames);
    }
    const auto first = newest(start.info);
    const auto last = newest(end.info);
    std::uint64_t bytes = 0;
    for (const auto& [number, frame] : result.frames) {
        if ((first && number <= *first) || !last || number > *last) continue;
        ++result.sampled;
        bytes += frame.bytes;
        result.frame_ms += frame.seconds;
        for (const auto& [stage, seconds] : frame.stages) result.stages_ms[stage] += seconds;
    }
    if (result.sampled > 0) {
        for (auto& [stage, sum] : result.stages_ms) sum = sum * 1000 / double(result.sampled);
        result.bytes_per_frame = double(bytes) / double(result.sampled);
        result.frame_ms = result.frame_ms * 1000 / double(result.sampled);
    }
    return result;
}

StillResult measure_still(const Api& api, const SessionSpec& spec, int moves,
                          const RunTiming& timing) {
    const OpenedSession session(api, spec, false);
    server::HttpClient client("127.0.0.1", api.port, timing.start_timeout);
    client.set_bearer(api.token);
    const std::string prefix = "/v1/sessions/" + session.id();
    // The first frame newer than `after`, as a viewer gets it; its number.
    const auto frame_after = [&](std::optional<std::uint64_t> after) {
        const auto response = client.send(
            "GET", prefix + "/frame.jpg" +
                       (after ? "?after=" + std::to_string(*after) +
                                    "&timeout_ms=" + std::to_string(timing.stall_timeout.count())
                              : "?timeout_ms=" + std::to_string(longest_frame_wait.count())));
        const auto number = server::header(response, "Tessera-Frame");
        if (response.status != 200 || !number) {
            throw std::runtime_error(fmt::format("session {}: GET frame.jpg: {} {}", session.id(),
                                                 response.status, response.body));
        }
        return std::stoull(*number);
    };
    std::uint64_t shown = frame_after(std::nullopt);
    const auto move = [&] {
        const auto response =
            client.send("PUT", prefix + "/camera",
                        nlohmann::json{{"azimuth", spec.orbit_degrees_per_frame}}.dump());
        if (response.status != 200) {
            throw std::runtime_error(fmt::format("session {}: PUT camera: {} {}", session.id(),
                                                 response.status, response.body));
        }
        return Clock::now();
    };
    StillResult result;
    Clock::time_point moved;
    for (int m = 0; m < moves; ++m) {
        moved = move();
        shown = frame_after(shown);
        result.moving_frame_ms +=
            std::chrono::duration<double, std::milli>(Clock::now() - moved).count();
    }
    result.moving_frame_ms /= std::max(1, moves);
    result.still_frame = frame_after(shown);
    result.still_ms = std::chrono::duration<double, std::milli>(Clock::now() - moved).count();
    // The frame after the rest must be the full-quality one.
    const Poll p = poll(api, session.id());
    for (const auto& h : p.info.history()) {
        if (h.frame() == result.still_frame && h.interactive()) {
            throw std::runtime_error(
                fmt::format("session {}: frame {} after the rest was drawn "
                            "at the interactive quality",
                            session.id(), result.still_frame));
        }
    }
    return result;
}

void wait_for_free_pipes(const Api& api, milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (true) {
        int held = 0;
        const auto nodes = call<v1::ListNodesResponse>(api, "GET", "/v1/nodes");
        for (const auto& node : nodes.nodes()) {
            for (const auto& pipe : node.pipes()) held += pipe.state() == "busy";
        }
        if (held == 0) return;
        if (Clock::now() >= deadline) {
            throw std::runtime_error(
                fmt::format("port {}: {} pipe(s) still held {} ms after their session closed",
                            api.port, held, timeout.count()));
        }
        std::this_thread::sleep_for(milliseconds(50));
    }
}

}  // namespace tessera::bench
