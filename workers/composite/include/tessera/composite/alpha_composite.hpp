// Alpha compositing (DB compounds of translucent data, volume slabs):
// premultiplied "over", back to front in composite order, and the
// conversions between premultiplied and straight alpha.
#pragma once

#include <span>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// How the intermediate results of a back-to-front composite are held.
enum class Accumulation : std::uint8_t {
    // Every "over" rounds to 8 bits, as blending into an 8-bit framebuffer
    // does; inputs and destination are rgba8.
    rgba8,
    // Sums in float and rounds once, into the destination's format; inputs
    // of any color format.
    float32,
};

// Composites the color of `region` (destination-channel coordinates) of
// the inputs into `destination`: order 0 is the back, each next input goes
// over the result so far. Inputs are taken in order, not in the sequence
// given. Color must be premultiplied and the clear color transparent black
// (the identity of "over", which lets the kernel skip pixels outside every
// region of interest); every input covers the region; the destination has
// no depth. std::invalid_argument otherwise.
void composite_alpha(std::span<const CompositeInput> inputs, Image& destination,
                     const PixelViewport& region, Accumulation accumulation, int threads = 1);

// The whole destination viewport.
void composite_alpha(std::span<const CompositeInput> inputs, Image& destination,
                     Accumulation accumulation, int threads = 1);

// Straight to premultiplied color. rgba8 rounds c * a / 255 to nearest.
void premultiply(Image& image);

// Premultiplied to straight color; pixels of alpha 0 get color 0. rgba8
// rounds c * 255 / a to nearest and clamps to 255, so premultiplying again
// restores every valid premultiplied pixel (c <= a) exactly.
void unpremultiply(Image& image);

}  // namespace tessera::composite
