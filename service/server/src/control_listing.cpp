// What a caller may see: its own sessions (queued, running or ended), and
// the pipes of others only as busy.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "control_impl.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::server {

// The session `id` as `caller` may see it; another application's is
// not found, as one that does not exist.
// An application sees which pipes are busy, never whose: a session id
// of another application is its business alone.
void ControlServer::Impl::hide_others(v1::StatusReply& status, const Caller& caller) const {
    const auto owned = [&](const std::string& id) {
        const auto found = sessions.find(id);
        return found != sessions.end() && caller.sees(found->second.request().application());
    };
    for (auto& agent : *status.mutable_agents()) {
        for (auto& pipe : *agent.mutable_pipes()) {
            if (!pipe.holder().empty() && !owned(pipe.holder())) {
                pipe.clear_holder();
            }
            auto* sharers = pipe.mutable_sharers();
            sharers->erase(std::remove_if(sharers->begin(), sharers->end(),
                                          [&](const std::string& id) { return !owned(id); }),
                           sharers->end());
        }
    }
}

// Sessions of `application` that hold or wait for pipes.
std::size_t ControlServer::Impl::sessions_of(const std::string& application) const {
    std::size_t n = 0;
    for (const auto& [id, session] : sessions) {
        const bool ended = session.state() == v1::SESSION_STATE_FAILED ||
                           session.state() == v1::SESSION_STATE_CLOSED;
        n += !ended && session.request().application() == application ? 1 : 0;
    }
    for (const auto& queued : queue) {
        n += queued.setup.request.application() == application ? 1 : 0;
    }
    return n;
}

Session* ControlServer::Impl::session_of(const zmq::message_t& peer, const Caller& caller,
                                         const std::string& id) {
    auto found = sessions.find(id);
    if (found == sessions.end() || !caller.sees(found->second.request().application())) {
        const auto ended = never_started.find(id);
        if (ended != never_started.end() && caller.sees(ended->second.application())) {
            refuse(peer, v1::REFUSAL_CODE_SESSION_ENDED,
                   "session " + id + " ended before it started" +
                       (ended->second.error().empty() ? "" : ": " + ended->second.error()));
        } else {
            refuse(peer, v1::REFUSAL_CODE_NOT_FOUND, "no session '" + id + "'", "id");
        }
        return nullptr;
    }
    return &found->second;
}

auto ControlServer::Impl::queued_of(const Caller& caller, const std::string& id) -> Queued* {
    for (auto& queued : queue) {
        if (queued.id == id && caller.sees(queued.setup.request.application())) return &queued;
    }
    return nullptr;
}

// Every session `caller` sees, or only `only` (an id), in id order.
void ControlServer::Impl::reply_sessions(const zmq::message_t& peer, const Caller& caller,
                                         const std::string& only, bool with_history) {
    std::map<std::uint64_t, v1::SessionInfo> listed;
    auto add = [&](const std::string& id, const std::string& application, auto&& info) {
        if ((!only.empty() && id != only) || !caller.sees(application)) return;
        listed[std::stoull(id.substr(1))] = info();
    };
    for (const auto& [id, session] : sessions) {
        add(id, session.request().application(), [&] { return session.info(with_history); });
    }
    for (const auto& queued : queue) {
        add(queued.id, queued.setup.request.application(), [&] { return queued_info(queued); });
    }
    for (const auto& [id, info] : never_started) {
        add(id, info.application(), [&] { return info; });
    }
    auto answer = envelope();
    auto* list = answer.mutable_sessions_reply();
    for (auto& [n, info] : listed) *list->add_sessions() = std::move(info);
    reply(peer, answer);
}

}  // namespace tessera::server
