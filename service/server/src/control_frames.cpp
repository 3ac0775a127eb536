// The frames of running sessions: cameras moved, tasks sent to the render
// clients at the pace their latency and viewers allow, pipes shared in
// turns, reports and final images received, and published frames handed
// to the frame broker.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "control_impl.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/transport/message.hpp"
#include "tessera/transport/shared_memory.hpp"

namespace tessera::server {

// A camera that moves with every mouse event is written once a period,
// not once an event.
void ControlServer::Impl::persist_moved_cameras() {
    for (const auto& id : std::exchange(camera_moved, {})) {
        if (const auto s = sessions.find(id); s != sessions.end()) {
            const auto state = s->second.state();
            if (state != v1::SESSION_STATE_FAILED && state != v1::SESSION_STATE_CLOSED) {
                persist(s->second);
            }
            continue;
        }
        const auto q = std::find_if(queue.begin(), queue.end(),
                                    [&](const Queued& queued) { return queued.id == id; });
        if (q != queue.end()) persist(*q);
    }
}

void ControlServer::Impl::set_camera(const zmq::message_t& peer, const Caller& caller,
                                     const v1::SetCamera& request, TimePoint now) {
    if (Queued* queued = queued_of(caller, request.session_id())) {
        try {
            queued->setup.camera = moved_camera(queued->setup.camera, request);
        } catch (const CameraInvalid& e) {
            refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what(), e.field());
            return;
        }
        camera_moved.insert(queued->id);
        auto answer = envelope();
        answer.mutable_camera_set()->set_session_id(queued->id);
        *answer.mutable_camera_set()->mutable_camera() = to_spec(queued->setup.camera);
        reply(peer, answer);
        return;
    }
    Session* session = session_of(peer, caller, request.session_id());
    if (!session) return;
    if (session->state() == v1::SESSION_STATE_FAILED ||
        session->state() == v1::SESSION_STATE_CLOSED) {
        refuse(peer, v1::REFUSAL_CODE_SESSION_ENDED,
               "session " + session->id() + " is " +
                   (session->state() == v1::SESSION_STATE_FAILED ? "failed" : "closed"));
        return;
    }
    core::Camera camera;
    try {
        camera = moved_camera(session->camera(), request);
    } catch (const CameraInvalid& e) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what(), e.field());
        return;
    }
    const std::uint64_t frame = session->set_camera(camera, now);
    camera_moved.insert(session->id());
    if (session->state() == v1::SESSION_STATE_RUNNING) pump(*session, now);
    auto answer = envelope();
    auto* set = answer.mutable_camera_set();
    set->set_session_id(session->id());
    set->set_frame(frame);
    *set->mutable_camera() = to_spec(camera);
    reply(peer, answer);
}

// Sends frames while the session's latency window allows, or, when it
// shares its pipes, while it is its turn.
void ControlServer::Impl::pump(Session& session, TimePoint now) {
    if (turns.has(session.id())) {
        take_turns(now);
        return;
    }
    while (session.wants_frame(now) && issue_frame(session, now)) {
    }
}

void ControlServer::Impl::send_due_frames(TimePoint now) {
    for (auto& [id, session] : sessions) {
        if (session.state() != v1::SESSION_STATE_RUNNING) continue;
        const auto still = session.still_due();
        if (still && now >= *still) {
            session.rest(now);
            pump(session, now);
            continue;
        }
        // A frame held back by its framerate equalizer's pace, now due.
        const auto paced = session.paced_until();
        if (paced && now >= *paced) pump(session, now);
    }
}

std::chrono::milliseconds ControlServer::Impl::wait_before(TimePoint now) const {
    auto wait = poll_period;
    for (const auto& [id, session] : sessions) {
        if (session.state() != v1::SESSION_STATE_RUNNING) continue;
        const auto until = [&](TimePoint due) {
            // Rounded up: a wait that ends just before it is due would
            // wake the loop once more for nothing.
            const auto left = std::chrono::ceil<std::chrono::milliseconds>(due - now);
            wait = std::clamp(left, std::chrono::milliseconds(0), wait);
        };
        if (const auto still = session.still_due()) until(*still);
        // A paced frame that will go then; one the latency window holds
        // back goes when a report makes room.
        if (const auto paced = session.paced_until(); paced && session.wants_frame(*paced)) {
            until(*paced);
        }
    }
    return wait;
}

// False when the session failed at it.
bool ControlServer::Impl::issue_frame(Session& session, TimePoint now) {
    // Frame numbers are written a block ahead, before any is issued: a
    // session resumed after a kill starts past every number it issued,
    // for one write per block, not one per frame.
    if (session.next_frame() >= session.frames_reserved()) {
        session.reserve_frames(session.next_frame() + frame_number_block);
        persist(session);
    }
    try {
        auto tasks = session.issue(now);
        auto& sockets = task_sockets.at(session.id());
        for (auto& [agent_id, message] : tasks) {
            transport::send(sockets.at(agent_id),
                            transport::Message<v1::FrameTasks>{std::move(message), {}, {}});
        }
        return true;
    } catch (const std::exception& e) {
        fail_session(session, std::string("cannot send the next frame: ") + e.what());
        return false;
    }
}

// Issues the frames of the sessions that share pipes, a turn at a time,
// until none may go. A session failing meanwhile leaves the turns and
// asks again; the loop here answers that.
void ControlServer::Impl::take_turns(TimePoint now) {
    if (taking_turns) return;
    taking_turns = true;
    for (;;) {
        std::map<std::string, TurnState> states;
        for (const auto& id : turns.sessions()) {
            const Session& s = sessions.at(id);
            states[id] = {s.state() == v1::SESSION_STATE_RUNNING && s.wants_frame(now),
                          s.frames_under_way() > 0};
        }
        const auto picked = turns.next(states);
        if (picked.empty()) break;
        for (const auto& id : picked) {
            turns.served(id);
            auto found = sessions.find(id);
            if (found != sessions.end() && found->second.state() == v1::SESSION_STATE_RUNNING) {
                (void)issue_frame(found->second, now);
            }
        }
    }
    taking_turns = false;
}

// The frames `session` published since it last did, handed to the
// broker: a pointer each, the pixels stay where they are.
void ControlServer::Impl::hand_over(const Session& session) {
    for (const auto& [destination, shown] : session.published()) {
        frames->publish(session.id(), destination, shown.frame, shown.image, shown.interactive);
    }
}

// The viewers' word on their pace, from the broker's feeds.
void ControlServer::Impl::watches_told(TimePoint now) {
    for (const auto& watch : frames->take_watches()) {
        const auto found = sessions.find(watch.session);
        if (found == sessions.end()) continue;
        found->second.watched(watch.format.text(), watch.viewers, watch.taken, watch.destination);
        pump(found->second, now);
    }
}

void ControlServer::Impl::receive_report(zmq::socket_t& inbox) {
    transport::ReceiveLimits limits;
    limits.max_payloads = transport::max_frame_payloads;
    transport::AnyMessage message;
    try {
        message = transport::receive_any(inbox, limits);
    } catch (const std::exception& e) {
        spdlog::warn("report inbox dropped a message: {}", e.what());
        return;
    }
    // The report inboxes let in render clients of live sessions alone, each
    // known as "SESSION/AGENT" (by its CURVE key, or on the local inbox by
    // its PLAIN password): what one says is only of its own session.
    const std::string sender = message.sender;
    const auto slash = sender.find('/');
    const std::string from_session = sender.substr(0, slash);
    const std::string from_agent = slash == std::string::npos ? "" : sender.substr(slash + 1);
    try {
        if (message.is<v1::FinalImage>()) {
            auto final_image = transport::unpack<v1::FinalImage>(std::move(message));
            const auto& header = final_image.header;
            if (header.frame().session_id() != from_session) {
                throw std::invalid_argument("a final image of session " +
                                            header.frame().session_id() + " from " + sender);
            }
            auto found = sessions.find(header.frame().session_id());
            if (found == sessions.end()) return;  // a session closed meanwhile
            transport::FrameMessage part;
            part.header = header.frame();
            part.payloads = std::move(final_image.payloads);
            if (&inbox == &local_reports) {
                found->second.final_memory().resolve(part);
            } else if (transport::names_shared_memory(part)) {
                throw std::invalid_argument("a final image over TCP that names shared memory");
            }
            if (part.header.color_format() != v1::COLOR_FORMAT_RGBA8 || part.header.depth()) {
                throw std::invalid_argument("a final image must be RGBA8 color only");
            }
            found->second.final_image(header, std::move(part));
            hand_over(found->second);
        } else if (message.is<v1::FrameReport>()) {
            const auto report = transport::unpack<v1::FrameReport>(std::move(message)).header;
            auto found = sessions.find(report.session_id());
            if (found == sessions.end()) return;
            Session& session = found->second;
            if (session.state() != v1::SESSION_STATE_RUNNING) return;
            const Agent* agent = agent_by_name(report.client());
            if (!agent)
                throw std::invalid_argument("report from unknown '" + report.client() + "'");
            if (report.session_id() != from_session || agent->id != from_agent) {
                throw std::invalid_argument("a report of " + report.session_id() + " by '" +
                                            report.client() + "' from " + sender);
            }
            session.report(agent->id, report, Clock::now());
            if (session.state() == v1::SESSION_STATE_FAILED) {
                session_failed(session);
                return;
            }
            pump(session, Clock::now());
        } else {
            spdlog::warn("report inbox dropped a {}", transport::type_name(message));
        }
    } catch (const std::exception& e) {
        spdlog::warn("report inbox dropped a message: {}", e.what());
    }
}

}  // namespace tessera::server
