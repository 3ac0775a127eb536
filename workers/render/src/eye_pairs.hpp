// Anaglyph destinations show both eyes as one image: the eye taken first
// waits here until the other is taken, then both become one image.
#pragma once

#include <map>
#include <optional>

#include "tessera/core/frame_plan.hpp"
#include "tessera/render/pipeline.hpp"

namespace tessera::render {

class EyePairs {
public:
    // `image`, one eye of a destination with `masks`: nothing while the
    // other eye is still to come, then the two as one image (composite::
    // anaglyph; eye cyclop, as a window with one color buffer shows it).
    // Throws std::runtime_error for the same eye twice.
    std::optional<DestinationImage> add(DestinationImage image, const core::Anaglyph& masks);

    // Throws std::runtime_error naming a destination of `plan` whose other
    // eye never came.
    void check_done(const core::FramePlan& plan) const;

private:
    std::map<int, DestinationImage> waiting_;  // by destination
};

}  // namespace tessera::render
