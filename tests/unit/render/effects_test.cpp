// The effects a scene lists, drawn by VTK's passes: each runs only when
// listed, and each changes the picture the way it should.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "tessera/composite/ambient_occlusion.hpp"
#include "tessera/composite/flatten.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/window.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using test::render;
using test::scene_from;

const PixelViewport full{0, 0, 96, 72};

// A sphere cut by a wave through its middle, lit from the upper right: the
// sphere casts its shadow onto the wave's lower left, and the wave meets
// the sphere in creases that ambient occlusion darkens.
std::string scene(const std::string& effects) {
    return R"({"background": [0.2, 0.2, 0.3], "effects": [)" + effects + R"(],
        "lights": [{"kind": "scene", "position": [1, 1, 1]}],
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [0.9, 0.6, 0.3]},
                   {"shape": "wave", "triangles": 8000, "color": [0.7, 0.8, 0.9]}]})";
}

// `text` with its "%s" replaced by `effects`.
std::string filled(std::string text, const std::string& effects) {
    text.replace(text.find("%s"), 2, effects);
    return text;
}

struct Drawn {
    composite::Image image;
    TaskStatistics stats;
    bool fxaa = false;  // the frame was finished with FXAA
};

// Draws and reads the frame, then finishes it as a pipeline finishes a
// destination's: darkened by its occlusion, laid over the background,
// filtered.
Drawn draw(const std::string& json, PixelViewport size = full) {
    const auto scene = scene_from(json);
    const Scene& s = scene->scene();
    Window window(Backend::egl, size, scene, "effects");
    Drawn d;
    const bool occlusion = s.effects.has(Effect::ambient_occlusion);
    d.image = render(window, size, size,
                     occlusion ? core::BufferMask(core::Buffer::color) | core::Buffer::depth
                               : core::BufferMask(core::Buffer::color),
                     &d.stats);
    if (occlusion) {
        const auto& a = s.effect.ambient_occlusion;
        composite::ambient_occlusion(d.image, test::task(core::TaskKind::draw, size, size).frustum,
                                     {a.radius, a.kernel_size, a.bias, a.blur});
    }
    if (!s.opaque()) composite::flatten(d.image, s.background);
    d.fxaa = window.finish(d.image);
    return d;
}

// Per channel of every pixel: how many got darker, brighter, and by how much at most.
struct Change {
    int darker = 0, brighter = 0, most = 0;
};

Change change(const composite::Image& from, const composite::Image& to) {
    Change c;
    for (std::size_t i = 0; i < from.color.size(); ++i) {
        if (i % 4 == 3) continue;
        const int d = int(to.color[i]) - int(from.color[i]);
        c.darker += d < 0;
        c.brighter += d > 0;
        c.most = std::max(c.most, std::abs(d));
    }
    return c;
}

TEST(Effects, ASceneThatListsNoneRunsNoPassOfAny) {
    const auto d = draw(scene(R"("lighting")"));
    EXPECT_EQ(d.stats.samples, 0);
    EXPECT_FALSE(d.stats.shadows);
    EXPECT_FALSE(d.fxaa);
    EXPECT_FALSE(d.stats.depth_peeling);
    EXPECT_TRUE(d.stats.lighting);
}

TEST(Effects, ShadowsDarkenWhereTheSphereHidesTheLightAndNowhereBrighten) {
    const auto plain = draw(scene(R"("lighting")"));
    const auto shadowed = draw(scene(R"("lighting", "shadows")"));
    EXPECT_TRUE(shadowed.stats.shadows);
    EXPECT_EQ(shadowed.stats.pieces_drawn, plain.stats.pieces_drawn);
    // A shadow map only takes light away, and the light comes from the
    // upper right: the shadow falls on the wave's lower left, away from it.
    int darker = 0, brighter = 0, toward_light = 0;
    for (int y = 0; y < full.h; ++y) {
        for (int x = 0; x < full.w; ++x) {
            const std::size_t at = (std::size_t(y) * full.w + x) * 4;
            const int d = int(shadowed.image.color[at + 1]) - int(plain.image.color[at + 1]);
            brighter += d > 0;
            if (d >= 0) continue;
            ++darker;
            toward_light += (x - full.w / 2) + (y - full.h / 2) > 0;
        }
    }
    EXPECT_EQ(brighter, 0);
    // The wave's corner beside the sphere, about 90 pixels at 96x72.
    EXPECT_GT(darker, 50);
    EXPECT_EQ(toward_light, 0);
}

// Shadow acne: a surface shadowing itself where its depth in the shadow
// map rounds against it, worst where light grazes it. A lone sphere casts
// no shadow onto itself where it faces the light, so any pixel the shadow
// map darkens there is acne. VTK's maps are exponential (the comparison is
// exp(c (map depth - depth)), softened, with no bias to set): that must keep
// it to the grazing band at the terminator, whatever the map's size. The
// map stretched by a window's aspect failed this on half the lit side.
TEST(Effects, ShadowAcneStaysInTheGrazingBandOfALoneSphere) {
    const std::string sphere = R"({"background": [0, 0, 0], "effects": ["lighting"%s],
        "lights": [{"kind": "scene", "position": [2, 1, 1]}],
        "meshes": [{"shape": "sphere", "triangles": 20000, "color": [1, 1, 1]}]})";
    // Large enough for a few thousand lit pixels.
    const PixelViewport view{0, 0, 256, 192};
    auto with = [&](const std::string& effects) { return draw(filled(sphere, effects), view); };
    const auto plain = with("");
    for (const int map_size : {256, 1024, 4096}) {
        const auto shadowed =
            with(R"(, {"name": "shadows", "map_size": )" + std::to_string(map_size) + "}");
        ASSERT_TRUE(shadowed.stats.shadows);
        // The sphere of radius 0.5 seen from 2.2 away through the planner's
        // wall (half height 0.05 at distance 0.1): its outline in pixels, and
        // its normal at a pixel, up to the few percent perspective bends it.
        const double radius = 0.5 / std::sqrt(2.2 * 2.2 - 0.25) / 0.5 * (view.h / 2.0);
        const double lx = 2, ly = 1, lz = 1;  // toward the light, a directional one
        const double ll = std::sqrt(lx * lx + ly * ly + lz * lz);
        int lit = 0, acne = 0;
        for (int y = 0; y < view.h; ++y) {
            for (int x = 0; x < view.w; ++x) {
                const double nx = (x + .5 - view.w / 2.0) / radius;
                const double ny = (y + .5 - view.h / 2.0) / radius;
                if (nx * nx + ny * ny >= 0.9) continue;  // the outline's pixels blend
                const double nz = std::sqrt(1 - nx * nx - ny * ny);
                const double facing = (nx * lx + ny * ly + nz * lz) / ll;
                // Beyond the grazing band: the light meets the surface at
                // less than about 78 degrees from its normal.
                if (facing < 0.2) continue;
                ++lit;
                const std::size_t at = (std::size_t(y) * view.w + x) * 4;
                acne += int(plain.image.color[at]) - int(shadowed.image.color[at]) > 2;
            }
        }
        ASSERT_GT(lit, 1000);
        EXPECT_EQ(acne, 0) << "map " << map_size << ": " << acne << " of " << lit
                           << " lit pixels darkened";
    }
}

TEST(Effects, AShadowMapOfTheSizeTheSceneGives) {
    const auto coarse = draw(scene(R"("lighting", {"name": "shadows", "map_size": 64})"));
    const auto fine = draw(scene(R"("lighting", {"name": "shadows", "map_size": 2048})"));
    EXPECT_TRUE(coarse.stats.shadows);
    // Shadow edges fall on other pixels at 64 texels than at 2048.
    EXPECT_FALSE(coarse.image.color == fine.image.color);
}

TEST(Effects, AmbientOcclusionOnlyDarkens) {
    const auto plain = draw(scene(R"("lighting")"));
    const auto occluded =
        draw(scene(R"("lighting", {"name": "ambient_occlusion", "radius": 0.1})"));
    EXPECT_FALSE(occluded.stats.shadows);
    const Change c = change(plain.image, occluded.image);
    EXPECT_GT(c.darker, 100);
    // Each pixel's color is scaled by what of it stays lit, at most 1.
    EXPECT_EQ(c.brighter, 0);
}

TEST(Effects, FxaaChangesEdgePixelsOnly) {
    const char* flat = R"({"background": [0, 0, 0],%s
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [1, 1, 1]}]})";
    auto with = [&](const std::string& effects) { return draw(filled(flat, effects)); };
    const auto plain = with("");
    const auto smooth = with(R"( "effects": ["fxaa"],)");
    EXPECT_TRUE(smooth.fxaa);
    int changed = 0;
    for (int y = 1; y < full.h - 1; ++y) {
        for (int x = 1; x < full.w - 1; ++x) {
            const int at = (y * full.w + x) * 4;
            if (plain.image.color[at] == smooth.image.color[at]) continue;
            ++changed;
            // An unlit white sphere on black: only pixels with a neighbour
            // of the other color are edges, and only those may change.
            bool edge = false;
            for (const int n : {at - 4, at + 4, at - full.w * 4, at + full.w * 4}) {
                edge = edge || plain.image.color[n] != plain.image.color[at];
            }
            EXPECT_TRUE(edge) << "pixel " << x << " " << y << " is not on an edge";
        }
    }
    EXPECT_GT(changed, 20);
}

TEST(Effects, MultisamplesAsTheGlDrawsThem) {
    // The samples of the framebuffer the GL made: at least those asked
    // (llvmpipe draws 4 for 2), at most its most (llvmpipe: 4).
    const int two =
        draw(scene(R"("lighting", {"name": "anti_aliasing", "samples": 2})")).stats.samples;
    EXPECT_GE(two, 2);
    EXPECT_EQ(draw(scene(R"("lighting", "anti_aliasing")")).stats.samples, 4);
    const int eight =
        draw(scene(R"("lighting", {"name": "anti_aliasing", "samples": 8})")).stats.samples;
    EXPECT_GE(eight, 4);
    EXPECT_LE(eight, 8);
}

// FXAA filters the finished frame, translucent meshes peeled and laid over
// the background: the picture is the one peeled without FXAA but at its
// edges.
TEST(Effects, TranslucentMeshesArePeeledBeforeFxaaFilters) {
    const std::string translucent = R"({"background": [0, 0, 0], "effects": ["transparency"%s],
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [1, 0.5, 0.2], "opacity": 0.5},
                   {"shape": "wave", "triangles": 4000, "color": [0.2, 0.5, 1], "opacity": 0.5}]})";
    auto with = [&](const std::string& more) { return draw(filled(translucent, more)); };
    const auto peeled = with("");
    const auto smooth = with(R"(, "fxaa")");
    EXPECT_TRUE(peeled.stats.depth_peeling);
    EXPECT_TRUE(smooth.stats.depth_peeling);
    EXPECT_TRUE(smooth.fxaa);
    const Change c = change(peeled.image, smooth.image);
    // FXAA blends across edges, which are a small part of the frame.
    EXPECT_LT(c.darker + c.brighter, int(peeled.image.color.size() / 4 / 10));
}

}  // namespace
}  // namespace tessera::render
