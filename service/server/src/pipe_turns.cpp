#include "tessera/server/pipe_turns.hpp"

#include <algorithm>
#include <stdexcept>
#include <tuple>

namespace tessera::server {

void PipeTurns::join(const std::string& session, std::set<PipeName> pipes) {
    const auto [at, fresh] = members_.try_emplace(session);
    if (!fresh) throw std::invalid_argument("pipe turns: session " + session + " joined already");
    at->second.pipes = std::move(pipes);
    at->second.joined = ++clock_;
}

void PipeTurns::leave(const std::string& session) { members_.erase(session); }

std::vector<std::string> PipeTurns::sessions() const {
    std::vector<std::string> out;
    for (const auto& [id, member] : members_) out.push_back(id);
    return out;
}

std::set<std::string> PipeTurns::sharing_with(const std::string& session) const {
    std::set<std::string> out;
    const auto self = members_.find(session);
    if (self == members_.end()) return out;
    for (const auto& [id, member] : members_) {
        if (id == session) continue;
        const bool common =
            std::any_of(member.pipes.begin(), member.pipes.end(),
                        [&](const PipeName& pipe) { return self->second.pipes.count(pipe) > 0; });
        if (common) out.insert(id);
    }
    return out;
}

std::vector<std::string> PipeTurns::next(const std::map<std::string, TurnState>& states) const {
    auto state_of = [&](const std::string& id) {
        const auto found = states.find(id);
        return found == states.end() ? TurnState{} : found->second;
    };
    std::map<PipeName, std::set<std::string>> busy;  // pipe → sessions with frames on it
    std::vector<const std::pair<const std::string, Member>*> waiting;
    for (const auto& entry : members_) {
        const TurnState state = state_of(entry.first);
        if (state.under_way) {
            for (const auto& pipe : entry.second.pipes) busy[pipe].insert(entry.first);
        }
        if (state.wants) waiting.push_back(&entry);
    }
    std::sort(waiting.begin(), waiting.end(), [](const auto* a, const auto* b) {
        return std::tie(a->second.served, a->second.joined) <
               std::tie(b->second.served, b->second.joined);
    });
    std::set<PipeName> claimed;
    std::vector<std::string> out;
    for (const auto* entry : waiting) {
        const auto& [id, member] = *entry;
        const bool free = std::all_of(member.pipes.begin(), member.pipes.end(), [&](const auto& p) {
            const auto on = busy.find(p);
            const bool others =
                on != busy.end() && (on->second.size() > 1 || !on->second.count(id));
            return !others && !claimed.count(p);
        });
        if (free) out.push_back(id);
        claimed.insert(member.pipes.begin(), member.pipes.end());
    }
    return out;
}

void PipeTurns::served(const std::string& session) {
    const auto found = members_.find(session);
    if (found != members_.end()) found->second.served = ++clock_;
}

}  // namespace tessera::server
