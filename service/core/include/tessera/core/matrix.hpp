// 4×4 transforms in OpenGL's column-major layout (element (row, column) at
// index column * 4 + row), the form the planner hands to render workers.
#pragma once

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::core {

Matrix4 identity_matrix();

// a · b: applying the result applies b first, then a.
Matrix4 multiply(const Matrix4& a, const Matrix4& b);

// An affine transform of a point (w = 1); the bottom row is ignored, so this
// is meant for view and model matrices, not projections.
Vec3 transform_point(const Matrix4& m, const Vec3& p);

Matrix4 translation(const Vec3& offset);

// Right-handed rotation about `axis` (any length > 0) by `degrees`.
Matrix4 rotation(const Vec3& axis, double degrees);

// gluLookAt: world to a camera at `position` whose -z points at `focal_point`
// and whose +y is `view_up` made orthogonal to the view direction. Throws
// std::invalid_argument when the position and focal point coincide or the
// up vector is parallel to the view direction.
Matrix4 look_at(const Vec3& position, const Vec3& focal_point, const Vec3& view_up);

// glFrustum of a plan frustum. Throws std::invalid_argument unless
// 0 < near < far, left != right, bottom != top, all finite.
Matrix4 projection_matrix(const PlanFrustum& f);

}  // namespace tessera::core
