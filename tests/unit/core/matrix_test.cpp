#include "tessera/core/matrix.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

// Each value below comes from at most a handful of roundings of numbers of
// order 1..10, so a few ulps (1e-14 absolute) separate it from the exact one.
constexpr double tolerance = 1e-14;

void expect_near(const Vec3& actual, const Vec3& expected, double tol = tolerance) {
    EXPECT_NEAR(actual.x, expected.x, tol);
    EXPECT_NEAR(actual.y, expected.y, tol);
    EXPECT_NEAR(actual.z, expected.z, tol);
}

// Clip coordinates divided by w: what the rasterizer sees.
Vec3 project(const Matrix4& m, const Vec3& p) {
    const double w = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
    const Vec3 clip = transform_point(m, p);
    return {clip.x / w, clip.y / w, clip.z / w};
}

TEST(Matrix, IdentityIsNeutralForMultiply) {
    const Matrix4 m = multiply(translation({1, 2, 3}), rotation({1, 1, 0}, 30));
    EXPECT_EQ(multiply(identity_matrix(), m), m);
    EXPECT_EQ(multiply(m, identity_matrix()), m);
}

TEST(Matrix, MultiplyAppliesTheRightOperandFirst) {
    const Matrix4 turn_then_move = multiply(translation({10, 0, 0}), rotation({0, 0, 1}, 90));
    expect_near(transform_point(turn_then_move, {1, 0, 0}), {10, 1, 0});
}

TEST(Matrix, LayoutIsColumnMajor) {
    const Matrix4 m = translation({4, 5, 6});
    EXPECT_EQ(m[12], 4);
    EXPECT_EQ(m[13], 5);
    EXPECT_EQ(m[14], 6);
    expect_near(transform_point(m, {1, 1, 1}), {5, 6, 7}, 0);
}

TEST(Matrix, RotationIsRightHanded) {
    expect_near(transform_point(rotation({0, 0, 1}, 90), {1, 0, 0}), {0, 1, 0});
    expect_near(transform_point(rotation({1, 0, 0}, 90), {0, 1, 0}), {0, 0, 1});
    expect_near(transform_point(rotation({0, 1, 0}, 90), {0, 0, 1}), {1, 0, 0});
}

TEST(Matrix, RotationAxisLengthDoesNotScale) {
    expect_near(transform_point(rotation({0, 0, 7}, 180), {2, 0, 0}), {-2, 0, 0});
}

TEST(Matrix, RotationRejectsZeroAxis) {
    try {
        rotation({0, 0, 0}, 10);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("rotation: axis [0 0 0]"));
        EXPECT_THAT(e.what(), HasSubstr("expected a finite non-zero axis"));
    }
}

TEST(Matrix, LookAtPutsFocalPointOnNegativeZ) {
    const Matrix4 view = look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
    expect_near(transform_point(view, {0, 0, 0}), {0, 0, -5});
    expect_near(transform_point(view, {0, 0, 5}), {0, 0, 0});
    expect_near(transform_point(view, {0, 1, 5}), {0, 1, 0});
}

TEST(Matrix, LookAtMakesViewUpOrthogonal) {
    // Up tilted towards the view direction still maps to the camera's +y.
    const Matrix4 view = look_at({3, 0, 0}, {0, 0, 0}, {-1, 1, 0});
    expect_near(transform_point(view, {0, 0, 0}), {0, 0, -3});
    expect_near(transform_point(view, {3, 2, 0}), {0, 2, 0});
    expect_near(transform_point(view, {3, 0, -1}), {1, 0, 0});
}

TEST(Matrix, LookAtRejectsCoincidentPoints) {
    EXPECT_THROW(look_at({1, 2, 3}, {1, 2, 3}, {0, 1, 0}), std::invalid_argument);
}

TEST(Matrix, LookAtRejectsUpParallelToViewDirection) {
    try {
        look_at({0, 0, 0}, {0, 5, 0}, {0, 2, 0});
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("view up [0 2 0] is parallel"));
    }
}

TEST(Matrix, ProjectionMatrixIsGlFrustum) {
    const Matrix4 m = projection_matrix({-1, 1, -1, 1, 1, 10});
    const Matrix4 expected{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -11.0 / 9, -1, 0, 0, -20.0 / 9, 0};
    for (int i = 0; i < 16; ++i) EXPECT_NEAR(m[i], expected[i], tolerance) << "element " << i;
}

TEST(Matrix, ProjectionMapsOffAxisFrustumCornersToTheClipCube) {
    const PlanFrustum f{-0.3, 0.9, 0.1, 0.4, 0.5, 20};
    const Matrix4 m = projection_matrix(f);
    expect_near(project(m, {f.left, f.bottom, -f.near}), {-1, -1, -1});
    expect_near(project(m, {f.right, f.top, -f.near}), {1, 1, -1});
    const double s = f.far / f.near;
    // Far-plane points are 40 times larger, so their rounding is too.
    expect_near(project(m, {f.left * s, f.top * s, -f.far}), {-1, 1, 1}, 40 * tolerance);
}

TEST(Matrix, ProjectionRejectsNearBeyondFar) {
    try {
        projection_matrix({-1, 1, -1, 1, 5, 2});
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("frustum [-1 1 -1 1 5 2]"));
        EXPECT_THAT(e.what(), HasSubstr("0 < near < far"));
    }
}

TEST(Matrix, ProjectionRejectsEmptyOrNonFiniteFrustum) {
    EXPECT_THROW(projection_matrix({1, 1, -1, 1, 1, 2}), std::invalid_argument);
    EXPECT_THROW(projection_matrix({-1, 1, 2, 2, 1, 2}), std::invalid_argument);
    EXPECT_THROW(projection_matrix({-1, 1, -1, 1, 0, 2}), std::invalid_argument);
    EXPECT_THROW(projection_matrix({-1, 1, -1, 1, 1, std::numeric_limits<double>::infinity()}),
                 std::invalid_argument);
}

}  // namespace
}  // namespace tessera::core
