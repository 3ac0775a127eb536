// Frames drawn while the camera moves: meshes at the scene data's level of
// detail, volumes sampled farther apart, the effects' own passes left out,
// fewer pixels; and the still after them drawn as if they never were.
#include "tessera/render/interactive_quality.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/render/window.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using test::blobs;
using test::render;

const char* lit_sphere = R"({"effects": ["lighting"],
    "meshes": [{"shape": "sphere", "triangles": 20000, "color": [0.9, 0.6, 0.3]}]})";

std::shared_ptr<const SceneData> load(const std::string& json, double lod) {
    return std::make_shared<const SceneData>(parse_scene(json, "test.json", "."), lod);
}

std::string config_text(const std::string& name) {
    std::ifstream in(std::string(TESSERA_SOURCE_DIR) + "/configs/" + name);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

core::FramePlan plan(const std::string& config, const Scene& scene, PixelViewport window,
                     bool interactive, double resolution_scale = 1) {
    core::PlanRequest request;
    request.camera = scene.cameras.front().camera;
    request.window = window;
    request.interactive = interactive;
    request.resolution_scale = resolution_scale;
    return core::plan_frame(core::parse_config(config_text(config), config), request);
}

// Pixels whose color differs in any channel.
std::size_t differing(const composite::Image& a, const composite::Image& b) {
    EXPECT_EQ(a.color.size(), b.color.size());
    std::size_t n = 0;
    for (std::size_t p = 0; p + 3 < std::min(a.color.size(), b.color.size()); p += 4) {
        n += a.color[p] != b.color[p] || a.color[p + 1] != b.color[p + 1] ||
             a.color[p + 2] != b.color[p + 2];
    }
    return n;
}

TEST(InteractiveQuality, CoarseMeshesHoldAboutTheFractionOfTrianglesAskedFor) {
    const auto full = load(lit_sphere, 1);
    EXPECT_EQ(full->coarse_triangles(), full->triangles()) << "full detail: no second mesh";
    const auto coarse = load(lit_sphere, 0.1);
    EXPECT_EQ(coarse->triangles(), full->triangles());
    // The clustering grid is corrected until it lands within a quarter of
    // the fraction, in at most three tries; a grid one cell finer or
    // coarser moves the count by some 10 % here, so 0.07 to 0.13 holds.
    const double fraction = double(coarse->coarse_triangles()) / double(coarse->triangles());
    EXPECT_GT(fraction, 0.07);
    EXPECT_LT(fraction, 0.13);
    EXPECT_THROW(load(lit_sphere, 0), std::invalid_argument);
    EXPECT_THROW(load(lit_sphere, 1.5), std::invalid_argument);
}

TEST(InteractiveQuality, AnInteractiveDrawDrawsTheCoarseMeshAndTheNextStillTheFullOne) {
    const PixelViewport size{0, 0, 64, 48};
    Window window(Backend::egl, size, load(lit_sphere, 0.1), "test");
    TaskStatistics drawn;
    const auto full = render(window, size, size, core::Buffer::color, &drawn);
    const std::size_t all = drawn.triangles;
    EXPECT_FALSE(drawn.interactive);

    window.set_quality(InteractiveQuality{});
    const auto moving = render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_TRUE(drawn.interactive);
    EXPECT_FALSE(drawn.unchanged) << "the same view at another detail is another picture";
    EXPECT_LT(drawn.triangles * 5, all);
    EXPECT_GT(differing(full, moving), 0u) << "the coarse sphere's facets show";

    window.set_quality(std::nullopt);
    const auto still = render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_FALSE(drawn.unchanged);
    EXPECT_EQ(drawn.triangles, all);
    EXPECT_EQ(differing(full, still), 0u) << "the still is the full-quality picture";
}

TEST(InteractiveQuality, AnInteractiveDrawLeavesTheEffectsPassesOutUnlessKept) {
    const char* shadowed = R"({"effects": ["lighting", "shadows"],
        "lights": [{"kind": "scene", "position": [1, 1, 1]}],
        "meshes": [{"shape": "sphere", "triangles": 2000}]})";
    const PixelViewport size{0, 0, 64, 48};
    Window window(Backend::egl, size, load(shadowed, 1), "test");
    TaskStatistics drawn;
    (void)render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_TRUE(drawn.shadows);
    window.set_quality(InteractiveQuality{});
    (void)render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_FALSE(drawn.shadows) << "no shadow map baked while moving";
    window.set_quality(InteractiveQuality{1, true});
    (void)render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_TRUE(drawn.shadows) << "kept when the quality says so";
    window.set_quality(std::nullopt);
    (void)render(window, size, size, core::Buffer::color, &drawn);
    EXPECT_TRUE(drawn.shadows);
}

TEST(InteractiveQuality, AnInteractiveFrameIsNotFilteredByFxaaUnlessKept) {
    const char* smoothed = R"({"effects": ["fxaa"],
        "meshes": [{"shape": "sphere", "triangles": 2000}]})";
    const PixelViewport size{0, 0, 64, 48};
    Window window(Backend::egl, size, load(smoothed, 1), "test");
    auto frame = render(window, size, size);
    EXPECT_TRUE(window.finish(frame));
    window.set_quality(InteractiveQuality{});
    frame = render(window, size, size);
    EXPECT_FALSE(window.finish(frame)) << "not filtered while moving";
    window.set_quality(InteractiveQuality{1, true});
    frame = render(window, size, size);
    EXPECT_TRUE(window.finish(frame)) << "kept when the quality says so";
}

TEST(InteractiveQuality, AnInteractiveFrameIsNotDarkenedByItsOcclusionUnlessKept) {
    const auto scene = load(R"({"effects": ["lighting", "ambient_occlusion"],
        "meshes": [{"shape": "sphere", "triangles": 2000}]})",
                            1);
    const PixelViewport window{0, 0, 64, 48};
    auto occluded = [&](InteractiveQuality quality, bool interactive) {
        Pipeline pipeline(scene, Backend::egl, false, quality);
        core::PlanRequest request;
        plan_for(scene->scene(), request);
        request.camera = scene->scene().cameras.front().camera;
        request.window = window;
        request.interactive = interactive;
        return pipeline
            .run(core::plan_frame(core::parse_config(config_text("2D-2.eqc"), "2D-2"), request))
            .destinations.at(0)
            .ambient_occlusion;
    };
    EXPECT_TRUE(occluded(InteractiveQuality{}, false));
    EXPECT_FALSE(occluded(InteractiveQuality{}, true)) << "darkened while moving";
    EXPECT_TRUE(occluded(InteractiveQuality{1, true}, true)) << "not kept when asked";
}

TEST(InteractiveQuality, ASampleDistanceScaleBelowOneIsRefused) {
    Window window(Backend::egl, {0, 0, 8, 8}, load(lit_sphere, 1), "test");
    EXPECT_THROW(window.set_quality(InteractiveQuality{0.5, false}), std::invalid_argument);
}

// The coarse mesh is partitioned into ranges as the full one is, so a DB
// frame drawn while moving composites to exactly what one window draws
// while moving, at half resolution: depth compositing of opaque surfaces
// is exact.
TEST(InteractiveQuality, AnInteractiveDBFrameEqualsTheInteractiveOneWindowFrame) {
    const auto scene = load(lit_sphere, 0.1);
    const PixelViewport window{0, 0, 96, 72};
    Pipeline one(scene, Backend::egl, true, InteractiveQuality{});
    Pipeline db(scene, Backend::egl, true, InteractiveQuality{});
    const auto reference =
        one.run(plan("1-window.eqc", scene->scene(), window, true, 0.5)).destinations.at(0).image;
    const auto composited =
        db.run(plan("DB-3-ds.eqc", scene->scene(), window, true, 0.5)).destinations.at(0).image;
    EXPECT_EQ(reference.viewport, (PixelViewport{0, 0, 48, 36}));
    EXPECT_EQ(differing(reference, composited), 0u);
    const auto full =
        one.run(plan("1-window.eqc", scene->scene(), window, false)).destinations.at(0).image;
    EXPECT_EQ(full.viewport, window);
}

TEST(InteractiveQuality, VolumesSampledFartherApartWhileMovingAndAtTheirOwnDistanceAfter) {
    const auto scene = load(blobs, 1);
    const PixelViewport window{0, 0, 64, 48};
    Pipeline pipeline(scene, Backend::egl, true, InteractiveQuality{4, false});
    auto draw = [&](bool interactive) {
        return pipeline.run(plan("1-window.eqc", scene->scene(), window, interactive))
            .destinations.at(0)
            .image;
    };
    const auto full = draw(false);
    const auto moving = draw(true);
    EXPECT_GT(differing(full, moving), 0u) << "a quarter of the samples";
    const auto still = draw(false);
    EXPECT_EQ(differing(full, still), 0u);
}

}  // namespace
}  // namespace tessera::render
