#include "stereo_mode.hpp"

#include <sstream>
#include <string>

#include "tessera/core/config_error.hpp"

namespace tessera::core {

namespace {

StereoMode mode_of(const Attribute& a) {
    if (a.value == "AUTO") return StereoMode::automatic;
    if (a.value == "PASSIVE") return StereoMode::passive;
    if (a.value == "ANAGLYPH") return StereoMode::anaglyph;
    if (a.value == "QUAD") {
        throw UnsupportedError(a.where,
                               "stereo_mode QUAD (quad-buffered stereo needs a framebuffer with "
                               "left and right back buffers, which no Tessera window has; "
                               "ANAGLYPH shows both eyes in one image, PASSIVE or no stereo_mode "
                               "one image per eye)");
    }
    throw ConfigError(a.where,
                      "stereo_mode " + a.value + ": expected AUTO, PASSIVE, ANAGLYPH or QUAD");
}

// `[ RED GREEN BLUE ]` or any part of it, as Equalizer writes a mask.
ColorMask mask_of(const Attribute& a) {
    const auto fail = [&] {
        throw ConfigError(a.where, a.name + " " + a.value +
                                       ": expected a list of RED, GREEN and BLUE in brackets, "
                                       "as [ RED ] or [ GREEN BLUE ]");
    };
    std::istringstream words(a.value);
    std::string word;
    if (!(words >> word) || word != "[") fail();
    ColorMask mask;
    bool closed = false;
    while (words >> word) {
        if (closed) fail();
        if (word == "]") {
            closed = true;
        } else if (word == "RED") {
            mask.red = true;
        } else if (word == "GREEN") {
            mask.green = true;
        } else if (word == "BLUE") {
            mask.blue = true;
        } else {
            fail();
        }
    }
    if (!closed) fail();
    return mask;
}

}  // namespace

bool is_stereo_attribute(const Attribute& a) {
    return a.name == "stereo_mode" || a.name == "stereo_anaglyph_left_mask" ||
           a.name == "stereo_anaglyph_right_mask";
}

StereoAttributes stereo_attributes(const Compound& compound) {
    StereoAttributes stereo;
    for (const Attribute& a : compound.attributes) {
        if (a.name == "stereo_mode") {
            stereo.mode = mode_of(a);
        } else if (a.name == "stereo_anaglyph_left_mask") {
            stereo.left = mask_of(a);
        } else if (a.name == "stereo_anaglyph_right_mask") {
            stereo.right = mask_of(a);
        }
    }
    return stereo;
}

StereoAttributes inherit(const StereoAttributes& parent, const StereoAttributes& own) {
    return {own.mode ? own.mode : parent.mode, own.left ? own.left : parent.left,
            own.right ? own.right : parent.right};
}

bool sets_stereo(const Compound& compound) {
    for (const Attribute& a : compound.attributes) {
        if (is_stereo_attribute(a)) return true;
    }
    return false;
}

std::optional<Anaglyph> anaglyph_of(const StereoAttributes& stereo, EyeMask eyes) {
    if (stereo.mode != StereoMode::anaglyph || !eyes.has(Eye::left) || !eyes.has(Eye::right)) {
        return std::nullopt;
    }
    Anaglyph anaglyph;
    if (stereo.left) anaglyph.left = *stereo.left;
    if (stereo.right) anaglyph.right = *stereo.right;
    return anaglyph;
}

}  // namespace tessera::core
