#include "tessera/core/matrix.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "number_text.hpp"

namespace tessera::core {

namespace {

Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 scaled(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }

using detail::number_text;

}  // namespace

Matrix4 identity_matrix() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Matrix4 multiply(const Matrix4& a, const Matrix4& b) {
    Matrix4 m{};
    for (int column = 0; column < 4; ++column) {
        for (int row = 0; row < 4; ++row) {
            double sum = 0;
            for (int k = 0; k < 4; ++k) sum += a[k * 4 + row] * b[column * 4 + k];
            m[column * 4 + row] = sum;
        }
    }
    return m;
}

Vec3 transform_point(const Matrix4& m, const Vec3& p) {
    return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12],
            m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
            m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

Matrix4 translation(const Vec3& offset) {
    Matrix4 m = identity_matrix();
    m[12] = offset.x;
    m[13] = offset.y;
    m[14] = offset.z;
    return m;
}

Matrix4 rotation(const Vec3& axis, double degrees) {
    const double length = std::sqrt(dot(axis, axis));
    if (!(length > 0) || !std::isfinite(length) || !std::isfinite(degrees)) {
        throw std::invalid_argument("rotation: axis " + number_text(axis) + " by " +
                                    number_text(degrees) +
                                    " degrees; expected a finite non-zero axis and angle");
    }
    const Vec3 n = scaled(axis, 1 / length);
    const double radians = degrees * std::numbers::pi / 180;
    const double c = std::cos(radians);
    const double s = std::sin(radians);
    const double t = 1 - c;
    // Rodrigues' formula, written column by column.
    return {t * n.x * n.x + c,
            t * n.x * n.y + s * n.z,
            t * n.x * n.z - s * n.y,
            0,
            t * n.x * n.y - s * n.z,
            t * n.y * n.y + c,
            t * n.y * n.z + s * n.x,
            0,
            t * n.x * n.z + s * n.y,
            t * n.y * n.z - s * n.x,
            t * n.z * n.z + c,
            0,
            0,
            0,
            0,
            1};
}

Matrix4 look_at(const Vec3& position, const Vec3& focal_point, const Vec3& view_up) {
    const Vec3 forward = minus(focal_point, position);
    const double distance = std::sqrt(dot(forward, forward));
    if (!(distance > 0) || !std::isfinite(distance)) {
        throw std::invalid_argument("look_at: position " + number_text(position) +
                                    " and focal point " + number_text(focal_point) +
                                    "; expected two distinct finite points");
    }
    const Vec3 f = scaled(forward, 1 / distance);
    const Vec3 side = cross(f, view_up);
    const double side_length = std::sqrt(dot(side, side));
    // A relative threshold: an up vector within ~1e-12 rad of the view
    // direction leaves the camera's roll to rounding noise.
    const double up_length = std::sqrt(dot(view_up, view_up));
    if (!(side_length > 1e-12 * up_length) || !std::isfinite(side_length)) {
        throw std::invalid_argument("look_at: view up " + number_text(view_up) +
                                    " is parallel to the view direction " + number_text(f) +
                                    "; expected a finite up vector not parallel to it");
    }
    const Vec3 s = scaled(side, 1 / side_length);
    const Vec3 u = cross(s, f);
    return {s.x,
            u.x,
            -f.x,
            0,  //
            s.y,
            u.y,
            -f.y,
            0,  //
            s.z,
            u.z,
            -f.z,
            0,  //
            -dot(s, position),
            -dot(u, position),
            dot(f, position),
            1};
}

Matrix4 projection_matrix(const PlanFrustum& f) {
    const bool finite = std::isfinite(f.left) && std::isfinite(f.right) &&
                        std::isfinite(f.bottom) && std::isfinite(f.top) && std::isfinite(f.near) &&
                        std::isfinite(f.far);
    if (!finite || !(f.near > 0) || !(f.far > f.near) || f.left == f.right || f.bottom == f.top) {
        throw std::invalid_argument("projection_matrix: frustum [" + number_text(f.left) + " " +
                                    number_text(f.right) + " " + number_text(f.bottom) + " " +
                                    number_text(f.top) + " " + number_text(f.near) + " " +
                                    number_text(f.far) +
                                    "]; expected finite values with 0 < near < far, "
                                    "left != right, bottom != top");
    }
    const double width = f.right - f.left;
    const double height = f.top - f.bottom;
    const double depth = f.far - f.near;
    return {2 * f.near / width,
            0,
            0,
            0,
            0,
            2 * f.near / height,
            0,
            0,
            (f.right + f.left) / width,
            (f.top + f.bottom) / height,
            -(f.far + f.near) / depth,
            -1,
            0,
            0,
            -2 * f.far * f.near / depth,
            0};
}

}  // namespace tessera::core
