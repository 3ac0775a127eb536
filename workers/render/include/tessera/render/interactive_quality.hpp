// What the frames planned as interactive (core::FramePlan::interactive)
// are drawn at, beside the lower resolution the planner gives them: meshes
// at the scene data's level of detail (SceneData's `lod`), volumes sampled
// farther apart, and the effects drawn through passes of their own left
// out unless kept.
#pragma once

namespace tessera::render {

struct InteractiveQuality {
    // Volumes' sample distance times this, >= 1. The opacity unit distance
    // stays the voxel, so a ray's total opacity holds while its samples thin.
    double sample_distance_scale = 1;
    // Shadows, ambient occlusion, FXAA and depth peeling stay on.
    bool effects = false;
    friend bool operator==(const InteractiveQuality&, const InteractiveQuality&) = default;
};

}  // namespace tessera::render
