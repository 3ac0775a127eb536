// Placement: which registered pipe runs each pipe of a config. A pure
// function of the config and the inventory's agents.
//
// Rules, in the order they apply:
// - A node is one process, so all its pipes go to one agent; several nodes
//   may share an agent that has pipes enough. Agents this placement has not
//   used yet come first, so that nodes spread over hosts as a render farm
//   expects; among equals the earlier registration wins (deterministic).
// - A node's `host "H"` is a requirement: only an agent named H or on host H
//   may take it.
// - A node's connection `hostname "H"` names where Equalizer would launch the
//   node: when an agent is named H or on host H, the node goes there; when
//   none is, the name means nothing to this cluster and any agent may take
//   the node (sample configs name hosts like "render2" or "127.0.0.1").
// - Nodes bound to a host are placed before the others, so that a node free
//   to go anywhere does not take the pipes a bound node needs.
// - A pipe's `device N` picks pipe N of the agent when that one is free, any
//   free pipe of it otherwise.
// - Only alive agents' free pipes are used.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/server/inventory.hpp"

namespace tessera::server {

struct PipePlacement {
    std::string node;  // the config's node and pipe names; unnamed: "node<i>", "pipe<i>" as the
                       // planner names them
    std::string pipe;
    std::string agent_id;
    std::string agent_name;
    int pipe_index = 0;  // on the agent
    friend bool operator==(const PipePlacement&, const PipePlacement&) = default;
};

// One entry per config pipe, in the config's order of nodes and pipes.
struct Placement {
    std::vector<PipePlacement> pipes;
};

// Nothing fits a node: the message names the node, where the config defines
// it, what it asked for and what the inventory has.
class PlacementError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

Placement place(const core::Config& config, const std::vector<Agent>& agents);

}  // namespace tessera::server
