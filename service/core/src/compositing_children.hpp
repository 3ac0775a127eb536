// What the direct-send and binary-swap shorthands share: the checks on the
// children they rewrite, and the frames they add.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::core {

// A frame named `name`, placed where the shorthand was written.
Frame frame_named(std::string name, const SourceLocation& where);

// Which children of `parent` draw on its own channel `channel`. Refuses, in
// the words of `shorthand` ("direct_send", "binary_swap"), what neither
// schedule can route: no children, a child viewport, two children on one
// channel.
std::vector<bool> children_on_parent_channel(const Compound& parent,
                                             const std::optional<ChannelRef>& channel,
                                             std::string_view shorthand);

}  // namespace tessera::core
