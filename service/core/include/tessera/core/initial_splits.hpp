// Load and tree equalizers split their compound's children: in viewports
// (2D, HORIZONTAL, VERTICAL) or in ranges (DB). Until an equalizer has
// measured anything, the split is even.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

// The even split of `children` children in `mode`.
EqualizerSplit initial_split(Equalizer::Mode mode, std::size_t children);

// Sets the children's viewport or range of every compound under `compound`
// (whose path is `path`) that carries a load or tree equalizer: from
// `splits` where it has an entry for the compound's path, from the initial
// split otherwise. Throws std::invalid_argument for an entry that does not
// fit the compound.
void apply_splits(Compound& compound, std::vector<int>& path,
                  const std::map<std::string, EqualizerSplit>& splits);

}  // namespace tessera::core
