// A config without some of its nodes: what a session goes on with when the
// agents that ran those nodes are lost and no free pipe can take their
// place (the `degrade` policy of a lost agent).
//
// The compound tree is pruned of every compound drawn on a lost node, and
// the share each one drew goes to its siblings by the load equalizer's
// machinery: a compound with a load or tree equalizer has its equalizer
// split among the children left (from the even split, then by measured
// time); one whose children have explicit ranges (DB) or viewports (2D) has
// them replaced by initial_split's even split of the same extent, so the
// children left draw all of what the children before drew. A compound that
// composited on a lost node (the destination among them) moves to the
// channel of its first child left, which already draws in a window of the
// same size.
//
// Refused, with the reason, where pruning would lose part of the picture:
// a destination channel with no child left to move to, a lost child with
// neither a range nor a viewport (an eye pass, a copy of the whole
// picture), a lost subtree that took part in an exchange of frames (it
// composited others' frames, which would go nowhere), every node lost.
#pragma once

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::core {

struct Degraded {
    Config config;
    // What changed, one line each, for the session's events.
    std::vector<std::string> changes;
};

// The config cannot go on without the nodes: what() says why, naming the
// compound or channel.
class DegradeRefused : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// `config` without `lost` (node names; an unnamed node is "node<i>", its
// index, as the planner names it). Every resource of the result is named
// as it was (unnamed ones by the planner's rule), so that names stay the
// same though indices shift. Throws std::invalid_argument for a name that
// is no node of the config, DegradeRefused as above.
Degraded degrade(const Config& config, const std::set<std::string>& lost);

}  // namespace tessera::core
