// Tile assembly (the paper's 2D compound): an image placed at its offset in
// a destination, and the inverse, a region cut out to be sent.
#pragma once

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// Writes `tile` into `destination` where their viewports overlap, both
// given in destination-channel coordinates. The tile's region of interest
// is copied and the rest of the overlap set to the clear value, so the
// result does not depend on what the destination held there. Formats,
// premultiplication, depth presence and clear values must match
// (std::invalid_argument otherwise). destination.roi grows to cover the
// copied region of interest.
void assemble_tile(const Image& tile, Image& destination, int threads = 1);

// The color of `tile` where it overlaps `into`, converted to `into`'s
// color format; `into`'s depth there is left as it was, so a color-only
// tile goes into an image with depth (and the reverse). `into`'s region of
// interest grows to the overlap.
void place_color(const Image& tile, Image& into);

// The part of `image` inside `region` (destination-channel coordinates,
// clipped to the image) as an image of its own, with its region of
// interest; pixels outside the source's region of interest are not read.
Image extract_tile(const Image& image, const PixelViewport& region, int threads = 1);

}  // namespace tessera::composite
