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

// How many children `split` splits among in `mode`.
std::size_t split_size(const EqualizerSplit& split, Equalizer::Mode mode);

// The children of the compound at `path` that `usage` (PlanRequest::usage)
// leaves in the frame, in child order, each with its usage (1 where `usage`
// has none), and whether `usage` names any of its children: then a split
// of them may have been made for others.
struct ChildrenUsed {
    std::vector<std::size_t> children;
    std::vector<double> usage;
    bool governed = false;
};
ChildrenUsed children_used(const Compound& compound, const std::string& path,
                           const std::map<std::string, double>& usage);

// Sets the children's viewport or range of every compound under `compound`
// (whose path is `path`) that carries a load or tree equalizer: from
// `splits` where it has an entry for the compound's path, from the initial
// split otherwise. The split is of the children `usage` leaves in the
// frame (PlanRequest::usage); where `usage` names some of them, an entry
// made for another number of children gives way to the even split. Throws
// std::invalid_argument for an entry that does not fit the compound.
void apply_splits(Compound& compound, std::vector<int>& path,
                  const std::map<std::string, EqualizerSplit>& splits,
                  const std::map<std::string, double>& usage = {});

// Takes every compound under `compound` (whose path is `path`) that
// `usage` gives 0 out of the frame: it asks for no task (`task [ ]`), its
// children and output frames go, and so do the input frames that name a
// frame no other compound of the tree still produces. Throws
// std::invalid_argument for a usage below 0, above 1 or not a number.
void apply_usage(Compound& compound, const std::string& path,
                 const std::map<std::string, double>& usage);

}  // namespace tessera::core
