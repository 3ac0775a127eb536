// A root compound's destination channel: for `channel "name"` the resource
// channel itself; for `channel ( canvas segment layout view )` the part of
// the segment's channel that the view covers, with the frustum of that part.
#pragma once

#include <compare>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "channel_index.hpp"
#include "tessera/core/config.hpp"

namespace tessera::core {

struct ResolvedDestination {
    const ChannelEntry* channel = nullptr;
    PixelViewport pixel_viewport;  // in the channel's window
    std::optional<Wall> wall;      // unset: the compounds give the frustum
    EyeMask eyes;
    double eye_base = 0;
    std::optional<SwapBarrier> swap_barrier;
    std::string barrier_scope;  // names an unnamed barrier: one per canvas
};

// Eye separation of Equalizer's default observer, in meters.
inline constexpr double default_eye_base = .05;

// Resolves the destination of `compound`, whose channel is set; unset parts
// of a view/segment reference are index 0 (of the config's canvases and
// layouts, of the canvas's segments, of the layout's views). Returns
// nothing for a view of a layout that is not its canvas's active one (the
// first), or for a segment whose eyes its view's mode does not draw: such
// compounds are inactive. Throws ConfigError for references
// that name nothing. A plain channel shows the eyes the compound tree
// names, else the cyclop eye.
std::optional<ResolvedDestination> resolve_destination(const Config& config,
                                                       const ChannelIndex& channels,
                                                       const Compound& compound);

// A view/segment destination by indices: canvas, segment within it, layout
// of the config, view within it.
struct DestinationKey {
    std::size_t canvas = 0, segment = 0, layout = 0, view = 0;
    friend auto operator<=>(const DestinationKey&, const DestinationKey&) = default;
};

DestinationKey destination_key(const Config& config, const ViewSegmentRef& ref,
                               const SourceLocation& where);

// The view/segment destinations `config`'s compounds name: those of the
// first compound with a channel on each path from a root.
std::set<DestinationKey> named_destinations(const Config& config);

// Equalizer gives every view/segment destination of a canvas's active layout
// that no compound names a compound of its own, drawing the whole view on
// the segment's channel. These are those compounds, in canvas, segment,
// view order; `named` holds the destinations compounds name already.
std::vector<Compound> implicit_compounds(const Config& config, const ChannelIndex& channels,
                                         const std::set<DestinationKey>& named);

}  // namespace tessera::core
