#include "tessera/server/placement.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <set>

#include "tessera/core/default_name.hpp"

namespace tessera::server {
namespace {

std::string location(const core::SourceLocation& where) {
    if (where.line == 0) return {};
    return fmt::format(" ({}:{}:{})", where.file, where.line, where.column);
}

// Attribute values keep their text form: a quoted string with `\` escapes.
std::string unquoted(const std::string& value) {
    if (value.size() < 2 || (value.front() != '"' && value.front() != '\'') ||
        value.back() != value.front()) {
        return value;
    }
    std::string text;
    for (std::size_t i = 1; i + 1 < value.size(); ++i) {
        if (value[i] == '\\' && i + 2 < value.size()) ++i;
        text += value[i];
    }
    return text;
}

std::optional<std::string> connection_hostname(const core::Node& node) {
    for (const auto& connection : node.connections) {
        for (const auto& attribute : connection.attributes) {
            if (attribute.name == "hostname") return unquoted(attribute.value);
        }
    }
    return std::nullopt;
}

bool on_host(const Agent& agent, const std::string& host) {
    return agent.name == host || agent.host == host;
}

// The free pipe indices of each alive agent, as this placement uses them up.
struct FreePipes {
    const Agent* agent;
    std::set<int> indices;
    bool used = false;
};

std::string inventory_summary(const std::vector<FreePipes>& free) {
    if (free.empty()) return "no alive agents";
    std::string text;
    for (const auto& f : free) {
        if (!text.empty()) text += ", ";
        text += fmt::format("'{}' on '{}' with {} free", f.agent->name, f.agent->host,
                            f.indices.size());
    }
    return "alive agents: " + text;
}

}  // namespace

Placement place(const core::Config& config, const std::vector<Agent>& agents) {
    std::vector<FreePipes> free;
    for (const auto& agent : agents) {
        if (agent.state != AgentState::alive) continue;
        FreePipes f{&agent, {}};
        for (const auto& slot : agent.pipes) {
            if (slot.holder.empty()) f.indices.insert(slot.capability.index);
        }
        free.push_back(std::move(f));
    }

    struct Request {
        std::size_t node;
        std::optional<std::string> required_host;
        std::optional<std::string> preferred_host;
    };
    std::vector<Request> bound, unbound;
    for (std::size_t i = 0; i < config.nodes.size(); ++i) {
        const auto& node = config.nodes[i];
        if (node.pipes.empty()) continue;
        Request request{i, node.host, std::nullopt};
        if (!request.required_host) {
            auto hostname = connection_hostname(node);
            if (hostname && std::any_of(free.begin(), free.end(), [&](const FreePipes& f) {
                    return on_host(*f.agent, *hostname);
                })) {
                request.preferred_host = hostname;
            }
        }
        (request.required_host || request.preferred_host ? bound : unbound).push_back(request);
    }
    std::vector<Request> order = bound;
    order.insert(order.end(), unbound.begin(), unbound.end());

    std::vector<std::vector<PipePlacement>> by_node(config.nodes.size());
    for (const auto& request : order) {
        const auto& node = config.nodes[request.node];
        const std::string node_name = core::default_name(node.name, "node", request.node);
        const auto& host = request.required_host ? request.required_host : request.preferred_host;
        const std::size_t needed = node.pipes.size();

        FreePipes* chosen = nullptr;
        bool host_seen = false;
        for (bool used : {false, true}) {
            for (auto& f : free) {
                if (host && !on_host(*f.agent, *host)) continue;
                host_seen = true;
                if (f.used == used && f.indices.size() >= needed) {
                    chosen = &f;
                    break;
                }
            }
            if (chosen) break;
        }
        if (!chosen) {
            std::string asked =
                host ? fmt::format("{} pipe(s) on one agent named or on host '{}'", needed, *host)
                     : fmt::format("{} pipe(s) on one agent", needed);
            std::string why = host && !host_seen
                                  ? fmt::format("no alive agent is named or on host '{}'", *host)
                                  : "none has that many free";
            throw PlacementError(fmt::format("config '{}': node '{}'{} needs {}: {}; {}",
                                             config.name, node_name, location(node.where), asked,
                                             why, inventory_summary(free)));
        }
        chosen->used = true;

        // Pipes naming a device first, so that a pipe free to go anywhere
        // does not take the one a device names.
        std::vector<std::optional<int>> indices(node.pipes.size());
        for (std::size_t p = 0; p < node.pipes.size(); ++p) {
            const auto& device = node.pipes[p].device;
            if (device && chosen->indices.erase(*device)) indices[p] = *device;
        }
        for (auto& index : indices) {
            if (index) continue;
            index = *chosen->indices.begin();
            chosen->indices.erase(chosen->indices.begin());
        }
        for (std::size_t p = 0; p < node.pipes.size(); ++p) {
            by_node[request.node].push_back(
                PipePlacement{node_name, core::default_name(node.pipes[p].name, "pipe", p),
                              chosen->agent->id, chosen->agent->name, *indices[p]});
        }
    }

    Placement placement;
    for (auto& pipes : by_node) {
        placement.pipes.insert(placement.pipes.end(), pipes.begin(), pipes.end());
    }
    return placement;
}

}  // namespace tessera::server
