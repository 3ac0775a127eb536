// The `compositing` attribute of a sort-last compound, rewritten into the
// explicit compounds and frames Equalizer's configs spell out for the
// schedule it names (sort_last_schedule.hpp): every child draws its range;
// in each round it reads back the parts it sends and composites the parts
// it receives; its finished tile then goes to the parent, which assembles
// the tiles (the paper's Fig. 9 for direct send, 4-window.DB.bs.eqc for
// binary swap).
#pragma once

#include <optional>
#include <set>
#include <string>

#include "tessera/core/config.hpp"

namespace tessera::core {

// Names of the frames of the compound at config path `path`: the whole
// image child `from` folds into another, the part it sends to child `to`
// in round `round` (0-based), and its finished tile.
std::string compositing_fold(const std::string& path, std::size_t from);
std::string compositing_part(const std::string& path, std::size_t round, std::size_t from,
                             std::size_t to);
std::string compositing_tile(const std::string& path, std::size_t child);

// Rewrites every compound under `compound` that carries `compositing`, in
// one walk, so that nested schedules keep their compound paths. `channel` is
// the channel `compound` inherits; `path` its compound_path() in the config,
// `planned_path` in the rewritten tree. Each child that takes part moves one
// level down, under a new compound on its channel that holds its rounds; the
// planned paths of those new compounds land in `owners`, so that tasks are
// still named after the config's compounds. Throws ConfigError or
// UnsupportedError where the schedule cannot apply.
void expand_compositing(Compound& compound, const std::optional<ChannelRef>& channel,
                        const std::string& path, const std::string& planned_path,
                        std::set<std::string>& owners);

}  // namespace tessera::core
