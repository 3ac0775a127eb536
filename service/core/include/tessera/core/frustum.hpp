// Frusta from the physical display description: walls, projectors, eyes.
// Equalizer's convention: a wall is a rectangle in observer space (meters);
// an eye looks at it through an off-axis frustum whose near plane is parallel
// to the wall.
#pragma once

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/core/pixel_viewport.hpp"

namespace tessera::core {

// The wall a projector lights: the projector sits at `origin` looking along
// -z turned by `hpr` (roll about z first, then pitch about x, then heading
// about y; degrees, right-handed), and the wall is the fov[0] × fov[1] degree
// rectangle `distance` meters away. Throws std::invalid_argument unless
// distance > 0 and both angles lie in (0, 180).
Wall wall_of(const Projection& projection);

// The part of a wall a fractional viewport of it covers (sort-first tiles,
// canvas segments, views).
Wall sub_wall(const Wall& wall, const Viewport& fraction);

struct EyeFrustum {
    PlanFrustum frustum;
    Matrix4 view_matrix;
};

// Off-axis frustum for an eye (observer space, meters) looking at a wall.
// view_matrix takes observer space to the eye's frame: origin at the eye,
// +x along the wall's bottom edge, +y up the wall, +z the wall's normal
// towards the eye, so the eye looks along -z and the wall is parallel to the
// near plane. frustum is [left right bottom top] at `near`, plus near and far.
// A wall whose corners miss a right angle by less than 1e-3 (corners printed
// with few digits) is treated as the rectangle spanned by its bottom edge and
// the part of its left edge orthogonal to it. An HMD wall moves with the
// head: pass it already transformed by the head matrix. Throws
// std::invalid_argument for a degenerate or clearly non-rectangular wall or
// bad near/far, and std::domain_error when the eye is not in front of the wall.
EyeFrustum eye_frustum(const Wall& wall, const Vec3& eye, double near, double far);

// The sub-rectangle of a frustum a fractional viewport covers:
// left' = left + (right - left) * x and so on, evaluated from the nearer end
// so that x = 0 and x = 1 reproduce the parent's edges exactly and the error
// stays within a few ulps of the parent's extent, also for tiles far off axis.
// Throws std::invalid_argument for a non-finite fraction.
PlanFrustum sub_frustum(const PlanFrustum& parent, const Viewport& fraction);

// The same for a pixel tile of a pixel viewport: the fraction edges come from
// integers, so neighbouring tiles get bit-identical shared edges. Throws
// std::invalid_argument when `parent_pixels` is empty.
PlanFrustum sub_frustum(const PlanFrustum& parent, const PixelViewport& parent_pixels,
                        const PixelViewport& tile);

// An eye's position in observer space: the head matrix (column-major, the
// observer's tracked head, identity by default) applied to the eye's offset
// along the head's x axis: -eye_base/2 for the left eye, +eye_base/2 for the
// right, 0 for the cyclop eye. Throws std::invalid_argument for a value that
// is not one eye.
Vec3 eye_position(Eye eye, double eye_base, const Matrix4& head = identity_matrix());

// The pixels of `viewport` that anything inside the box from `lo` to `hi`
// can cover when drawn onto it through `frustum` from `view_matrix`: the
// rectangle around the box's corners as projected, grown by `margin`
// pixels (rasterization and filters reach past the exact edge) and cut to
// the viewport; empty when the box lies beside the frustum. All of the
// viewport when a corner lies on or behind the eye's plane, where the
// projection folds over.
PixelViewport footprint(const Vec3& lo, const Vec3& hi, const PlanFrustum& frustum,
                        const Matrix4& view_matrix, const PixelViewport& viewport, int margin);

}  // namespace tessera::core
