// Anaglyph stereo: the two eyes of a destination in one image, as a window
// with one color buffer holds them when each eye is drawn through its color
// mask, the left eye first.
#pragma once

#include "tessera/composite/image.hpp"
#include "tessera/core/anaglyph.hpp"

namespace tessera::composite {

// Writes into `right` (the last eye drawn) the anaglyph of both eyes: each
// color channel from the right eye where its mask has it, else from the
// left eye where its mask has it, else the clear value (a channel neither
// eye writes keeps what the clear left); alpha and depth from the right eye,
// as the last pass writes them. Both are rgba8 images of one viewport and
// clear value. Throws std::invalid_argument naming what differs.
void anaglyph(const Image& left, Image& right, const core::Anaglyph& masks);

}  // namespace tessera::composite
