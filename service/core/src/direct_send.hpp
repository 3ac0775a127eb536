// The `compositing direct_send` shorthand on a sort-last compound: each of
// its N children draws its range and sends tile j of the image to the child
// that owns tile j, which depth-composites (or blends) the N partial tiles;
// the parent then assembles the N finished tiles (the paper's Fig. 9). The
// shorthand is rewritten into the explicit frames a config would spell out.
#pragma once

#include <optional>
#include <set>
#include <string>

#include "tessera/core/config.hpp"

namespace tessera::core {

// Name of the partial tile `tile` drawn by child `child` of the compound at
// `path`, and of the finished tile its owner sends to the parent.
std::string direct_send_tile(const std::string& path, std::size_t tile, std::size_t child);
std::string direct_send_tile(const std::string& path, std::size_t tile);

// Rewrites every compound under `compound` that carries the shorthand, or
// the binary-swap one (binary_swap.hpp), so that nested shorthands of
// either kind keep their compound paths in one walk.
// `channel` is the channel `compound` inherits; `path` its compound_path() in
// the config, `planned_path` in the rewritten tree. Each child of a direct
// send compound that draws on another channel moves one level down, under a
// new compound on that channel which composites its tile; the planned paths
// of those new compounds land in `owners`, so that tasks can still be named
// after the config's compounds. Throws ConfigError or UnsupportedError
// where the shorthand cannot apply.
void expand_direct_send(Compound& compound, const std::optional<ChannelRef>& channel,
                        const std::string& path, const std::string& planned_path,
                        std::set<std::string>& owners);

}  // namespace tessera::core
