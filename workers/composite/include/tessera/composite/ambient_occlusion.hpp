// Screen-space ambient occlusion of a finished frame, from its color and
// depth alone: each pixel is darkened by how much of the hemisphere over its
// surface the frame's own surfaces hide, as sampled around it. It runs on
// the composited frame, so a frame composited from tiles or ranges is
// darkened exactly as one window's: no part of a frame has the pixels
// around its border.
#pragma once

#include "tessera/composite/image.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::composite {

struct Occlusion {
    double radius = 0.05;  // of the sampled hemisphere, in view-space units
    int kernel_size = 32;  // samples per pixel, 1..1000
    double bias = 0.01;    // depth difference below which a sample does not occlude
    bool blur = false;     // a 3x3 Gaussian of the occlusion before it darkens
};

// Darkens the rgba8 `frame` in place, which has depth, as drawn
// through `frustum` (its whole viewport; window depth in [0, 1], 1 the
// background, which stays as it is). Per pixel: the surface's position
// and normal from the depth around it, `kernel_size` samples in the
// hemisphere of `radius` over it (one fixed sequence, turned by an angle
// that is a hash of the pixel's place), and each sample occludes where
// the frame's surface there lies in front of it by more than `bias` (fully
// a tenth of the radius beyond), weighted down where that surface is
// farther than `radius` from the pixel's. Color is multiplied by 1 - occluded / kernel_size, alpha
// kept. A surface so steep to the view that neighbouring pixels lie more
// than four radii apart in depth is taken for an edge there, and may
// darken itself by a few levels. Deterministic: the same frame gives the same bytes for any
// `threads`. Throws std::invalid_argument for a frame without depth, not
// rgba8, or parameters out of their ranges.
void ambient_occlusion(Image& frame, const core::PlanFrustum& frustum, const Occlusion& occlusion,
                       int threads = 1);

}  // namespace tessera::composite
