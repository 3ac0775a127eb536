// Sessions through a lost agent: placed again on free pipes, degraded to
// go on without the agent's nodes, or failed, as each session's policy
// says.
//
// Placing again restarts every render client of the session, the
// survivors' too: peers learn each other's inboxes and keys once, at
// start, and the frames under way when the agent went hold parts that
// will never come. Placed again, the compound stays the same, so the new
// placement draws the same decomposition; degraded, the survivors draw
// the lost nodes' shares too. Either way the frame numbers go on.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>
#include <variant>

#include "control_impl.hpp"
#include "tessera/core/degrade.hpp"
#include "tessera/core/print.hpp"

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
            if (!session.holds_pipes()) continue;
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

namespace {

// How often the session's render clients crashed or hung, among its last
// events.
long faults_of(const Session& session) {
    const auto& events = session.events();
    return std::count_if(events.begin(), events.end(), [](const auto& e) {
        return e.kind() == v1::SESSION_EVENT_KIND_CRASHED ||
               e.kind() == v1::SESSION_EVENT_KIND_FRAME_TIMED_OUT;
    });
}

}  // namespace

void ControlServer::Impl::render_client_crashed(Session& session, const Agent& agent,
                                                const std::string& why) {
    session.crashed(agent.name, why, WallClock::now());
    render_client_fault(session, agent.name, why, true);
}

void ControlServer::Impl::frames_overdue(TimePoint now) {
    std::vector<std::pair<std::string, Session::Overdue>> hit;
    for (const auto& [id, session] : sessions) {
        if (auto overdue = session.overdue(now, options.frame_timeout)) {
            hit.emplace_back(id, std::move(*overdue));
        }
    }
    for (const auto& [id, overdue] : hit) {
        auto found = sessions.find(id);
        if (found == sessions.end()) continue;
        Session& session = found->second;
        std::vector<std::string> names;
        for (const auto& agent_id : overdue.silent) {
            const Agent* agent = inventory.find(agent_id);
            names.push_back(agent ? agent->name : agent_id);
        }
        const std::string why =
            fmt::format("frame {}: no report within {} ms from the render client(s) on '{}'",
                        overdue.frame, options.frame_timeout.count(), fmt::join(names, "', '"));
        session.timed_out(names.front(), why, WallClock::now());
        spdlog::warn("session {}: {}", id, why);
        // Which render client hung, and which only waited for its frames,
        // the reports cannot tell: they start again, none is left out.
        render_client_fault(session, names.front(), why, false);
    }
}

void ControlServer::Impl::render_client_fault(Session& session, const std::string& agent_name,
                                              const std::string& why, bool may_degrade) {
    if (const auto faults = faults_of(session); faults >= max_crashes) {
        fail_session(session,
                     fmt::format("{}; its render clients crashed or hung {} times", why, faults));
        return;
    }
    apply_policy(session, agent_name, why, may_degrade);
}

void ControlServer::Impl::recover(Session& session, const Agent& agent, const std::string& why) {
    session.lost(agent.name, why, WallClock::now());
    apply_policy(session, agent.name, why, true);
}

void ControlServer::Impl::apply_policy(Session& session, const std::string& agent_name,
                                       const std::string& why, bool may_degrade) {
    const auto policy = session.request().on_lost_agent();
    if (policy == v1::LOST_AGENT_POLICY_FAIL) {
        fail_session(session, why);
        return;
    }
    const bool replace_first = policy != v1::LOST_AGENT_POLICY_DEGRADE || !may_degrade;
    stop_session(session,
                 why + (replace_first ? "; placing the session again" : "; going on without it"));
    std::string refused;
    if (replace_first) {
        if (replace_session(session, agent_name, why, refused)) return;
        if (!may_degrade) {
            fail_session(session, why + refused);
            return;
        }
    }
    if (degrade_session(session, agent_name, why + refused, refused)) return;
    // Degrading first, and nothing can go on without the lost nodes (all
    // of them lost, an eye pass): placed again, where free pipes allow,
    // rather than failed.
    if (!replace_first && replace_session(session, agent_name, why + refused, refused)) return;
    fail_session(session, why + refused);
}

bool ControlServer::Impl::replace_session(Session& session, const std::string& agent_name,
                                          const std::string& why, std::string& refused) {
    auto admitted = admit_again(session, session.request(), session.config());
    if (auto* placement = std::get_if<Placement>(&admitted)) {
        session.replace(agent_name, std::move(*placement), WallClock::now());
        launch(session);
        spdlog::warn("session {}: {}; placed again on {} agent(s), frames go on from {}",
                     session.id(), why, session.agents().size(), session.events().back().frame());
        return true;
    }
    refused += "; no free pipe to place it again (" + std::get<NotAdmitted>(admitted).reason + ")";
    return false;
}

bool ControlServer::Impl::degrade_session(Session& session, const std::string& agent_name,
                                          const std::string& why, std::string& refused) {
    std::set<std::string> nodes;
    for (const auto& pipe : session.placement().pipes) {
        if (pipe.agent_name == agent_name) nodes.insert(pipe.node);
    }
    return degrade_session(session, nodes, agent_name, "the agent's nodes", why, refused);
}

bool ControlServer::Impl::degrade_session(Session& session, const std::set<std::string>& nodes,
                                          const std::string& agent_name, const std::string& without,
                                          const std::string& why, std::string& refused,
                                          const std::string& cause) {
    core::Degraded degraded;
    SessionSetup setup;
    try {
        degraded = core::degrade(session.config(), nodes);
        // The request carries the compound degraded, so that a restart
        // resumes the session as it runs now.
        core::ConfigFile file = session.config_file();
        file.configs.front() = degraded.config;
        v1::OpenSession request = session.request();
        request.set_config_text(core::print_config(file));
        setup = make_setup(request, options.max_window_side, options.max_latency);
    } catch (const std::exception& e) {
        refused += fmt::format("; it cannot go on without {}: {}", without, e.what());
        return false;
    }
    auto admitted = admit_again(session, setup.request, setup.config.configs.front());
    if (const auto* not_admitted = std::get_if<NotAdmitted>(&admitted)) {
        refused +=
            fmt::format("; no pipes to go on without {} either: {}", without, not_admitted->reason);
        return false;
    }
    std::vector<std::string> said = degraded.changes;
    if (!cause.empty()) said.insert(said.begin(), cause);
    session.degrade(agent_name, std::move(setup), std::move(std::get<Placement>(admitted)), said,
                    WallClock::now());
    launch(session);
    spdlog::warn("session {}: {}; going on without node(s) {} on {} agent(s): {}", session.id(),
                 why, fmt::join(nodes, ", "), session.agents().size(),
                 fmt::join(degraded.changes, "; "));
    return true;
}

auto ControlServer::Impl::admit_again(const Session& session, const v1::OpenSession& request,
                                      const core::Config& config)
    -> std::variant<Placement, NotAdmitted> {
    try {
        return admit(session.id(), request, config, session.id());
    } catch (const std::out_of_range& e) {
        return NotAdmitted{v1::REFUSAL_CODE_NOT_FOUND, e.what()};
    }
}

}  // namespace tessera::server
