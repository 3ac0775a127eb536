// Anaglyph stereo as a plan carries it: a plain value type, shared with the
// compositing kernel that makes the image.
#pragma once

namespace tessera::core {

// The color channels a draw writes, as glColorMask's first three.
struct ColorMask {
    bool red = false;
    bool green = false;
    bool blue = false;
    friend bool operator==(const ColorMask&, const ColorMask&) = default;
};

// Anaglyph stereo: both eyes in one image, each through its color mask,
// the right eye last (Equalizer draws it after the left). Equalizer's
// default masks: red for the left eye, green and blue for the right.
struct Anaglyph {
    ColorMask left{true, false, false};
    ColorMask right{false, true, true};
    friend bool operator==(const Anaglyph&, const Anaglyph&) = default;
};

}  // namespace tessera::core
