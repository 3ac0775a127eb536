// What a scene needs of the compounds that draw it, checked on a frame's
// plan before a session or a render starts: a picture a decomposition
// would get wrong is refused, naming the compound and why, never drawn
// silently different from one window's.
#pragma once

#include "tessera/core/frame_plan.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/scene.hpp"

namespace tessera::render {

// What the plans of the scene's frames must carry beyond what the config
// says, set on `request`: depth in every frame read back, when the scene's
// ambient occlusion darkens the composited frame by its depth.
void plan_for(const Scene& scene, core::PlanRequest& request);

// Throws std::invalid_argument when `plan` composites by depth a scene
// that is not opaque (the depth test would drop whole slabs of volumes and
// translucent meshes); blends by alpha the slabs of an opaque scene (its
// frames are cleared to its background); draws a range of translucent meshes (no order of
// ranges blends them right); reads back a frame without depth for a
// scene with ambient occlusion (a plan not made with plan_for); or draws
// into float color planes a scene multisamples.
void check_compounds(const Scene& scene, const core::FramePlan& plan);

}  // namespace tessera::render
