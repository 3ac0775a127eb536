// Sessions through a lost agent: placed again on free pipes, or failed,
// as each session's policy says.
//
// Placing again restarts every render client of the session, the
// survivors' too: peers learn each other's inboxes and keys once, at
// start, and the frames under way when the agent went hold parts that
// will never come. The compound stays the same, so the new placement
// draws the same decomposition; the frame numbers go on.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <variant>

#include "control_impl.hpp"

namespace tessera::server {

void ControlServer::Impl::agents_lost(const std::vector<Agent>& lost) {
    for (const auto& agent : lost) {
        const std::string why =
            fmt::format("agent '{}' ({}) lost: no message for more than {} ms", agent.name,
                        agent.id, options.heartbeat_timeout.count());
        // Ids first: a session that fails may make older finished ones
        // forgotten, which changes `sessions`.
        std::vector<std::string> hit;
        for (const auto& [id, session] : sessions) {
            if (session.state() != v1::SESSION_STATE_STARTING &&
                session.state() != v1::SESSION_STATE_RUNNING) {
                continue;
            }
            const auto ids = session.agents();
            if (std::find(ids.begin(), ids.end(), agent.id) != ids.end()) hit.push_back(id);
        }
        for (const auto& id : hit) {
            if (auto found = sessions.find(id); found != sessions.end()) {
                recover(found->second, agent, why);
            }
        }
    }
}

void ControlServer::Impl::recover(Session& session, const Agent& agent, const std::string& why) {
    session.lost(agent.name, why, WallClock::now());
    if (session.request().on_lost_agent() == v1::LOST_AGENT_POLICY_FAIL) {
        fail_session(session, why);
        return;
    }
    stop_session(session, why + "; placing the session again");
    std::variant<Placement, NotAdmitted> admitted;
    try {
        admitted = admit(session.id(), session.request(), session.config(), session.id());
    } catch (const std::out_of_range& e) {
        admitted = NotAdmitted{v1::REFUSAL_CODE_NOT_FOUND, e.what()};
    }
    if (const auto* refused = std::get_if<NotAdmitted>(&admitted)) {
        fail_session(session, why + "; no free pipe to place it again: " + refused->reason);
        return;
    }
    session.replace(agent.name, std::move(std::get<Placement>(admitted)), WallClock::now());
    launch(session);
    spdlog::warn("session {}: {}; placed again on {} agent(s), frames go on from {}", session.id(),
                 why, session.agents().size(), session.events().back().frame());
}

}  // namespace tessera::server
