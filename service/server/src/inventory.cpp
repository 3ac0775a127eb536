#include "tessera/server/inventory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <utility>

namespace tessera::server {
namespace {

bool name_character(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
}

Outcome refused(Refusal why, std::string message) { return Outcome{why, {}, std::move(message)}; }

std::vector<PipeSlot> free_slots(const std::vector<PipeCapability>& pipes) {
    std::vector<PipeSlot> slots;
    slots.reserve(pipes.size());
    for (const auto& pipe : pipes) {
        PipeSlot slot;
        slot.capability = pipe;
        slots.push_back(std::move(slot));
    }
    return slots;
}

}  // namespace

std::optional<std::string> registration_error(const Registration& registration) {
    const auto& name = registration.name;
    if (name.empty()) return "registration: the agent name is empty";
    if (name.size() > max_name_length) {
        return fmt::format("registration: agent name of {} characters, expected at most {}",
                           name.size(), max_name_length);
    }
    if (!std::all_of(name.begin(), name.end(), name_character)) {
        return fmt::format("registration: agent name '{}' has a character outside [A-Za-z0-9._-]",
                           name);
    }
    if (registration.host.size() > 255) {
        return fmt::format("registration of '{}': host name of {} characters, expected at most 255",
                           name, registration.host.size());
    }
    if (registration.pipes.empty()) {
        return fmt::format("registration of '{}': no pipes, expected at least one", name);
    }
    if (registration.pipes.size() > max_pipes) {
        return fmt::format("registration of '{}': {} pipes, expected at most {}", name,
                           registration.pipes.size(), max_pipes);
    }
    std::set<int> indices;
    for (const auto& pipe : registration.pipes) {
        if (pipe.index < 0) {
            return fmt::format("registration of '{}': pipe index {}, expected >= 0", name,
                               pipe.index);
        }
        if (!indices.insert(pipe.index).second) {
            return fmt::format("registration of '{}': pipe index {} given twice", name, pipe.index);
        }
    }
    return std::nullopt;
}

Inventory::Inventory(std::chrono::milliseconds timeout) : timeout_(timeout) {}

Outcome Inventory::register_agent(const Registration& registration, std::string_view connection,
                                  TimePoint now) {
    if (auto error = registration_error(registration)) {
        return refused(Refusal::invalid_registration, *error);
    }
    auto same_name = std::find_if(agents_.begin(), agents_.end(),
                                  [&](const Agent& a) { return a.name == registration.name; });
    if (same_name == agents_.end()) {
        Agent agent{fmt::format("agent-{}", next_id_++),
                    registration.name,
                    registration.host,
                    std::string(connection),
                    free_slots(registration.pipes),
                    AgentState::alive,
                    now};
        agents_.push_back(std::move(agent));
        const Agent& added = agents_.back();
        return Outcome{std::nullopt, added.id,
                       fmt::format("registered '{}' on host '{}' as {} with {} pipe(s)", added.name,
                                   added.host, added.id, added.pipes.size())};
    }
    Agent& agent = *same_name;
    if (agent.state == AgentState::alive && agent.connection == connection) {
        // The same process sending its register again (its reply was lost or
        // is still on the way): the same id, the pipes as held.
        agent.host = registration.host;
        agent.last_seen = now;
        if (agent.pipes.size() != registration.pipes.size() ||
            !std::equal(
                agent.pipes.begin(), agent.pipes.end(), registration.pipes.begin(),
                [](const PipeSlot& s, const PipeCapability& c) { return s.capability == c; })) {
            agent.pipes = free_slots(registration.pipes);
        }
        return Outcome{
            std::nullopt, agent.id,
            fmt::format("'{}' registered again on its connection, still {}", agent.name, agent.id)};
    }
    if (agent.state == AgentState::alive) {
        return refused(Refusal::name_taken,
                       fmt::format("agent name '{}' is taken by {} on host '{}', alive (last "
                                   "heard from within the {} ms timeout); retry after it leaves "
                                   "or is lost",
                                   agent.name, agent.id, agent.host, timeout_.count()));
    }
    const std::string old_id = agent.id;
    agent.id = fmt::format("agent-{}", next_id_++);
    agent.host = registration.host;
    agent.connection = std::string(connection);
    agent.pipes = free_slots(registration.pipes);
    agent.state = AgentState::alive;
    agent.last_seen = now;
    return Outcome{std::nullopt, agent.id,
                   fmt::format("'{}' was lost as {}, rebound to a new connection as {} with {} "
                               "pipe(s)",
                               agent.name, old_id, agent.id, agent.pipes.size())};
}

Outcome Inventory::heartbeat(std::string_view agent_id, std::string_view connection,
                             TimePoint now) {
    Agent* agent = find_mutable(agent_id);
    if (!agent || agent->connection != connection) {
        return refused(Refusal::unknown_agent,
                       fmt::format("heartbeat from unknown agent '{}'; register again", agent_id));
    }
    if (agent->state == AgentState::lost) {
        return refused(Refusal::unknown_agent,
                       fmt::format("heartbeat from '{}' ({}), declared lost after {} ms of "
                                   "silence; register again",
                                   agent->name, agent->id, timeout_.count()));
    }
    agent->last_seen = now;
    return Outcome{std::nullopt, agent->id, {}};
}

Outcome Inventory::leave(std::string_view agent_id, std::string_view connection) {
    auto it = std::find_if(agents_.begin(), agents_.end(), [&](const Agent& a) {
        return a.id == agent_id && a.connection == connection;
    });
    if (it == agents_.end()) {
        return refused(Refusal::unknown_agent,
                       fmt::format("leave from unknown agent '{}'", agent_id));
    }
    std::string message = fmt::format("'{}' ({}) left", it->name, it->id);
    agents_.erase(it);
    return Outcome{std::nullopt, std::string(agent_id), std::move(message)};
}

std::vector<Agent> Inventory::expire(TimePoint now) {
    std::vector<Agent> lost;
    for (auto& agent : agents_) {
        if (agent.state == AgentState::alive && now - agent.last_seen > timeout_) {
            agent.state = AgentState::lost;
            lost.push_back(agent);
        }
    }
    return lost;
}

Outcome Inventory::hold(std::string_view agent_id, int pipe_index, std::string_view holder,
                        bool share) {
    if (holder.empty()) {
        return refused(Refusal::pipe_taken, "hold: the holder is empty, expected a session name");
    }
    Agent* agent = find_mutable(agent_id);
    if (!agent) {
        return refused(Refusal::unknown_agent, fmt::format("hold: no agent '{}'", agent_id));
    }
    if (agent->state != AgentState::alive) {
        return refused(Refusal::unknown_agent,
                       fmt::format("hold: agent '{}' ({}) is lost", agent->name, agent->id));
    }
    auto slot = std::find_if(agent->pipes.begin(), agent->pipes.end(),
                             [&](const PipeSlot& s) { return s.capability.index == pipe_index; });
    if (slot == agent->pipes.end()) {
        return refused(Refusal::pipe_taken,
                       fmt::format("hold: agent '{}' has no pipe {}", agent->name, pipe_index));
    }
    if (!slot->holder.empty() && !(share && slot->shared)) {
        return refused(Refusal::pipe_taken,
                       fmt::format("hold: pipe {} of '{}' is held by '{}'{}", pipe_index,
                                   agent->name, slot->holder,
                                   slot->shared ? ", which shares it only with sessions that "
                                                  "share their pipes"
                                                : ""));
    }
    if (slot->holder == holder ||
        std::find(slot->sharers.begin(), slot->sharers.end(), holder) != slot->sharers.end()) {
        return refused(Refusal::pipe_taken,
                       fmt::format("hold: pipe {} of '{}' is held by '{}' already", pipe_index,
                                   agent->name, holder));
    }
    if (slot->holder.empty()) {
        slot->holder = std::string(holder);
        slot->shared = share;
    } else {
        slot->sharers.emplace_back(holder);
    }
    return Outcome{std::nullopt, agent->id, {}};
}

int Inventory::release(std::string_view holder) {
    int released = 0;
    for (auto& agent : agents_) {
        for (auto& slot : agent.pipes) {
            const auto sharer = std::find(slot.sharers.begin(), slot.sharers.end(), holder);
            if (sharer != slot.sharers.end()) {
                slot.sharers.erase(sharer);
                ++released;
            } else if (slot.holder == holder) {
                if (slot.sharers.empty()) {
                    slot.holder.clear();
                    slot.shared = false;
                } else {
                    slot.holder = std::move(slot.sharers.front());
                    slot.sharers.erase(slot.sharers.begin());
                }
                ++released;
            }
        }
    }
    return released;
}

const Agent* Inventory::find(std::string_view agent_id) const {
    auto it = std::find_if(agents_.begin(), agents_.end(),
                           [&](const Agent& a) { return a.id == agent_id; });
    return it == agents_.end() ? nullptr : &*it;
}

Agent* Inventory::find_mutable(std::string_view agent_id) {
    return const_cast<Agent*>(std::as_const(*this).find(agent_id));
}

}  // namespace tessera::server
