#include "unsupported.hpp"

#include "stereo_mode.hpp"
#include "tessera/core/config_error.hpp"

namespace tessera::core {

namespace {

const char* equalizer_name(Equalizer::Kind kind) {
    switch (kind) {
        case Equalizer::Kind::load:
            return "load_equalizer";
        case Equalizer::Kind::tree:
            return "tree_equalizer";
        case Equalizer::Kind::view:
            return "view_equalizer";
        case Equalizer::Kind::framerate:
            return "framerate_equalizer";
        case Equalizer::Kind::dfr:
            return "DFR_equalizer";
        case Equalizer::Kind::monitor:
            return "monitor_equalizer";
        case Equalizer::Kind::tile:
            return "tile_equalizer";
    }
    return "equalizer";
}

void refuse_equalizer(const Equalizer& equalizer) {
    const char* name = equalizer_name(equalizer.kind);
    if (equalizer.kind == Equalizer::Kind::framerate || equalizer.kind == Equalizer::Kind::view) {
        // They have no knobs in Equalizer either.
        for (const Attribute& attribute : equalizer.attributes) {
            throw UnsupportedError(attribute.where, std::string(name) + " " + attribute.name);
        }
        return;
    }
    if (equalizer.kind != Equalizer::Kind::load && equalizer.kind != Equalizer::Kind::tree) {
        throw UnsupportedError(equalizer.where, name);
    }
    // Damping and the other tuning knobs steer later frames only; the first
    // frame's even split does not depend on them, but a knob the equalizer
    // will not know is refused now rather than ignored then.
    for (const Attribute& attribute : equalizer.attributes) {
        if (attribute.name != "boundary" && attribute.name != "resistance") {
            throw UnsupportedError(attribute.where, std::string(name) + " " + attribute.name);
        }
    }
}

}  // namespace

void refuse_unsupported(const Compound& compound) {
    if (compound.pixel) throw UnsupportedError(compound.pixel->where, "pixel");
    if (compound.subpixel) throw UnsupportedError(compound.subpixel->where, "subpixel");
    if (compound.zoom) throw UnsupportedError(compound.where, "zoom");
    // The stereo attributes the planner reads; a QUAD mode is refused there.
    stereo_attributes(compound);
    for (const Attribute& attribute : compound.attributes) {
        if (is_stereo_attribute(attribute)) continue;
        throw UnsupportedError(attribute.where, attribute.name);
    }
    for (const Equalizer& equalizer : compound.equalizers) refuse_equalizer(equalizer);
    for (const Frame& frame : compound.output_frames) {
        if (frame.zoom) throw UnsupportedError(frame.where, "zoom");
    }
    for (const Frame& frame : compound.input_frames) {
        if (frame.zoom) throw UnsupportedError(frame.where, "zoom");
    }
    for (const Compound& child : compound.children) refuse_unsupported(child);
}

}  // namespace tessera::core
