#include "tessera/core/frustum.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

// Values of order 1 after a handful of roundings: a few ulps.
constexpr double tolerance = 1e-14;

void expect_near(const Vec3& actual, const Vec3& expected, double tol = tolerance) {
    EXPECT_NEAR(actual.x, expected.x, tol);
    EXPECT_NEAR(actual.y, expected.y, tol);
    EXPECT_NEAR(actual.z, expected.z, tol);
}

Vec3 lerp(const Vec3& a, const Vec3& b, double t) {
    return {a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t};
}

Vec3 project(const Matrix4& m, const Vec3& p) {
    const double w = m[3] * p.x + m[7] * p.y + m[11] * p.z + m[15];
    const Vec3 clip = transform_point(m, p);
    return {clip.x / w, clip.y / w, clip.z / w};
}

// The largest difference of the four edges, relative to the parent's extent:
// the sub-rectangle's edges are fractions of the parent's, so that is the
// scale their rounding is measured against.
double relative_error(const PlanFrustum& a, const PlanFrustum& b, const PlanFrustum& parent) {
    const double scale = std::max({std::abs(parent.left), std::abs(parent.right),
                                   std::abs(parent.bottom), std::abs(parent.top)});
    return std::max({std::abs(a.left - b.left), std::abs(a.right - b.right),
                     std::abs(a.bottom - b.bottom), std::abs(a.top - b.top)}) /
           scale;
}

TEST(WallOf, UnturnedProjectorLooksDownNegativeZ) {
    Projection projection;
    projection.distance = 2;
    projection.fov = {90, 90};
    const Wall wall = wall_of(projection);
    expect_near(wall.bottom_left, {-2, -2, -2});
    expect_near(wall.bottom_right, {2, -2, -2});
    expect_near(wall.top_left, {-2, 2, -2});
    EXPECT_EQ(wall.type, Wall::Type::fixed);
}

TEST(WallOf, FieldOfViewSizesTheWall) {
    Projection projection;
    projection.distance = 3;
    projection.fov = {54, 40};
    const Wall wall = wall_of(projection);
    EXPECT_NEAR(wall.bottom_right.x - wall.bottom_left.x, 6 * std::tan(27 * std::numbers::pi / 180),
                tolerance);
    EXPECT_NEAR(wall.top_left.y - wall.bottom_left.y, 6 * std::tan(20 * std::numbers::pi / 180),
                tolerance);
}

TEST(WallOf, HeadingTurnsAboutYTowardsNegativeX) {
    Projection projection;
    projection.origin = {1, 2, 3};
    projection.distance = 2;
    projection.fov = {90, 90};
    projection.hpr = {90, 0, 0};
    const Wall wall = wall_of(projection);
    // Centre 2 m along -x; the wall's right edge turned from +x to -z.
    const Vec3 centre = lerp(wall.bottom_right, wall.top_left, 0.5);
    expect_near(centre, {-1, 2, 3});
    expect_near(wall.bottom_left, {-1, 0, 5});
    expect_near(wall.bottom_right, {-1, 0, 1});
}

TEST(WallOf, PitchTurnsAboutXUpwards) {
    Projection projection;
    projection.distance = 1;
    projection.fov = {90, 90};
    projection.hpr = {0, 90, 0};
    const Wall wall = wall_of(projection);
    expect_near(lerp(wall.bottom_right, wall.top_left, 0.5), {0, 1, 0});
    expect_near(wall.top_left, {-1, 1, 1});
}

TEST(WallOf, RollTurnsTheWallInItsPlane) {
    Projection projection;
    projection.distance = 1;
    projection.fov = {90, 60};
    projection.hpr = {0, 0, 90};
    const Wall wall = wall_of(projection);
    expect_near(lerp(wall.bottom_right, wall.top_left, 0.5), {0, 0, -1});
    // The bottom edge now runs up +y.
    const Vec3 bottom{wall.bottom_right.x - wall.bottom_left.x,
                      wall.bottom_right.y - wall.bottom_left.y,
                      wall.bottom_right.z - wall.bottom_left.z};
    expect_near(bottom, {0, 2, 0});
}

TEST(WallOf, RollAppliesBeforePitchAndHeading) {
    Projection projection;
    projection.distance = 1;
    projection.fov = {90, 90};
    projection.hpr = {90, 90, 90};
    const Wall wall = wall_of(projection);
    // roll: bottom edge along +y; pitch 90: +y to +z; heading 90: +z to +x.
    // The view direction: -z, pitched to +y, heading leaves +y in place.
    expect_near(lerp(wall.bottom_right, wall.top_left, 0.5), {0, 1, 0});
    const Vec3 bottom{wall.bottom_right.x - wall.bottom_left.x,
                      wall.bottom_right.y - wall.bottom_left.y,
                      wall.bottom_right.z - wall.bottom_left.z};
    expect_near(bottom, {2, 0, 0});
}

TEST(WallOf, RejectsDegenerateProjections) {
    Projection projection;
    projection.distance = 0;
    try {
        wall_of(projection);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("distance 0"));
        EXPECT_THAT(e.what(), HasSubstr("expected distance > 0"));
    }
    projection.distance = 1;
    projection.fov = {180, 40};
    EXPECT_THROW(wall_of(projection), std::invalid_argument);
    projection.fov = {40, 0};
    EXPECT_THROW(wall_of(projection), std::invalid_argument);
}

TEST(SubWall, FullViewportIsTheWall) {
    const Wall wall;
    EXPECT_EQ(sub_wall(wall, Viewport{}), wall);
}

TEST(SubWall, QuarterOfTheDefaultWall) {
    const Wall part = sub_wall(Wall{}, {0.5, 0.5, 0.5, 0.5});
    expect_near(part.bottom_left, {0, 0, -1});
    expect_near(part.bottom_right, {0.8, 0, -1});
    expect_near(part.top_left, {0, 0.5, -1});
}

TEST(SubWall, KeepsTheWallType) {
    Wall wall;
    wall.type = Wall::Type::hmd;
    EXPECT_EQ(sub_wall(wall, {0, 0, 0.5, 0.5}).type, Wall::Type::hmd);
}

TEST(EyeFrustum, DefaultWallFromTheOrigin) {
    const EyeFrustum e = eye_frustum(Wall{}, {0, 0, 0}, 0.5, 10);
    EXPECT_DOUBLE_EQ(e.frustum.left, -0.4);
    EXPECT_DOUBLE_EQ(e.frustum.right, 0.4);
    EXPECT_DOUBLE_EQ(e.frustum.bottom, -0.25);
    EXPECT_DOUBLE_EQ(e.frustum.top, 0.25);
    EXPECT_EQ(e.frustum.near, 0.5);
    EXPECT_EQ(e.frustum.far, 10);
    EXPECT_EQ(e.view_matrix, identity_matrix());
}

TEST(EyeFrustum, OffCentreEyeGivesAnAsymmetricFrustum) {
    const EyeFrustum e = eye_frustum(Wall{}, {0.4, 0.25, 0}, 1, 10);
    EXPECT_NEAR(e.frustum.left, -1.2, tolerance);
    EXPECT_NEAR(e.frustum.right, 0.4, tolerance);
    EXPECT_NEAR(e.frustum.bottom, -0.75, tolerance);
    EXPECT_NEAR(e.frustum.top, 0.25, tolerance);
    expect_near(transform_point(e.view_matrix, {0.4, 0.25, 0}), {0, 0, 0});
}

TEST(EyeFrustum, WallCornersProjectOntoTheFrustumEdges) {
    // A CAVE's left wall: x = -1, facing +x.
    const Wall wall{{-1, -1, 1}, {-1, -1, -1}, {-1, 1, 1}, Wall::Type::fixed};
    const Vec3 eye{0.2, 0.1, -0.3};
    const EyeFrustum e = eye_frustum(wall, eye, 0.1, 100);
    const Matrix4 m = multiply(projection_matrix(e.frustum), e.view_matrix);
    const Vec3 bl = project(m, wall.bottom_left);
    const Vec3 tr = project(m, {-1, 1, -1});
    EXPECT_NEAR(bl.x, -1, 1e-13);
    EXPECT_NEAR(bl.y, -1, 1e-13);
    EXPECT_NEAR(tr.x, 1, 1e-13);
    EXPECT_NEAR(tr.y, 1, 1e-13);
    // 1.2 m in front of the wall.
    expect_near(transform_point(e.view_matrix, wall.bottom_left), {-1.3, -1.1, -1.2});
}

TEST(EyeFrustum, RejectsAnEyeBehindOrOnTheWall) {
    try {
        eye_frustum(Wall{}, {0, 0, -2}, 0.1, 10);
        FAIL() << "expected std::domain_error";
    } catch (const std::domain_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("eye [0 0 -2] is -1 m from the plane"));
        EXPECT_THAT(e.what(), HasSubstr("expected it in front of the wall"));
    }
    EXPECT_THROW(eye_frustum(Wall{}, {0.3, 0.2, -1}, 0.1, 10), std::domain_error);
}

TEST(EyeFrustum, RejectsDegenerateWalls) {
    const Wall line{{0, 0, -1}, {1, 0, -1}, {0, 0, -1}, Wall::Type::fixed};
    try {
        eye_frustum(line, {0, 0, 0}, 0.1, 10);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("top_left [0 0 -1]"));
        EXPECT_THAT(e.what(), HasSubstr("non-empty rectangle"));
    }
}

TEST(EyeFrustum, RejectsAParallelogram) {
    const Wall sheared{{0, 0, -1}, {1, 0, -1}, {0.2, 1, -1}, Wall::Type::fixed};
    try {
        eye_frustum(sheared, {0, 0, 0}, 0.1, 10);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("is not a rectangle"));
    }
}

TEST(EyeFrustum, AcceptsCornersPrintedWithFewDigits) {
    // A segment of a curved screen, corners printed with six digits; the top
    // left corner one digit off, as rounding leaves it: 4e-6 off square.
    const Wall square{{-2.31906, 0.0, -1.06042}, {-2.14914, 0.0, -1.37247},
                      {-2.31906, 2.3, -1.06042}, Wall::Type::fixed};
    Wall printed = square;
    printed.top_left.x = -2.31907;
    const Vec3 eye{0, 1.2, 0};
    const PlanFrustum reference = eye_frustum(square, eye, 0.1, 10).frustum;
    const PlanFrustum f = eye_frustum(printed, eye, 0.1, 10).frustum;
    // The skew moves the frustum by about the skew itself, times the
    // eye's offset over its distance (~2): 1e-5 covers it.
    EXPECT_LE(relative_error(f, reference, reference), 1e-5);
}

TEST(EyeFrustum, RejectsBadNearAndFar) {
    EXPECT_THROW(eye_frustum(Wall{}, {0, 0, 0}, 0, 10), std::invalid_argument);
    EXPECT_THROW(eye_frustum(Wall{}, {0, 0, 0}, 1, 1), std::invalid_argument);
    EXPECT_THROW(eye_frustum(Wall{}, {0, 0, 0}, 1, std::nan("")), std::invalid_argument);
}

TEST(SubFrustum, FullViewportIsTheParentExactly) {
    const PlanFrustum parent{-0.37, 1.91, 0.13, 0.77, 0.1, 50};
    EXPECT_EQ(sub_frustum(parent, Viewport{}), parent);
    EXPECT_EQ(sub_frustum(parent, PixelViewport{0, 0, 1277, 719}, PixelViewport{0, 0, 1277, 719}),
              parent);
}

TEST(SubFrustum, QuarterTile) {
    const PlanFrustum tile = sub_frustum({-1, 1, -2, 2, 1, 10}, {0.5, 0.25, 0.5, 0.25});
    EXPECT_EQ(tile, (PlanFrustum{0, 1, -1, 0, 1, 10}));
}

TEST(SubFrustum, PixelTilesShareTheirEdgesExactly) {
    const PlanFrustum parent{-0.37, 1.91, 0.13, 0.77, 0.1, 50};
    const PixelViewport window{0, 0, 1277, 719};
    for (int x = 0; x + 183 <= 1277; x += 183) {
        const PlanFrustum a = sub_frustum(parent, window, {x, 0, 183, 719});
        const PlanFrustum b = sub_frustum(parent, window, {x + 183, 0, 183, 719});
        ASSERT_EQ(a.right, b.left) << "tile at " << x;
        ASSERT_EQ(a.bottom, parent.bottom);
        ASSERT_EQ(a.top, parent.top);
    }
}

TEST(SubFrustum, RejectsAnEmptyParentOrNonFiniteFraction) {
    EXPECT_THROW(sub_frustum(PlanFrustum{}, PixelViewport{0, 0, 0, 5}, PixelViewport{0, 0, 1, 1}),
                 std::invalid_argument);
    EXPECT_THROW(sub_frustum(PlanFrustum{}, Viewport{0, std::nan(""), 1, 1}),
                 std::invalid_argument);
}

TEST(EyePosition, EyesSitOnTheHeadsXAxis) {
    expect_near(eye_position(Eye::cyclop, 0.05), {0, 0, 0});
    expect_near(eye_position(Eye::left, 0.05), {-0.025, 0, 0});
    expect_near(eye_position(Eye::right, 0.05), {0.025, 0, 0});
}

TEST(EyePosition, FollowsTheHeadMatrix) {
    // Head 1.7 m up, turned to look along -x: its x axis now points along -z.
    const Matrix4 head = multiply(translation({0, 1.7, 0}), rotation({0, 1, 0}, 90));
    expect_near(eye_position(Eye::cyclop, 0.06, head), {0, 1.7, 0});
    expect_near(eye_position(Eye::left, 0.06, head), {0, 1.7, 0.03});
    expect_near(eye_position(Eye::right, 0.06, head), {0, 1.7, -0.03});
}

TEST(EyePosition, RejectsNegativeEyeBaseAndUnknownEyes) {
    EXPECT_THROW(eye_position(Eye::left, -0.05), std::invalid_argument);
    try {
        eye_position(static_cast<Eye>(6), 0.05);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("eye value 6"));
    }
}

// ---- properties ----------------------------------------------------------

struct Scene {
    Wall wall;
    Vec3 eye;
};

// Three digits of a measured worst case, for the test report.
std::string text(double value) {
    std::ostringstream out;
    out << std::setprecision(3) << value;
    return out.str();
}

double length(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }

double largest_corner(const Wall& w) {
    return std::max({length(w.bottom_left), length(w.bottom_right), length(w.top_left)});
}
double shortest_edge(const Wall& w) {
    return std::min(length(minus(w.bottom_right, w.bottom_left)),
                    length(minus(w.top_left, w.bottom_left)));
}

// A random rectangular wall `size` meters across at most, rotated about a
// random axis and placed within `reach` meters of the origin, and an eye
// 0.05 .. 5 m in front of its plane, up to three wall sizes off to its side.
Scene random_scene(std::mt19937_64& rng, double reach, double min_size, double max_size) {
    std::uniform_real_distribution<double> unit(-1, 1);
    std::uniform_real_distribution<double> size(min_size, max_size);
    std::uniform_real_distribution<double> angle(-180, 180);
    std::uniform_real_distribution<double> depth(0.05, 5);
    const Matrix4 place =
        multiply(translation({reach * unit(rng), reach * unit(rng), reach * unit(rng)}),
                 rotation({unit(rng), unit(rng), unit(rng) + 1e-3}, angle(rng)));
    const double w = size(rng);
    const double h = size(rng);
    Scene scene;
    scene.wall.bottom_left = transform_point(place, {0, 0, 0});
    scene.wall.bottom_right = transform_point(place, {w, 0, 0});
    scene.wall.top_left = transform_point(place, {0, h, 0});
    scene.eye = transform_point(place, {w * (0.5 + 3 * unit(rng)), h * (0.5 + 3 * unit(rng)),
                                        depth(rng)});
    return scene;
}

// A random sub-rectangle at least `min_size` wide and tall.
Viewport random_fraction(std::mt19937_64& rng, double min_size) {
    std::uniform_real_distribution<double> unit(0, 1);
    std::uniform_real_distribution<double> extent(min_size, 1);
    const double w = extent(rng);
    const double h = extent(rng);
    return {unit(rng) * (1 - w), unit(rng) * (1 - h), w, h};
}

TEST(FrustumProperty, SubWallSeenFromTheEyeIsTheSubFrustum) {
    std::mt19937_64 rng(20240601);
    double worst = 0;
    for (int i = 0; i < 5000; ++i) {
        const Scene scene = random_scene(rng, 3, 0.5, 4);
        const Viewport fraction = random_fraction(rng, 0.01);
        const EyeFrustum whole = eye_frustum(scene.wall, scene.eye, 0.1, 100);
        const Wall part_wall = sub_wall(scene.wall, fraction);
        const EyeFrustum part = eye_frustum(part_wall, scene.eye, 0.1, 100);
        // The planner's contract: a sub-viewport's frustum is the matching
        // sub-rectangle of its parent's to 1e-12 relative. It holds for
        // display geometry (walls within 3 m, tiles from 1% of a wall up):
        // sub_wall stores corners in observer space, each rounded to an ulp
        // of its coordinates, so the sub-wall's axes wobble by
        // eps * |corner| / |tile edge|, which here stays below ~1e-13.
        const double error =
            relative_error(part.frustum, sub_frustum(whole.frustum, fraction), whole.frustum);
        ASSERT_LE(error, 1e-12) << "case " << i;
        worst = std::max(worst, error);
        // The same wobble times the eye's distance from the origin bounds
        // the view matrices' difference; 16 ulps of headroom.
        const double corner = largest_corner(part_wall);
        const double edge = shortest_edge(part_wall);
        const double bound = 16 * std::numeric_limits<double>::epsilon() * corner / edge *
                             std::max(1.0, length(scene.eye));
        for (int k = 0; k < 16; ++k) {
            ASSERT_NEAR(part.view_matrix[k], whole.view_matrix[k], bound) << "case " << i;
        }
    }
    RecordProperty("worst_relative_error", text(worst));
}

TEST(FrustumProperty, SubWallErrorGrowsOnlyWithCornerRoundingOverTileSize) {
    std::mt19937_64 rng(424242);
    double worst = 0;
    for (int i = 0; i < 5000; ++i) {
        const Scene scene = random_scene(rng, 10, 0.1, 4);
        const Viewport fraction = random_fraction(rng, 1e-4);
        const EyeFrustum whole = eye_frustum(scene.wall, scene.eye, 0.1, 100);
        const Wall part_wall = sub_wall(scene.wall, fraction);
        const EyeFrustum part = eye_frustum(part_wall, scene.eye, 0.1, 100);
        const double corner = largest_corner(part_wall);
        const double edge = shortest_edge(part_wall);
        const double offset = length(minus(scene.eye, scene.wall.bottom_left));
        const double distance = -transform_point(whole.view_matrix, scene.wall.bottom_left).z;
        // An ulp of |corner| moves the sub-wall's axes by corner / edge ulps;
        // seen over the eye's offset at its distance from the plane, that is
        // the conditioning of the sub-wall's frustum. Measured worst case
        // ~2 eps * conditioning over these seeds; 16 leaves headroom.
        const double conditioning = corner * offset / (edge * distance);
        const double error =
            relative_error(part.frustum, sub_frustum(whole.frustum, fraction), whole.frustum);
        ASSERT_LE(error, 16 * std::numeric_limits<double>::epsilon() * conditioning)
            << "case " << i;
        worst = std::max(worst, error / (std::numeric_limits<double>::epsilon() * conditioning));
    }
    RecordProperty("worst_error_over_eps_conditioning", text(worst));
}

TEST(FrustumProperty, ViewportTilesOfASplitMeetWithinRounding) {
    std::mt19937_64 rng(77);
    std::uniform_int_distribution<int> count(2, 9);
    for (int i = 0; i < 2000; ++i) {
        const Scene scene = random_scene(rng, 3, 0.5, 4);
        const PlanFrustum whole = eye_frustum(scene.wall, scene.eye, 0.1, 100).frustum;
        const int n = count(rng);
        PlanFrustum previous{};
        for (int k = 0; k < n; ++k) {
            const PlanFrustum tile = sub_frustum(whole, {double(k) / n, 0, 1.0 / n, 1});
            if (k == 0) {
                ASSERT_EQ(tile.left, whole.left);
            }
            if (k == n - 1) {
                ASSERT_EQ(tile.right, whole.right);
            }
            // k/n + 1/n and (k+1)/n differ by an ulp at most.
            if (k > 0) {
                ASSERT_LE(relative_error({previous.right, 0, 0, 0, 1, 2},
                                         {tile.left, 0, 0, 0, 1, 2}, whole),
                          1e-15);
            }
            ASSERT_EQ(tile.bottom, whole.bottom);
            ASSERT_EQ(tile.top, whole.top);
            previous = tile;
        }
    }
}

// A square of half-size 0.5 seen head-on from 2 away through a frustum of
// half-size 0.1 at near 0.1 spans a quarter of the view either side of
// the middle: columns 47.5 to 72.5 of the viewport from 10, rounded out.
TEST(Footprint, IsTheProjectedBoxRoundedOutGrownByTheMarginAndCutToTheViewport) {
    const PlanFrustum frustum{-.1, .1, -.1, .1, .1, 100};
    const Matrix4 view = look_at({0, 0, 2}, {0, 0, 0}, {0, 1, 0});
    const PixelViewport viewport{10, 20, 100, 100};
    EXPECT_EQ(footprint({-.5, -.5, 0}, {.5, .5, 0}, frustum, view, viewport, 0),
              (PixelViewport{47, 57, 26, 26}));
    EXPECT_EQ(footprint({-.5, -.5, 0}, {.5, .5, 0}, frustum, view, viewport, 2),
              (PixelViewport{45, 55, 30, 30}));
    // The near face, 1.5 away, reaches further out than the far one.
    EXPECT_EQ(footprint({-.5, -.5, -.5}, {.5, .5, .5}, frustum, view, viewport, 0),
              (PixelViewport{43, 53, 34, 34}));
    // Larger than the view: all of the viewport, no more.
    EXPECT_EQ(footprint({-50, -50, -1}, {50, 50, 1}, frustum, view, viewport, 4), viewport);
    // Beside the frustum: nothing.
    EXPECT_EQ(footprint({5, -.5, 0}, {6, .5, 0}, frustum, view, viewport, 2), PixelViewport{});
    EXPECT_EQ(footprint({-.5, -.5, 0}, {.5, .5, 0}, frustum, view, PixelViewport{}, 2),
              PixelViewport{});
}

TEST(Footprint, ABoxAroundOrBehindTheEyeCoversTheWholeViewport) {
    const PlanFrustum frustum{-.1, .1, -.1, .1, .1, 100};
    const Matrix4 view = look_at({0, 0, 2}, {0, 0, 0}, {0, 1, 0});
    const PixelViewport viewport{0, 0, 64, 48};
    // Its far corners project beside the view, its near ones behind the eye
    // fold over: only the whole viewport is sure to hold what it draws.
    EXPECT_EQ(footprint({-.1, -.1, 1}, {.1, .1, 3}, frustum, view, viewport, 0), viewport);
    EXPECT_EQ(footprint({-.1, -.1, 2.5}, {.1, .1, 3}, frustum, view, viewport, 0), viewport);
}

}  // namespace
}  // namespace tessera::core
