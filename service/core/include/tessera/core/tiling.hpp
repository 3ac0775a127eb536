// Fractional viewports and the integer pixel viewports they cover. The
// planner turns every compound's `viewport [x y w h]` into pixels here, so
// that sibling tiles share their pixel edges exactly: no gap, no overlap.
#pragma once

#include <optional>

#include "tessera/core/config.hpp"
#include "tessera/core/pixel_viewport.hpp"

namespace tessera::core {

// Fraction edges are snapped to this grid before rounding to pixels: configs
// write decimals whose sums miss the neighbour's written edge by an ulp
// (.7 + .1 < .8 in double), and any two edges within 1e-9 of the same decimal
// of up to 8 digits snap to one value.
inline constexpr double fraction_edge_grid = 1e-8;

// The pixel viewport a fractional viewport covers inside its parent's pixel
// viewport. Both edges come from the fraction's edges (x and x + w, y and
// y + h), snapped to fraction_edge_grid and then rounded half up in exact
// integer arithmetic, so the rounding is one function of (edge, parent) for
// every compound: siblings whose fractional edges meet share their pixel edge.
// Nested compounds tile exactly whether applied level by level to the
// parent's pixel viewport or composed to the root first; a tile narrower than
// a pixel may come out empty (w or h 0).
// Throws std::invalid_argument for a non-finite fraction, a negative size, an
// edge outside [0, 1] by more than half the grid, or a parent of negative size;
// a config's viewport beyond its parent is the validator's to report or clip
// (intersect with Viewport{}), not something to round away here.
PixelViewport apply_viewport(const PixelViewport& parent, const Viewport& fraction);

// The fraction of `outer` that `inner` covers; the inverse of apply_viewport
// for exact tilings: apply_viewport(outer, relative_viewport(outer, inner)) ==
// inner when inner lies inside outer (up to 1e8 pixels wide). Throws
// std::invalid_argument when outer is empty.
Viewport relative_viewport(const PixelViewport& outer, const PixelViewport& inner);

// The same for fractions: the fraction of `outer` that `inner` covers, both
// given in one common frame; the inverse of compose.
Viewport relative_viewport(const Viewport& outer, const Viewport& inner);

// Intersection of two fractional viewports, as for a view's part of a canvas
// segment. Empty (nullopt) when the overlap is not wider and taller than
// fraction_edge_grid, since edges closer than that snap to one pixel edge.
std::optional<Viewport> intersect(const Viewport& a, const Viewport& b);

// A child's viewport, given as a fraction of its parent, as a fraction of the
// parent's own frame.
Viewport compose(const Viewport& parent, const Viewport& child);

}  // namespace tessera::core
