// The effects a scene lists, drawn by VTK's passes: each runs only when
// listed, and each changes the picture the way it should.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>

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

struct Drawn {
    composite::Image image;
    TaskStatistics stats;
};

Drawn draw(const std::string& json) {
    Window window(Backend::egl, full, scene_from(json), "effects");
    Drawn d;
    d.image = render(window, full, full, core::Buffer::color, &d.stats);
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
    EXPECT_FALSE(d.stats.ambient_occlusion);
    EXPECT_FALSE(d.stats.fxaa);
    EXPECT_FALSE(d.stats.depth_peeling);
    EXPECT_TRUE(d.stats.lighting);
}

TEST(Effects, ShadowsDarkenWhereTheSphereHidesTheLightAndNowhereBrighten) {
    const auto plain = draw(scene(R"("lighting")"));
    const auto shadowed = draw(scene(R"("lighting", "shadows")"));
    EXPECT_TRUE(shadowed.stats.shadows);
    EXPECT_FALSE(shadowed.stats.ambient_occlusion);
    EXPECT_EQ(shadowed.stats.pieces_drawn, plain.stats.pieces_drawn);
    const Change c = change(plain.image, shadowed.image);
    // A shadow map only takes light away; a few hundred channel values of
    // the wave lie in the sphere's shadow at this size.
    EXPECT_EQ(c.brighter, 0);
    EXPECT_GT(c.darker, 300);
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
    EXPECT_TRUE(occluded.stats.ambient_occlusion);
    EXPECT_FALSE(occluded.stats.shadows);
    // The pass chain still culls and counts the props it drew.
    EXPECT_EQ(occluded.stats.pieces_drawn, plain.stats.pieces_drawn);
    const Change c = change(plain.image, occluded.image);
    EXPECT_GT(c.darker, 100);
    // The occlusion scales the ambient term down; rounding of the pass's
    // own framebuffer may lift a channel by one level, never more.
    EXPECT_LE(c.brighter, c.darker / 20);
}

TEST(Effects, FxaaChangesEdgePixelsOnly) {
    const char* flat = R"({"background": [0, 0, 0],%s
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [1, 1, 1]}]})";
    auto with = [&](const std::string& effects) {
        std::string json(flat);
        json.replace(json.find("%s"), 2, effects);
        return draw(json);
    };
    const auto plain = with("");
    const auto smooth = with(R"( "effects": ["fxaa"],)");
    EXPECT_TRUE(smooth.stats.fxaa);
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

TEST(Effects, MultisamplesAsManyAsTheSceneAsks) {
    EXPECT_EQ(draw(scene(R"("lighting", {"name": "anti_aliasing", "samples": 2})")).stats.samples,
              2);
    EXPECT_EQ(draw(scene(R"("lighting", "anti_aliasing")")).stats.samples, 4);
    // Beyond what the GL allows (llvmpipe: 4), VTK draws with its most,
    // and says so; the statistics tell what was drawn.
    const int most =
        draw(scene(R"("lighting", {"name": "anti_aliasing", "samples": 8})")).stats.samples;
    EXPECT_GE(most, 4);
    EXPECT_LE(most, 8);
}

// Behind FXAA, the renderer's own depth peeling is replaced by a pass of
// the chain: translucent meshes are still peeled, and the picture is the
// one peeled without FXAA but at its edges.
TEST(Effects, TranslucentMeshesArePeeledBehindFxaaToo) {
    const std::string translucent = R"({"background": [0, 0, 0], "effects": ["transparency"%s],
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [1, 0.5, 0.2], "opacity": 0.5},
                   {"shape": "wave", "triangles": 4000, "color": [0.2, 0.5, 1], "opacity": 0.5}]})";
    auto with = [&](const std::string& more) {
        std::string json(translucent);
        json.replace(json.find("%s"), 2, more);
        return draw(json);
    };
    const auto peeled = with("");
    const auto smooth = with(R"(, "fxaa")");
    EXPECT_TRUE(peeled.stats.depth_peeling);
    EXPECT_TRUE(smooth.stats.depth_peeling);
    EXPECT_TRUE(smooth.stats.fxaa);
    const Change c = change(peeled.image, smooth.image);
    // FXAA blends across edges, which are a small part of the frame.
    EXPECT_LT(c.darker + c.brighter, int(peeled.image.color.size() / 4 / 10));
}

}  // namespace
}  // namespace tessera::render
