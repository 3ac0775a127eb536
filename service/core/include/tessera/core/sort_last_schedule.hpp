// The compositing schedules of a sort-last compound, as rounds of band
// exchanges between its children, after IceT's strategies. This is the one
// definition of each schedule: the planner writes it into frames
// (compositing.cpp), the agents run those frames, and the benches measure
// them.
//
// Every schedule is radix-k (Peterka et al., 2009): in round i the
// participants form groups of k_i; the members of a group hold the same
// band, split it into k_i parts, keep one and send each other member its
// part. Direct send is one round with k = n, binary swap k = 2 in every
// round. A round's group is a run of participants whose data is
// consecutive, so alpha composites in data order within each group.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::core {

// A band of full-width rows as fractions of the compound's viewport. Rows,
// not alternating axes as IceT does: a band is one contiguous run in the
// framebuffer and in tessera_composite's images, so readback, transfer and
// assembly copy it in one piece.
struct Band {
    double bottom = 0, top = 1;
    Viewport viewport() const { return {0, bottom, 1, top - bottom}; }
    // Part `index` of `parts`, counted from the top as Equalizer's sample
    // configs do (the first child keeps the upper half). Neighbouring parts
    // share one edge bit for bit, and the outer parts keep this band's.
    Band part(std::size_t index, std::size_t parts) const;
    friend bool operator==(const Band&, const Band&) = default;
};

// One image sent in a round: the participant's part `band` of what it holds,
// to participant `to`.
struct Send {
    std::size_t to = 0;
    Band band;
    friend bool operator==(const Send&, const Send&) = default;
};

struct Round {
    std::vector<Send> sends;            // to the other members, in group order
    std::vector<std::size_t> receives;  // whose parts it composites, in group order
    Band kept;                          // what it holds after the round
    // The children whose data it has composited after the round: a run,
    // first_held to last_held.
    std::size_t first_held = 0, last_held = 0;
    friend bool operator==(const Round&, const Round&) = default;
};

struct Participant {
    // Binary swap on a count that is not a power of two folds first, as
    // IceT's bswap does: this participant sends its whole image to `fold_to`
    // and takes no further part...
    std::optional<std::size_t> fold_to;
    // ...and that one composites it before its first round.
    std::optional<std::size_t> fold_from;
    std::vector<Round> rounds;
    // The finished tile it holds at the end; none when it folded.
    std::optional<Band> tile;
};

// participants[i] is child i of the compound, in data order.
struct SortLastSchedule {
    std::vector<Participant> participants;
};

// The one name of each schedule, as the config text and the JSON spell it;
// compositing_named is its inverse, empty for any other word.
const char* compositing_name(Compositing compositing);
std::optional<Compositing> compositing_named(std::string_view name);
inline constexpr Compositing compositings[] = {Compositing::direct_send, Compositing::binary_swap,
                                               Compositing::radix_k};

// IceT's radixkGetK: factors of `participants`, in round order, each as
// near `k` as a divisor allows (a prime count is one round, direct send).
std::vector<std::size_t> radix_k_factors(std::size_t participants, std::size_t k);

// IceT's ICET_MAGIC_K default: groups of eight trade round count against
// messages per round well on the networks IceT was tuned for.
inline constexpr std::size_t default_radix_k = 8;

// The schedule `compositing` names for `participants` children; `k` is
// radix-k's target group size (default_radix_k when unset) and is refused
// elsewhere. Throws std::invalid_argument for no participants or k < 2.
SortLastSchedule sort_last_schedule(Compositing compositing, std::size_t participants,
                                    std::optional<std::size_t> k = std::nullopt);

}  // namespace tessera::core
