// A translucent image over an opaque background: what a destination shows
// once its frames are composited back to front.
#pragma once

#include <array>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// "Over" of the premultiplied rgba8 `image` onto the opaque `background`
// (red, green, blue in [0, 1]): c + (1 - a) b per channel, rounded half up
// and clamped to 255, alpha 255. The clear color becomes the background,
// and the region of interest is found again against it. Throws
// std::invalid_argument for another color format, straight alpha or a
// background outside [0, 1].
void flatten(Image& image, const std::array<double, 3>& background);

}  // namespace tessera::composite
