// Equalizer's stereo attributes of a compound: `stereo_mode` and the
// anaglyph color masks, inherited down the compound tree as Equalizer's
// compound attributes are. With no stereo mode a stereo destination shows
// one image per eye (each eye as its own buffer, as passive stereo and a
// quad-buffered window's two back buffers hold them); ANAGLYPH shows both
// in one image through the masks.
#pragma once

#include <optional>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::core {

enum class StereoMode : std::uint8_t { automatic, passive, anaglyph };

struct StereoAttributes {
    std::optional<StereoMode> mode;
    std::optional<ColorMask> left;   // stereo_anaglyph_left_mask
    std::optional<ColorMask> right;  // stereo_anaglyph_right_mask
};

// The stereo attributes `compound` sets itself. Throws ConfigError naming
// the attribute for a mode or a mask color Equalizer does not have, and
// UnsupportedError for `stereo_mode QUAD`: quad-buffered stereo needs a GL
// framebuffer with left and right back buffers, which none of Tessera's
// windows (synthetic, EGL, OSMesa, GLFW) asks for.
StereoAttributes stereo_attributes(const Compound& compound);

// What `own` sets, else what `parent` has.
StereoAttributes inherit(const StereoAttributes& parent, const StereoAttributes& own);

// Whether `attribute` is one of the stereo attributes above.
bool is_stereo_attribute(const Attribute& attribute);

// Whether `compound` sets any stereo attribute.
bool sets_stereo(const Compound& compound);

// A destination's anaglyph, for the stereo attributes it has and the eyes
// it shows: set only for ANAGLYPH on a destination that shows both eyes
// (a MONO view shows the cyclop eye alone, whatever the mode).
std::optional<Anaglyph> anaglyph_of(const StereoAttributes& stereo, EyeMask eyes);

}  // namespace tessera::core
