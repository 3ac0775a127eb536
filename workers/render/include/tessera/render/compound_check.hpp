// What a scene needs of the compounds that draw it, checked on a frame's
// plan before a session or a render starts: a picture a decomposition
// would get wrong is refused, naming the compound and why, never drawn
// silently different from one window's.
#pragma once

#include "tessera/core/frame_plan.hpp"
#include "tessera/render/scene.hpp"

namespace tessera::render {

// Throws std::invalid_argument when `plan` composites by depth a scene
// that is not opaque (the depth test would drop whole slabs of volumes and
// translucent meshes); draws a range of translucent meshes (no order of
// ranges blends them right); draws a range of a scene with shadows (its
// casters are missing); or draws part of a destination's frame, a tile of
// a 2D split or a range of a DB one, for a scene whose screen-space effects
// need the whole frame.
void check_compounds(const Scene& scene, const core::FramePlan& plan);

}  // namespace tessera::render
