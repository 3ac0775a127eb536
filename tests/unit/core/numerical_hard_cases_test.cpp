// Numerical hard cases of the planner's geometry, one named test each.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tessera/core/frustum.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {
namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

double relative_error(const PlanFrustum& a, const PlanFrustum& b, const PlanFrustum& parent) {
    const double scale = std::max({std::abs(parent.left), std::abs(parent.right),
                                   std::abs(parent.bottom), std::abs(parent.top)});
    return std::max({std::abs(a.left - b.left), std::abs(a.right - b.right),
                     std::abs(a.bottom - b.bottom), std::abs(a.top - b.top)}) /
           scale;
}

bool finite(const Matrix4& m) {
    return std::all_of(m.begin(), m.end(), [](double v) { return std::isfinite(v); });
}

Vec3 project(const Matrix4& m, const Vec3& p) {
    const double w = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
    const Vec3 clip = transform_point(m, p);
    return {clip.x / w, clip.y / w, clip.z / w};
}

double length(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

// Column (or row) tiles of width 1 across a whole 8K window: each pixel
// viewport starts where the previous ends, each frustum starts bit for bit
// where the previous ends, and the sub-wall of every tile, seen from the eye,
// is that tile's frustum.
void check_one_pixel_tiles(bool columns) {
    const PixelViewport window{0, 0, 7680, 4320};
    const int count = columns ? window.w : window.h;
    const Wall wall;  // 1.6 x 1 m, axis-aligned
    const Vec3 eye{0.1, -0.05, 0};
    const PlanFrustum whole = eye_frustum(wall, eye, 0.1, 100).frustum;
    PlanFrustum previous{};
    for (int k = 0; k < count; ++k) {
        const Viewport fraction = columns ? Viewport{double(k) / count, 0, 1.0 / count, 1}
                                          : Viewport{0, double(k) / count, 1, 1.0 / count};
        const PixelViewport tile = apply_viewport(window, fraction);
        ASSERT_EQ(tile, columns ? (PixelViewport{k, 0, 1, window.h})
                                : (PixelViewport{0, k, window.w, 1}))
            << "tile " << k;
        const PlanFrustum f = sub_frustum(whole, window, tile);
        const double start = columns ? f.left : f.bottom;
        const double end = columns ? f.right : f.top;
        ASSERT_LT(start, end) << "tile " << k;
        ASSERT_EQ(start, k == 0 ? (columns ? whole.left : whole.bottom)
                                : (columns ? previous.right : previous.top))
            << "tile " << k;
        // The fraction form differs from the pixel form by the rounding of
        // k/n + 1/n against (k+1)/n: an ulp or two of the parent's extent.
        ASSERT_LE(relative_error(sub_frustum(whole, fraction), f, whole), 4 * eps) << "tile " << k;
        // An axis-aligned wall keeps the sub-wall's axes exact, so only the
        // corners' own rounding (an ulp of ~1 m) is left: well inside 1e-12.
        const PlanFrustum seen = eye_frustum(sub_wall(wall, fraction), eye, 0.1, 100).frustum;
        ASSERT_LE(relative_error(seen, f, whole), 1e-12) << "tile " << k;
        previous = f;
    }
    EXPECT_EQ(columns ? previous.right : previous.top, columns ? whole.right : whole.top);
}

TEST(NumericalHardCases, OnePixelColumnTilesOf8KWindowAreAdjacentAndFrustaContiguous) {
    check_one_pixel_tiles(true);
}

TEST(NumericalHardCases, OnePixelRowTilesOf8KWindowAreAdjacentAndFrustaContiguous) {
    check_one_pixel_tiles(false);
}

TEST(NumericalHardCases, NearFarRatio1e7KeepsProjectionFiniteAndDepthMonotonic) {
    const double near = 1e-3;
    const double far = 1e4;
    const EyeFrustum e = eye_frustum(Wall{}, {0.2, 0.1, 0}, near, far);
    const Matrix4 m = projection_matrix(e.frustum);
    ASSERT_TRUE(finite(m));
    // Normalized depth over log-spaced distances from near to far: strictly
    // increasing. Its slope near far is 2 n / d^2 = 2e-11 per meter, far
    // above double resolution at 1000 samples (160 m apart there).
    double previous = -std::numeric_limits<double>::infinity();
    const int samples = 1000;
    for (int i = 0; i <= samples; ++i) {
        const double d = near * std::pow(far / near, double(i) / samples);
        const double z = project(m, {0, 0, -d}).z;
        ASSERT_TRUE(std::isfinite(z)) << "depth " << d;
        ASSERT_GT(z, previous) << "depth " << d;
        previous = z;
    }
    // The planes themselves land on -1 and 1: terms of order 1, a few ulps.
    EXPECT_NEAR(project(m, {0, 0, -near}).z, -1, 8 * eps);
    EXPECT_NEAR(project(m, {0, 0, -far}).z, 1, 8 * eps);
}

TEST(NumericalHardCases, ObserverOneMicrometreFromTheWallPlane) {
    const Wall wall;  // the plane z = -1
    const Vec3 eye{0.3, -0.2, -1 + 1e-6};
    const EyeFrustum e = eye_frustum(wall, eye, 0.1, 100);
    // near / distance = 1e5: a frustum 1.6e5 wide at the near plane.
    EXPECT_NEAR(e.frustum.left, -1.1e5, 1e5 * 1e-9);
    const Matrix4 m = multiply(projection_matrix(e.frustum), e.view_matrix);
    ASSERT_TRUE(finite(m));
    // The wall's corners still land on the frustum's edges. Each NDC value is
    // a difference of terms of order 1 computed at scale 1e5: a few ulps.
    const Vec3 bl = project(m, wall.bottom_left);
    const Vec3 tr = project(m, {0.8, 0.5, -1});
    EXPECT_NEAR(bl.x, -1, 1e-12);
    EXPECT_NEAR(bl.y, -1, 1e-12);
    EXPECT_NEAR(tr.x, 1, 1e-12);
    EXPECT_NEAR(tr.y, 1, 1e-12);
    // A 16 x 9 display-wall tiling: each tile's sub-wall seen from the eye is
    // its sub-frustum to the contract's 1e-12. The plane's distance comes out
    // bit-identical for every tile of an axis-aligned wall, so the 1e-6
    // distance costs nothing.
    for (int i = 0; i < 16; ++i) {
        for (int j = 0; j < 9; ++j) {
            const Viewport fraction{i / 16.0, j / 9.0, 1 / 16.0, 1 / 9.0};
            const PlanFrustum seen = eye_frustum(sub_wall(wall, fraction), eye, 0.1, 100).frustum;
            ASSERT_LE(relative_error(seen, sub_frustum(e.frustum, fraction), e.frustum), 1e-12)
                << "tile " << i << " " << j;
        }
    }
}

TEST(NumericalHardCases, ObserverOneMicrometreFromARotatedWallPlane) {
    const Matrix4 turn = multiply(rotation({1, 2, 3}, 37), rotation({0, 1, 0}, -64));
    Wall wall;
    wall.bottom_left = transform_point(turn, Wall{}.bottom_left);
    wall.bottom_right = transform_point(turn, Wall{}.bottom_right);
    wall.top_left = transform_point(turn, Wall{}.top_left);
    const Vec3 eye = transform_point(turn, {0.3, -0.2, -1 + 1e-6});
    const EyeFrustum e = eye_frustum(wall, eye, 0.1, 100);
    ASSERT_TRUE(finite(projection_matrix(e.frustum)));
    // Rotated corners carry an ulp of ~1 m off the plane each, and 1 m over
    // a 1e-6 m distance magnifies it 1e6 times: 2.2e-10 per ulp, so 4 ulps.
    const double tolerance = 4 * eps * 1e6;
    const EyeFrustum axis_aligned = eye_frustum(Wall{}, {0.3, -0.2, -1 + 1e-6}, 0.1, 100);
    EXPECT_LE(relative_error(e.frustum, axis_aligned.frustum, axis_aligned.frustum), tolerance);
    const Matrix4 m = multiply(projection_matrix(e.frustum), e.view_matrix);
    const Vec3 bl = project(m, wall.bottom_left);
    EXPECT_NEAR(bl.x, -1, tolerance);
    EXPECT_NEAR(bl.y, -1, tolerance);
}

// Rotations about each axis, about skew axes, and chains of them, each with
// a translation: the wall and the eye moved together as one rigid body.
std::vector<Matrix4> rigid_motions() {
    return {
        rotation({1, 0, 0}, 30),
        rotation({0, 1, 0}, -50),
        rotation({0, 0, 1}, 70),
        multiply(translation({3, -2, 5}), rotation({1, 2, 3}, 123)),
        multiply(rotation({0, 1, 0}, 90),
                 multiply(rotation({1, 0, 0}, 45), rotation({0, 0, 1}, 10))),
        multiply(translation({-7, 0.5, 2}), rotation({-1, 0.3, 0.2}, 179)),
    };
}

TEST(NumericalHardCases, NonAxisAlignedWallsKeepTheFrustumUnderJointRotation) {
    const Wall wall;
    const Vec3 eye{0.1, 0.2, 0.3};
    const EyeFrustum reference = eye_frustum(wall, eye, 0.1, 100);
    const std::vector<Vec3> points{{0, 0, -5}, {1, -2, 3}, {-0.8, 0.5, -1}, {4, 4, -4}};
    for (const Matrix4& motion : rigid_motions()) {
        Wall moved;
        moved.bottom_left = transform_point(motion, wall.bottom_left);
        moved.bottom_right = transform_point(motion, wall.bottom_right);
        moved.top_left = transform_point(motion, wall.top_left);
        const EyeFrustum e = eye_frustum(moved, transform_point(motion, eye), 0.1, 100);
        // Coordinates up to ~10 m after a rotation and a translation: a few
        // ulps of 10 against a frustum extent of ~0.1.
        EXPECT_LE(relative_error(e.frustum, reference.frustum, reference.frustum), 1e-13);
        EXPECT_EQ(e.frustum.near, reference.frustum.near);
        EXPECT_EQ(e.frustum.far, reference.frustum.far);
        // The eye's frame moved with them: a moved point looks the same.
        for (const Vec3& p : points) {
            const Vec3 a = transform_point(e.view_matrix, transform_point(motion, p));
            const Vec3 b = transform_point(reference.view_matrix, p);
            const double scale = 10 + length(p);
            EXPECT_NEAR(a.x, b.x, 8 * eps * scale);
            EXPECT_NEAR(a.y, b.y, 8 * eps * scale);
            EXPECT_NEAR(a.z, b.z, 8 * eps * scale);
        }
    }
}

TEST(NumericalHardCases, CaveWallsSeenFromTheCentreAreSymmetric) {
    // A 2 m cube around the observer, walls facing inwards, as in a CAVE
    // config: front, left, right and floor.
    const std::vector<Wall> walls{
        {{-1, -1, -1}, {1, -1, -1}, {-1, 1, -1}, Wall::Type::fixed},
        {{-1, -1, 1}, {-1, -1, -1}, {-1, 1, 1}, Wall::Type::fixed},
        {{1, -1, -1}, {1, -1, 1}, {1, 1, -1}, Wall::Type::fixed},
        {{-1, -1, 1}, {1, -1, 1}, {-1, -1, -1}, Wall::Type::fixed},
    };
    for (const Wall& wall : walls) {
        const PlanFrustum f = eye_frustum(wall, {0, 0, 0}, 0.5, 10).frustum;
        EXPECT_EQ(f, (PlanFrustum{-0.5, 0.5, -0.5, 0.5, 0.5, 10}));
    }
}

TEST(NumericalHardCases, StereoEyesDifferByTheEyeBaseWithTheRightDisparitySign) {
    const Wall wall;  // z = -1, 1.6 m wide
    const double base = 0.05;
    const double near = 0.1;
    const EyeFrustum left = eye_frustum(wall, eye_position(Eye::left, base), near, 100);
    const EyeFrustum right = eye_frustum(wall, eye_position(Eye::right, base), near, 100);
    // The left eye sits base to the left: its frustum is shifted right by
    // base * near / distance on the near plane, its frame moved left by base.
    EXPECT_NEAR(left.frustum.left - right.frustum.left, base * near, 1e-15);
    EXPECT_NEAR(left.frustum.right - right.frustum.right, base * near, 1e-15);
    EXPECT_EQ(left.frustum.bottom, right.frustum.bottom);
    EXPECT_EQ(left.frustum.top, right.frustum.top);
    EXPECT_NEAR(left.view_matrix[12] - right.view_matrix[12], base, 1e-15);

    // Where a point appears on the wall, in meters from its left edge.
    const auto on_wall = [&](const EyeFrustum& e, const Vec3& p) {
        const Matrix4 m = multiply(projection_matrix(e.frustum), e.view_matrix);
        return (project(m, p).x + 1) / 2 * 1.6 - 0.8;
    };
    // Behind the wall: uncrossed, the left eye sees it further left. A point
    // at z = -3 crosses the wall plane 1/3 of the way from each eye to it.
    const Vec3 behind{0, 0, -3};
    EXPECT_NEAR(on_wall(left, behind), -base / 3, 1e-15);
    EXPECT_NEAR(on_wall(right, behind), base / 3, 1e-15);
    // In front of the wall: crossed, the left eye sees it further right.
    const Vec3 in_front{0, 0, -0.5};
    EXPECT_GT(on_wall(left, in_front), on_wall(right, in_front));
    EXPECT_NEAR(on_wall(left, in_front) - on_wall(right, in_front), base, 1e-15);
    // On the wall: no disparity.
    const Vec3 on{0.3, 0.2, -1};
    EXPECT_NEAR(on_wall(left, on), on_wall(right, on), 1e-15);
}

TEST(NumericalHardCases, TilesFarOffAxisKeepTheirRelativeError) {
    // The eye 50 m to the side of a 1.6 m wall: every frustum edge is ~50 n
    // off the axis while a one-pixel tile spans 2e-4 n of it.
    const Wall wall;
    const Vec3 eye{50, 0.3, 0};
    const PlanFrustum whole = eye_frustum(wall, eye, 0.1, 1000).frustum;
    const PixelViewport window{0, 0, 7680, 4320};
    for (int k = 0; k < window.w; k += 7) {
        const PixelViewport tile{k, 1234, 1, 1};
        const Viewport fraction = relative_viewport(window, tile);
        const PlanFrustum exact = sub_frustum(whole, window, tile);
        const PlanFrustum seen = eye_frustum(sub_wall(wall, fraction), eye, 0.1, 1000).frustum;
        ASSERT_LE(relative_error(seen, exact, whole), 1e-12) << "tile " << k;
        ASSERT_LT(exact.left, exact.right);
        ASSERT_LT(exact.bottom, exact.top);
    }
}

}  // namespace
}  // namespace tessera::core
