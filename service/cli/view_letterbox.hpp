// Where an image goes in a window of another shape: as large as fits,
// its aspect kept, centred, the rest of the window left as bars.
#pragma once

namespace tessera::cli {

// Pixels, origin at a corner; the same numbers whichever corner, as the
// bars are symmetric (an odd pixel left over goes after the image).
struct Viewport {
    int x = 0, y = 0, width = 0, height = 0;
    friend bool operator==(const Viewport&, const Viewport&) = default;
};

// Throws std::invalid_argument for an image without pixels; a window
// without pixels (minimized) gets an empty viewport.
Viewport letterbox(int image_width, int image_height, int window_width, int window_height);

}  // namespace tessera::cli
