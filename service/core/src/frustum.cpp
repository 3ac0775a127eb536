#include "tessera/core/frustum.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "number_text.hpp"

namespace tessera::core {

namespace {

Vec3 plus(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 scaled(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
bool finite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

using detail::number_text;

std::string number_text(const Wall& w) {
    return "{bottom_left " + number_text(w.bottom_left) + " bottom_right " +
           number_text(w.bottom_right) + " top_left " + number_text(w.top_left) + "}";
}

bool finite(const Viewport& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.w) && std::isfinite(v.h);
}

// a + (b - a) * t evaluated from the nearer end: exact at t = 0 and t = 1
// (1 - t is exact for t in [1/2, 1]), so a split's outer tiles end exactly on
// the parent's edges.
double lerp(double a, double b, double t) {
    return t <= 0.5 ? a + (b - a) * t : b - (b - a) * (1 - t);
}

Vec3 point_on(const Wall& wall, double s, double t) {
    const Vec3 u = minus(wall.bottom_right, wall.bottom_left);
    const Vec3 v = minus(wall.top_left, wall.bottom_left);
    return plus(wall.bottom_left, plus(scaled(u, s), scaled(v, t)));
}

// Corners printed with five or six digits leave a wall off square by ~1e-5;
// anything beyond 1e-3 is a different shape, not rounding.
constexpr double max_skew = 1e-3;

}  // namespace

Wall wall_of(const Projection& projection) {
    const auto& fov = projection.fov;
    if (!finite(projection.origin) || !finite(projection.hpr) ||
        !std::isfinite(projection.distance) || !(projection.distance > 0) || !(fov[0] > 0) ||
        !(fov[0] < 180) || !(fov[1] > 0) || !(fov[1] < 180)) {
        throw std::invalid_argument(
            "wall_of: projection {origin " + number_text(projection.origin) + " distance " +
            number_text(projection.distance) + " fov [" + number_text(fov[0]) + " " +
            number_text(fov[1]) + "] hpr " + number_text(projection.hpr) +
            "}; expected distance > 0 and fov angles in (0 180)");
    }
    const double half_width = projection.distance * std::tan(fov[0] * std::numbers::pi / 360);
    const double half_height = projection.distance * std::tan(fov[1] * std::numbers::pi / 360);
    // Equalizer's order: roll in the projector's image plane, then pitch,
    // then heading; hpr.x is the heading, hpr.y the pitch, hpr.z the roll.
    const Matrix4 pitch_roll =
        multiply(rotation({1, 0, 0}, projection.hpr.y), rotation({0, 0, 1}, projection.hpr.z));
    const Matrix4 orientation = multiply(rotation({0, 1, 0}, projection.hpr.x), pitch_roll);
    const Matrix4 placement = multiply(translation(projection.origin), orientation);
    Wall wall;
    const double d = projection.distance;
    wall.bottom_left = transform_point(placement, {-half_width, -half_height, -d});
    wall.bottom_right = transform_point(placement, {half_width, -half_height, -d});
    wall.top_left = transform_point(placement, {-half_width, half_height, -d});
    wall.type = Wall::Type::fixed;
    return wall;
}

Wall sub_wall(const Wall& wall, const Viewport& fraction) {
    if (!finite(fraction)) {
        throw std::invalid_argument("sub_wall: viewport " + number_text(fraction) +
                                    "; expected finite values");
    }
    Wall part = wall;
    part.bottom_left = point_on(wall, fraction.x, fraction.y);
    part.bottom_right = point_on(wall, fraction.x + fraction.w, fraction.y);
    part.top_left = point_on(wall, fraction.x, fraction.y + fraction.h);
    return part;
}

EyeFrustum eye_frustum(const Wall& wall, const Vec3& eye, double near, double far) {
    if (!std::isfinite(near) || !std::isfinite(far) || !(near > 0) || !(far > near)) {
        throw std::invalid_argument("eye_frustum: near " + number_text(near) + " far " +
                                    number_text(far) + "; expected finite 0 < near < far");
    }
    const Vec3 u = minus(wall.bottom_right, wall.bottom_left);
    const Vec3 v = minus(wall.top_left, wall.bottom_left);
    const double width = std::sqrt(dot(u, u));
    const double side = std::sqrt(dot(v, v));
    if (!finite(u) || !finite(v) || !(width > 0) || !(side > 0) || !std::isfinite(width) ||
        !std::isfinite(side)) {
        throw std::invalid_argument("eye_frustum: wall " + number_text(wall) +
                                    "; expected finite corners spanning a non-empty rectangle");
    }
    const Vec3 x = scaled(u, 1 / width);
    const double along = dot(x, v);
    if (std::abs(along) > max_skew * side) {
        throw std::invalid_argument(
            "eye_frustum: wall " + number_text(wall) + " is not a rectangle (edges at cos " +
            number_text(along / side) + "); expected a right angle at bottom_left");
    }
    const Vec3 up = minus(v, scaled(x, along));
    const double height = std::sqrt(dot(up, up));
    const Vec3 y = scaled(up, 1 / height);
    const Vec3 z = cross(x, y);

    if (!finite(eye)) {
        throw std::invalid_argument("eye_frustum: eye " + number_text(eye) + "; expected finite");
    }
    const Vec3 offset = minus(eye, wall.bottom_left);
    const double ex = dot(x, offset);
    const double ey = dot(y, offset);
    const double distance = dot(z, offset);
    if (!(distance > 0)) {
        throw std::domain_error("eye_frustum: eye " + number_text(eye) + " is " +
                                number_text(distance) + " m from the plane of wall " +
                                number_text(wall) +
                                "; expected it in front of the wall (distance > 0)");
    }
    const double ratio = near / distance;

    EyeFrustum result;
    result.frustum = {-ex * ratio, (width - ex) * ratio, -ey * ratio, (height - ey) * ratio, near,
                      far};
    result.view_matrix = {x.x,          y.x,          z.x,          0,  //
                          x.y,          y.y,          z.y,          0,  //
                          x.z,          y.z,          z.z,          0,  //
                          -dot(x, eye), -dot(y, eye), -dot(z, eye), 1};
    return result;
}

PlanFrustum sub_frustum(const PlanFrustum& parent, const Viewport& fraction) {
    if (!finite(fraction)) {
        throw std::invalid_argument("sub_frustum: viewport " + number_text(fraction) +
                                    "; expected finite values");
    }
    return {lerp(parent.left, parent.right, fraction.x),
            lerp(parent.left, parent.right, fraction.x + fraction.w),
            lerp(parent.bottom, parent.top, fraction.y),
            lerp(parent.bottom, parent.top, fraction.y + fraction.h),
            parent.near,
            parent.far};
}

PlanFrustum sub_frustum(const PlanFrustum& parent, const PixelViewport& parent_pixels,
                        const PixelViewport& tile) {
    if (parent_pixels.empty()) {
        throw std::invalid_argument(
            "sub_frustum: parent pixel viewport [" + std::to_string(parent_pixels.x) + " " +
            std::to_string(parent_pixels.y) + " " + std::to_string(parent_pixels.w) + " " +
            std::to_string(parent_pixels.h) + "] is empty; expected w, h > 0");
    }
    const double w = parent_pixels.w;
    const double h = parent_pixels.h;
    const int left = tile.x - parent_pixels.x;
    const int bottom = tile.y - parent_pixels.y;
    return {lerp(parent.left, parent.right, left / w),
            lerp(parent.left, parent.right, (left + tile.w) / w),
            lerp(parent.bottom, parent.top, bottom / h),
            lerp(parent.bottom, parent.top, (bottom + tile.h) / h),
            parent.near,
            parent.far};
}

Vec3 eye_position(Eye eye, double eye_base, const Matrix4& head) {
    if (!std::isfinite(eye_base) || eye_base < 0) {
        throw std::invalid_argument("eye_position: eye_base " + number_text(eye_base) +
                                    "; expected a finite distance >= 0 in meters");
    }
    switch (eye) {
        case Eye::cyclop:
            return transform_point(head, {0, 0, 0});
        case Eye::left:
            return transform_point(head, {-eye_base / 2, 0, 0});
        case Eye::right:
            return transform_point(head, {eye_base / 2, 0, 0});
    }
    throw std::invalid_argument("eye_position: eye value " + std::to_string(static_cast<int>(eye)) +
                                "; expected one of cyclop, left, right");
}

PixelViewport footprint(const Vec3& lo, const Vec3& hi, const PlanFrustum& frustum,
                        const Matrix4& view_matrix, const PixelViewport& viewport, int margin) {
    if (viewport.empty()) return {};
    const Matrix4 m = multiply(projection_matrix(frustum), view_matrix);
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0;
    double x1 = -x0, y1 = -x0;
    for (int corner = 0; corner < 8; ++corner) {
        const double p[3] = {corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y,
                             corner & 4 ? hi.z : lo.z};
        double clip[4];
        for (int r = 0; r < 4; ++r) {
            clip[r] = m[std::size_t(r)] * p[0] + m[std::size_t(4 + r)] * p[1] +
                      m[std::size_t(8 + r)] * p[2] + m[std::size_t(12 + r)];
        }
        if (!(clip[3] > 0)) return viewport;
        x0 = std::min(x0, clip[0] / clip[3]);
        x1 = std::max(x1, clip[0] / clip[3]);
        y0 = std::min(y0, clip[1] / clip[3]);
        y1 = std::max(y1, clip[1] / clip[3]);
    }
    // Normalized device coordinates [-1, 1] span the viewport; rounded out,
    // and clamped first so that far-off corners cannot overflow an int.
    auto column = [&](double ndc) {
        return viewport.x + viewport.w * (std::clamp(ndc, -3.0, 3.0) + 1) / 2;
    };
    auto row = [&](double ndc) {
        return viewport.y + viewport.h * (std::clamp(ndc, -3.0, 3.0) + 1) / 2;
    };
    const int left = int(std::floor(column(x0))) - margin;
    const int right = int(std::ceil(column(x1))) + margin;
    const int bottom = int(std::floor(row(y0))) - margin;
    const int top = int(std::ceil(row(y1))) + margin;
    const int cx0 = std::max(left, viewport.x), cx1 = std::min(right, viewport.x + viewport.w);
    const int cy0 = std::max(bottom, viewport.y), cy1 = std::min(top, viewport.y + viewport.h);
    if (cx1 <= cx0 || cy1 <= cy0) return {};
    return {cx0, cy0, cx1 - cx0, cy1 - cy0};
}

}  // namespace tessera::core
