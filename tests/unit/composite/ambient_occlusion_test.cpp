// Ambient occlusion from a frame's depth: surfaces that open toward the
// eye keep their light, creases lose it, a surface far behind an edge is
// not darkened by it, and the frame's bytes are the same however it is
// split over threads.
#include "tessera/composite/ambient_occlusion.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

constexpr int W = 128, H = 96;
// 90 degrees across the frame's width at near 0.1.
constexpr core::PlanFrustum frustum{-0.1, 0.1, -0.075, 0.075, 0.1, 100};
constexpr std::uint8_t gray = 200;

// The distance along the ray through (u, v) on the plane z = -1 at which
// a surface lies, or none for the background.
using Surface = std::function<std::optional<double>(double u, double v)>;

// A gray frame of `surface`, its window depth as a perspective projection
// of `frustum` writes it.
Image frame_of(const Surface& surface) {
    Image image = make_image({0, 0, W, H}, ColorFormat::rgba8, true);
    const double n = frustum.near, f = frustum.far;
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            const double u = (frustum.left + (frustum.right - frustum.left) * (x + 0.5) / W) / n;
            const double v = (frustum.bottom + (frustum.top - frustum.bottom) * (y + 0.5) / H) / n;
            const std::size_t at = std::size_t(y) * W + x;
            for (int c = 0; c < 3; ++c) image.color[at * 4 + std::size_t(c)] = gray;
            image.color[at * 4 + 3] = 255;
            const auto t = surface(u, v);
            if (!t) {
                image.depth[at] = 1;
                continue;
            }
            const double z = -*t;  // the view-space z of a point t along (u, v, -1)
            const double ndc = (f + n) / (f - n) + 2 * f * n / ((f - n) * z);
            image.depth[at] = float((ndc + 1) / 2);
        }
    }
    return image;
}

std::uint8_t at(const Image& image, int x, int y) {
    return image.color[(std::size_t(y) * W + x) * 4];
}

// A plane through (0, 0, -distance) with normal (nx, 0, nz) toward the eye.
Surface plane(double distance, double nx, double nz) {
    return [=](double u, double) -> std::optional<double> { return distance * nz / (nz - nx * u); };
}

// A valley folded along x = 0, its fold `distance` away and its walls
// coming toward the eye by `slope` per unit of x: a crease that faces it.
Surface valley(double distance, double slope) {
    return [=](double u, double) -> std::optional<double> {
        return distance / (1 + slope * std::abs(u));
    };
}

// Every sample of a plane's hemisphere lies in front of the plane, edge
// pixels of the frame included (the plane's depth is extrapolated into
// their outer half, not held).
TEST(AmbientOcclusion, APlaneFacingTheEyeOrTurnedFromItKeepsItsLight) {
    for (const double nx : {0.0, 0.4, -0.5}) {
        Image image = frame_of(plane(2, nx, 1));
        const Image before = image;
        ambient_occlusion(image, frustum, {});
        EXPECT_EQ(image.color, before.color) << "normal x " << nx;
    }
}

TEST(AmbientOcclusion, ACreaseIsDarkenedMostAtItsFold) {
    Image image = frame_of(valley(2, 1.5));
    ambient_occlusion(image, frustum, {0.2, 64, 0.01, true});
    // Along the middle row: the fold at the centre columns, the walls
    // opening out toward the frame's sides.
    const int row = H / 2;
    const int fold = at(image, W / 2, row);
    const int wall = at(image, W / 8, row);
    EXPECT_LT(fold, gray - 30) << "the fold keeps most of its light";
    EXPECT_GT(wall, fold + 20) << "the wall far from the fold is as dark as the fold";
    for (int x = 0; x < W; ++x) EXPECT_LE(at(image, x, row), gray) << "column " << x;
}

TEST(AmbientOcclusion, TheBackgroundKeepsItsColor) {
    // The left half is the plane, the right half background.
    Image image = frame_of([](double u, double) -> std::optional<double> {
        if (u > 0) return std::nullopt;
        return 2.0;
    });
    ambient_occlusion(image, frustum, {0.1, 32, 0.01, true});
    for (int y = 0; y < H; ++y) {
        for (int x = W / 2; x < W; ++x) ASSERT_EQ(at(image, x, y), gray) << x << " " << y;
    }
}

// The hard case of a decomposition's seams: a square 1 away in front of a
// plane 3 away. The plane's pixels next to the square's edge sample
// points that the square hides, but the square is 2 in front of them,
// forty times the radius: the range check leaves them at most a level of
// darkening (smoothstep(1/40) of each sample: 0.19 %, half a level). The
// square is flat and keeps its light, up to its own edge.
TEST(AmbientOcclusion, ASurfaceFarBehindAnEdgeIsNotDarkenedByIt) {
    Image image = frame_of([](double u, double v) -> std::optional<double> {
        return std::abs(u) < 0.3 && std::abs(v) < 0.3 ? 1.0 : 3.0;
    });
    ambient_occlusion(image, frustum, {0.05, 64, 0.01, false});
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            ASSERT_GE(at(image, x, y), gray - 1) << x << " " << y;
        }
    }
}

TEST(AmbientOcclusion, TheSameBytesOnAnyNumberOfThreads) {
    const Image crease = frame_of(valley(2, 1.5));
    Image one = crease, three = crease;
    ambient_occlusion(one, frustum, {0.2, 32, 0.01, true}, 1);
    ambient_occlusion(three, frustum, {0.2, 32, 0.01, true}, 3);
    EXPECT_EQ(one.color, three.color);
    EXPECT_NE(one.color, crease.color);
}

TEST(AmbientOcclusion, TheBlurSmoothsThePerPixelNoise) {
    const Image crease = frame_of(valley(2, 1.5));
    auto roughness = [&](bool blur) {
        Image image = crease;
        ambient_occlusion(image, frustum, {0.2, 16, 0.01, blur});
        long sum = 0;
        for (int y = 0; y < H; ++y) {
            for (int x = 1; x < W; ++x) sum += std::abs(at(image, x, y) - at(image, x - 1, y));
        }
        return sum;
    };
    EXPECT_LT(roughness(true), roughness(false));
}

TEST(AmbientOcclusion, RefusesAFrameWithoutDepthAndParametersOutOfRange) {
    Image flat = make_image({0, 0, 4, 4}, ColorFormat::rgba8, false);
    EXPECT_THROW(ambient_occlusion(flat, frustum, {}), std::invalid_argument);
    Image image = frame_of(plane(2, 0, 1));
    for (const Occlusion bad : {Occlusion{0, 32, 0.01, false}, Occlusion{0.1, 0, 0.01, false},
                                Occlusion{0.1, 1001, 0.01, false}, Occlusion{0.1, 8, -1, false}}) {
        try {
            ambient_occlusion(image, frustum, bad);
            ADD_FAILURE() << "radius " << bad.radius << ", " << bad.kernel_size << " samples";
        } catch (const std::invalid_argument& e) {
            EXPECT_THAT(e.what(), HasSubstr("ambient occlusion: expected"));
        }
    }
    EXPECT_THROW(ambient_occlusion(image, {0.1, -0.1, -0.1, 0.1, 0.1, 100}, {}),
                 std::invalid_argument);
}

}  // namespace
}  // namespace tessera::composite
