// Depth compositing (the paper's DB compound): per pixel the nearest depth
// wins and brings its color.
#pragma once

#include <span>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// Composites `region` (destination-channel coordinates) of the inputs into
// `destination`. Per pixel the smallest depth wins; equal depths (+0 and
// -0 included) go to the input of lower order; NaN loses to every number,
// +inf included. The inputs are taken in order, not in the sequence given,
// so the result is the same for any arrival sequence. Inputs carry depth,
// the destination's color format and clear value, distinct orders, and
// cover the region; std::invalid_argument otherwise. Pixels outside every
// input's region of interest are skipped and set to the clear value.
void composite_depth(std::span<const CompositeInput> inputs, Image& destination,
                     const PixelViewport& region, int threads = 1);

// The whole destination viewport.
void composite_depth(std::span<const CompositeInput> inputs, Image& destination, int threads = 1);

}  // namespace tessera::composite
