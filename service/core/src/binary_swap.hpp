// The `compositing binary_swap` shorthand on a sort-last compound, rewritten
// into the explicit compounds and frames Equalizer's binary-swap configs
// spell out (4-window.DB.bs.eqc). Of N children, 2^k take part in k rounds:
// in each round partners exchange half of the region they hold and
// depth-composite (or blend) the half they keep, so every round halves the
// pixels sent; the parent then assembles the 2^k finished tiles. When N is
// not a power of two, the first N - 2^k pairs fold first, as IceT's bswap
// does: child 2i + 1 sends its whole image to child 2i and takes no further
// part, which keeps every group of composited children a run of
// consecutive ranges.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::core {

// Frame names, after the config path `path` of the binary-swap compound:
// the whole image folded child `child` sends, the half child `child` sends
// in round `round` (0-based), and the finished tile child `child` sends to
// the parent.
std::string binary_swap_fold(const std::string& path, std::size_t child);
std::string binary_swap_half(const std::string& path, std::size_t round, std::size_t child);
std::string binary_swap_tile(const std::string& path, std::size_t child);

// Rewrites `compound`, which carries `compositing binary_swap`, in place and
// clears the shorthand; the compounds below it are left to the caller.
// `channel` is the channel `compound` has or inherits, `path` its config
// path. Each child that takes part in the rounds moves one level down, under
// a new compound that holds its channel and its rounds; returns the indices
// of those children, so that tasks can still be named after the config's
// compounds. Throws ConfigError or UnsupportedError where the shorthand
// cannot apply.
std::vector<std::size_t> expand_binary_swap(Compound& compound,
                                            const std::optional<ChannelRef>& channel,
                                            const std::string& path);

}  // namespace tessera::core
