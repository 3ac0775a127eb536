// Depth compositing (the paper's DB compound): per pixel the nearest depth
// wins and brings its color.
#pragma once

#include <span>

#include "tessera/composite/image.hpp"
#include "tessera/composite/sparse_image.hpp"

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

// Composites the active pixels of sparse inputs over `destination` in
// `region`, in place and without expanding them: the destination's own
// pixels are the input of lowest order, and the result is that of the
// dense composite over the destination and the expanded inputs, bit for
// bit. Inactive pixels cost nothing, as they hold the clear value, which
// only wins over a pixel behind the clear depth (farther, or NaN); where
// the destination holds one in `region`, the inputs are expanded and
// composited densely instead. Inputs carry depth, the destination's color
// format and clear value, distinct orders, and cover the region;
// std::invalid_argument otherwise.
void composite_depth(std::span<const SparseInput> inputs, Image& destination,
                     const PixelViewport& region);

}  // namespace tessera::composite
