#include "tessera/render/pipeline.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <barrier>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "sort_last_config.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/scene.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using test::blobs;

std::string read(const std::string& path) {
    std::ifstream in(std::string(TESSERA_SOURCE_DIR) + "/" + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

core::FramePlan plan(const std::string& config, const Scene& scene, core::PixelViewport window,
                     std::uint64_t frame = 0) {
    core::PlanRequest request;
    plan_for(scene, request);
    request.frame = frame;
    request.camera = scene.cameras.front().camera;
    request.window = window;
    return core::plan_frame(core::parse_config(read("configs/" + config), config), request);
}

std::shared_ptr<const SceneData> load(const std::string& json) {
    return std::make_shared<const SceneData>(parse_scene(json, "test.json", "."));
}

// A lit sphere: shading varies across it, so a tile drawn with a wrong
// frustum or view shows at once.
const char* sphere = R"({"background": [0.1, 0.1, 0.15], "effects": ["lighting"],
    "meshes": [{"shape": "sphere", "triangles": 8000, "color": [0.9, 0.6, 0.3]}]})";

struct Difference {
    int max = 0;           // largest difference of one channel
    std::size_t over = 0;  // pixels with a channel differing by more than the tolerance
    double psnr = 0;       // over RGB, in dB
};

Difference compare(const composite::Image& a, const composite::Image& b, int tolerance) {
    EXPECT_EQ(a.viewport, b.viewport);
    Difference d;
    double squared = 0;
    for (std::size_t p = 0; p + 3 < std::min(a.color.size(), b.color.size()); p += 4) {
        bool over = false;
        for (std::size_t c = 0; c < 3; ++c) {
            const int e = std::abs(int(a.color[p + c]) - int(b.color[p + c]));
            d.max = std::max(d.max, e);
            over = over || e > tolerance;
            squared += double(e) * e;
        }
        d.over += over;
    }
    const double mse = squared / (double(a.color.size()) / 4 * 3);
    d.psnr = mse == 0 ? 99 : 10 * std::log10(255.0 * 255.0 / mse);
    return d;
}

// The 871k-triangle dragon, or none and `missing` saying why (its data
// not fetched).
Scene load_dragon(std::string& missing) {
    try {
        return load_scene(std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/dragon.json");
    } catch (const SceneError& e) {
        missing = e.what();
        return {};
    }
}

const composite::Image& first(const FrameResult& r) { return r.destinations.front().image; }

constexpr core::PixelViewport small{0, 0, 96, 72};

TEST(PipelineTest, TwoDTilesAssembledEqualTheSingleChannelRender) {
    const auto scene = load(sphere);
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    for (const char* config : {"2D-2.eqc", "2D-3.eqc", "2D-4.eqc"}) {
        const auto tiled = pipeline.run(plan(config, scene->scene(), small));
        // One step per channel: each tile's frustum is the full one cut at
        // pixel edges, so rasterization matches up to rounding in the
        // interpolated shading (measured here: at most 1).
        const Difference d = compare(first(tiled), first(full), 1);
        EXPECT_EQ(d.over, 0u) << config << ": largest difference " << d.max;
    }
}

// Shadow maps are baked from every prop the renderer has, not only those a
// tile's frustum keeps, and fitted to the light and their bounds: each tile
// bakes the map the single channel does. A range's renderer holds the other
// ranges' pieces as casters it does not draw, so it bakes that map too.
TEST(PipelineTest, ShadowedTilesAndRangesEqualTheSingleChannelRender) {
    const auto scene = load(R"({"background": [0.2, 0.2, 0.3], "effects": ["lighting", "shadows"],
        "lights": [{"kind": "scene", "position": [1, 1, 1]}],
        "meshes": [{"shape": "sphere", "triangles": 4000, "color": [0.9, 0.6, 0.3]},
                   {"shape": "wave", "triangles": 8000, "color": [0.7, 0.8, 0.9]}]})");
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    for (const char* config : {"2D-2.eqc", "2D-4.eqc", "DB-2-ds.eqc", "DB-3-ds.eqc"}) {
        const auto tiled = pipeline.run(plan(config, scene->scene(), small));
        // Within 1 level on 99.9 % of the pixels: a tile reads the map
        // through its own projection, whose float rounding the exponential
        // map's exp(11 dz) magnifies on the odd pixel at a shadow's edge
        // (measured: 2 of 6912 pixels, by at most 3 levels; ranges draw
        // the whole frame's projection, and no pixel differs). Ranges that
        // baked their own pieces only differed on 67 pixels, by up to 170.
        const Difference d = compare(first(tiled), first(full), 1);
        EXPECT_LE(d.over, std::size_t(small.w) * small.h / 1000)
            << config << ": largest difference " << d.max;
        EXPECT_GT(d.psnr, 60) << config;
    }
}

// A lit sphere and wave with `effect`, which runs on the composited frame
// (`ran` says it did), under 2D and DB compounds against one window.
void expect_compounds_keep(const std::string& effect, bool DestinationImage::*ran) {
    const auto scene =
        load(R"({"background": [0.1, 0.1, 0.15], "effects": ["lighting", )" + effect + R"(],
        "meshes": [{"shape": "sphere", "triangles": 8000, "color": [0.9, 0.6, 0.3]},
                   {"shape": "wave", "triangles": 8000, "color": [0.7, 0.8, 0.9]}]})");
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    ASSERT_TRUE(full.destinations.front().*ran) << effect;
    for (const char* config : {"2D-2.eqc", "2D-4.eqc", "DB-2-ds.eqc", "DB-3-ds.eqc"}) {
        const auto parts = pipeline.run(plan(config, scene->scene(), small));
        EXPECT_TRUE(parts.destinations.front().*ran) << config;
        const Difference d = compare(first(parts), first(full), 1);
        EXPECT_LE(d.over, std::size_t(small.area() / 1000))
            << effect << ", " << config << ": largest difference " << d.max << ", " << d.over
            << " pixels over 1";
    }
}

// FXAA filters the composited frame, not each tile or range as drawn: every
// compound hands it the pixels one window would, so it blends each edge as
// one window does, seams between tiles and ranges included. Within 1 level
// on 99.9 % of the pixels, as the compounds are without FXAA: tiles are the
// single channel's rasterization up to a step of shading, ranges up to the
// depth test's ties at their seams, which FXAA may spread to the
// neighbours of the odd pixel (measured: no pixel differs in any of them).
TEST(PipelineTest, FxaaOfTilesAndRangesEqualsTheSingleChannels) {
    expect_compounds_keep(R"("fxaa")", &DestinationImage::fxaa);
}

// Ambient occlusion darkens the composited frame by its depth, which every
// compound's frames bring along: tiles and ranges are darkened as one
// window is. Within 1 level on 99.9 % of the pixels: a tile's depths differ
// from one window's in their last bits (its own projection), which the
// occlusion, continuous in them, turns into rounding.
TEST(PipelineTest, AmbientOcclusionOfTilesAndRangesEqualsTheSingleChannels) {
    expect_compounds_keep(R"({"name": "ambient_occlusion", "radius": 0.1})",
                          &DestinationImage::ambient_occlusion);
}

// The dragon's thin features and creases at 640x512, where a tile's depths
// differ from one window's on 6 % of the pixels, in their last bits. The
// bar and its reason are the sphere's (measured: 3 pixels beyond a level
// under 2D-2, by up to 3; 2 under 2D-4; none under DB-3-ds). Darkened
// through the tile's own frustum instead of the whole frame's, 11742 were.
TEST(PipelineTest, AmbientOcclusionOfTheDragonInTilesAndRangesEqualsTheSingleChannels) {
    std::string missing;
    Scene dragon = load_dragon(missing);
    if (!missing.empty()) GTEST_SKIP() << "data not fetched (" << missing << ")";
    dragon.effects = dragon.effects | Effect::ambient_occlusion;
    const auto scene = std::make_shared<const SceneData>(std::move(dragon));
    Pipeline pipeline(scene, Backend::egl);
    const core::PixelViewport size{0, 0, 640, 512};
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), size));
    for (const char* config : {"2D-2.eqc", "2D-4.eqc", "DB-3-ds.eqc"}) {
        const Difference d =
            compare(first(pipeline.run(plan(config, scene->scene(), size))), first(full), 1);
        EXPECT_LE(d.over, std::size_t(size.area() / 1000))
            << config << ": largest difference " << d.max << ", " << d.over << " pixels over 1";
    }
}

TEST(PipelineTest, APlanWithoutTheDepthAmbientOcclusionNeedsIsRefused) {
    const auto scene =
        load(R"({"effects": ["ambient_occlusion"], "meshes": [{"shape": "sphere"}]})");
    core::PlanRequest request;
    request.camera = scene->scene().cameras.front().camera;
    const auto without =
        core::plan_frame(core::parse_config(read("configs/2D-2.eqc"), "2D-2"), request);
    try {
        check_compounds(scene->scene(), without);
        ADD_FAILURE() << "a 2D-2 plan of color-only tiles was accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("carries no depth"));
    }
    plan_for(scene->scene(), request);
    EXPECT_NO_THROW(check_compounds(
        scene->scene(),
        core::plan_frame(core::parse_config(read("configs/2D-2.eqc"), "2D-2"), request)));
}

TEST(PipelineTest, AnOpaqueSceneBlendedByAlphaIsRefused) {
    const auto scene = load(R"({"meshes": [{"shape": "sphere"}]})");
    core::PlanRequest request;
    plan_for(scene->scene(), request);
    request.camera = scene->scene().cameras.front().camera;
    const auto plan_of = [&](const char* config) {
        return core::plan_frame(core::parse_config(read(std::string("configs/") + config), config),
                                request);
    };
    try {
        check_compounds(scene->scene(), plan_of("volume-DB-alpha.eqc"));
        ADD_FAILURE() << "an opaque sphere's slabs were blended back to front";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("the scene is opaque"));
    }
    EXPECT_NO_THROW(check_compounds(scene->scene(), plan_of("DB-2-ds.eqc")));
}

// The hard case of tiles: two of one pixel's width at the frame's left
// edge, beside one of the rest. Effects on the composited frame do not see
// the tiles at all; their frames, depth included, must still land where
// they belong.
TEST(PipelineTest, EffectsOnTheCompositedFrameHoldForTilesOfOnePixelAtTheFrameEdge) {
    std::string text = read("configs/2D-3.eqc");
    const std::string children = R"(            load_equalizer { mode VERTICAL }
            compound {}
            compound { channel "channel2" outputframe {} }
            compound { channel "channel3" outputframe {} })";
    const auto at = text.find(children);
    ASSERT_NE(at, std::string::npos) << "2D-3.eqc changed";
    const double px = 1.0 / small.w;
    text.replace(at, children.size(),
                 fmt::format(R"(            compound {{ viewport [ {} 0 {} 1 ] }}
            compound {{ channel "channel2" viewport [ 0 0 {} 1 ] outputframe {{}} }}
            compound {{ channel "channel3" viewport [ {} 0 {} 1 ] outputframe {{}} }})",
                             2 * px, 1 - 2 * px, px, px, px));
    const auto scene = load(R"({"background": [0.1, 0.1, 0.15],
        "effects": ["lighting", "fxaa", {"name": "ambient_occlusion", "radius": 0.1}],
        "meshes": [{"shape": "wave", "triangles": 8000, "color": [0.7, 0.8, 0.9]}]})");
    Pipeline pipeline(scene, Backend::egl);
    core::PlanRequest request;
    plan_for(scene->scene(), request);
    request.camera = scene->scene().cameras.front().camera;
    request.window = small;
    const auto tiles = core::plan_frame(core::parse_config(text, "thin tiles"), request);
    const auto narrow =
        std::find_if(tiles.channels.begin(), tiles.channels.end(),
                     [](const core::ChannelPlan& c) { return c.channel == "channel2"; });
    ASSERT_NE(narrow, tiles.channels.end());
    EXPECT_EQ(narrow->tasks.back().destination_viewport, (core::PixelViewport{0, 0, 1, small.h}));
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    const auto split = pipeline.run(tiles);
    EXPECT_TRUE(split.destinations.front().fxaa);
    EXPECT_TRUE(split.destinations.front().ambient_occlusion);
    // The bar and the reasons of the tests above.
    const Difference d = compare(first(split), first(full), 1);
    EXPECT_LE(d.over, std::size_t(small.area() / 1000))
        << "largest difference " << d.max << ", " << d.over << " pixels over 1";
}

// The same for a volume, in tiles and in slabs blended back to front.
TEST(PipelineTest, FxaaOfVolumeTilesAndSlabsEqualsTheSingleChannels) {
    std::string json = blobs;
    json.insert(1, R"("effects": ["fxaa"], )");
    const auto scene = load(json);
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    ASSERT_TRUE(full.destinations.front().fxaa);
    // Tiles are the single channel's rays (measured: no pixel differs).
    const Difference tiles =
        compare(first(pipeline.run(plan("2D-4.eqc", scene->scene(), small))), first(full), 1);
    EXPECT_LE(tiles.over, std::size_t(small.area() / 1000)) << "largest difference " << tiles.max;
    // Slabs blended in half floats are the single channel's picture up to
    // a level of rounding (the slab test below). FXAA's contrast
    // thresholds may turn that level at an edge into a blend of other
    // neighbours (measured: 2 pixels beyond a level, up to 4; with slabs
    // read back as rgba8, 11, up to 13).
    const Difference slabs = compare(
        first(pipeline.run(plan("volume-DB-alpha.eqc", scene->scene(), small))), first(full), 1);
    EXPECT_LE(slabs.over, std::size_t(small.area() / 1000)) << "largest difference " << slabs.max;
    EXPECT_GT(slabs.psnr, 40);
}

TEST(PipelineTest, VolumeTilesAssembledEqualTheSingleChannelRender) {
    const auto scene = load(blobs);
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    const auto tiled = pipeline.run(plan("2D-4.eqc", scene->scene(), small));
    // Rays start from each fragment's own position, so a tile's rays are
    // the full view's up to float rounding: a step or two per channel.
    const Difference d = compare(first(tiled), first(full), 2);
    EXPECT_EQ(d.over, 0u) << "largest difference " << d.max;
}

// The real data set, once: the 871k-triangle dragon in tiles.
TEST(PipelineTest, DragonTilesAssembledEqualTheSingleChannelRender) {
    std::string missing;
    Scene dragon = load_dragon(missing);
    if (!missing.empty()) GTEST_SKIP() << "data not fetched (" << missing << ")";
    const auto scene = std::make_shared<const SceneData>(std::move(dragon));
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    const auto tiled = pipeline.run(plan("2D-2.eqc", scene->scene(), small));
    // As for the sphere: the same rasterization, up to one step of shading.
    const Difference d = compare(first(tiled), first(full), 1);
    EXPECT_EQ(d.over, 0u) << "largest difference " << d.max;

    // FXAA on the composited dragon, whose thin features make edges
    // everywhere, and its shadows on itself, with the bars and the reasons
    // of the sphere's tests.
    for (const Effect effect : {Effect::fxaa, Effect::shadows}) {
        Scene with = scene->scene();
        with.effects = with.effects | effect;
        const auto data = std::make_shared<const SceneData>(std::move(with));
        Pipeline effected(data, Backend::egl);
        const auto whole = effected.run(plan("1-window.eqc", data->scene(), small));
        for (const char* config : {"2D-4.eqc", "DB-3-ds.eqc"}) {
            const Difference e =
                compare(first(effected.run(plan(config, data->scene(), small))), first(whole), 1);
            EXPECT_LE(e.over, std::size_t(small.area() / 1000))
                << effect_name(effect) << ", " << config << ": largest difference " << e.max;
        }
    }
}

TEST(PipelineTest, DbRangesDepthCompositedEqualTheFullRender) {
    const auto scene = load(sphere);
    Pipeline pipeline(scene, Backend::egl);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene(), small));
    const auto db = pipeline.run(plan("DB-2-ds.eqc", scene->scene(), small));
    // Each pixel is one triangle's in both, so only the depth test's ties at
    // range seams may choose the neighbour triangle: a handful of pixels
    // (under 1%) by up to a shading step of adjacent faces.
    const Difference d = compare(first(db), first(full), 2);
    EXPECT_LE(d.over, std::size_t(small.area() / 100)) << "largest difference " << d.max;
    EXPECT_GT(d.psnr, 40);
    EXPECT_TRUE(first(db).has_depth());
}

// Every slab is the whole volume cropped to its planes: its rays sample the
// whole view's lattice and take exactly the samples between the planes, so
// the slabs blended back to front are the one-window picture but for
// rounding. The planner has blended slabs drawn, read back and carried
// between rounds in half floats (core frame_color), so the composited
// frame is rounded to 8 bits once, as the one window rounds its draw once:
// two roundings of values that differ by float error differ by at most a
// level, on every pixel. (Read back as rgba8, each slab added its own
// rounding: up to 3 levels, on up to 0.48 % of the pixels beyond 1.) From
// the front and the side, with and without gradient shading, 2 to 8 slabs,
// under every schedule, with a slab drawn on the destination channel or
// not: a channel's own slab takes its place in the back-to-front order as
// the slabs it receives do (kept behind all of them, it was off by up to
// 70 levels).
TEST(PipelineTest, VolumeSlabsAlphaCompositedEqualOneWindowWithinALevel) {
    for (const bool shaded : {false, true}) {
        std::string json = blobs;
        if (shaded) json.insert(1, R"("effects": ["volume_shading"], )");
        const auto scene = load(json);
        Pipeline pipeline(scene, Backend::egl);
        for (const char* camera : {"front", "side"}) {
            auto frame = [&](const std::string& text) {
                core::PlanRequest request;
                request.camera = scene->scene().camera(camera);
                request.window = small;
                return first(
                    pipeline.run(core::plan_frame(core::parse_config(text, "slabs"), request)));
            };
            const auto full = frame(read("configs/1-window.eqc"));
            for (const char* compositing : {"direct_send", "binary_swap", "radix_k 3"}) {
                for (const bool destination_draws : {true, false}) {
                    for (int n = 2; n <= 8; ++n) {
                        const auto slabs = frame(support::sort_last_config(
                            {compositing, n, small.w, small.h, "COLOR", destination_draws}));
                        const Difference d = compare(slabs, full, 1);
                        EXPECT_LE(d.max, 1)
                            << compositing << ", " << n << " slabs"
                            << (destination_draws ? ", one on the destination, " : ", ") << camera
                            << (shaded ? ", shaded" : "") << ": largest difference " << d.max
                            << " on " << d.over << " pixels";
                    }
                }
            }
        }
    }
}

// The sphere's horizontal centre of mass: where its pixels differ from the
// background.
double centre_x(const composite::Image& image) {
    double sum = 0, count = 0;
    for (int y = 0; y < image.viewport.h; ++y) {
        for (int x = 0; x < image.viewport.w; ++x) {
            const auto* p = &image.color[(std::size_t(y) * image.viewport.w + x) * 4];
            if (p[0] > 60) {
                sum += x;
                ++count;
            }
        }
    }
    return count > 0 ? sum / count : -1;
}

TEST(PipelineTest, StereoEyesDifferWithTheRightDisparitySign) {
    const auto scene = load(sphere);
    Pipeline pipeline(scene, Backend::egl);
    const auto frame = pipeline.run(plan("eye.eqc", scene->scene(), small));
    ASSERT_EQ(frame.destinations.size(), 2u);
    EXPECT_EQ(frame.destinations[0].eye, core::Eye::left);
    EXPECT_EQ(frame.destinations[1].eye, core::Eye::right);
    const double left = centre_x(frame.destinations[0].image);
    const double right = centre_x(frame.destinations[1].image);
    // The sphere lies behind the wall (2.2 from the eye, the wall at 1):
    // uncrossed disparity, so the left eye sees it further left.
    EXPECT_GT(left, 0);
    EXPECT_LT(left, right);
    EXPECT_GT(right - left, 0.5) << "the eyes' images barely differ";
}

TEST(PipelineTest, SkipsWhatThePlanAndSceneDoNotNeed) {
    const auto scene = load(sphere);
    Pipeline pipeline(scene, Backend::egl);
    const auto first_frame = pipeline.run(plan("2D-2.eqc", scene->scene(), small, 0));
    const auto second_frame = pipeline.run(plan("2D-2.eqc", scene->scene(), small, 1));
    int draws = 0, readbacks = 0;
    for (const auto& s : first_frame.statistics) {
        if (s.kind == core::TaskKind::draw) {
            ++draws;
            EXPECT_FALSE(s.unchanged);
            EXPECT_EQ(s.samples, 0) << "multisampling without anti_aliasing in the scene";
            EXPECT_FALSE(s.depth_peeling) << "depth peeling for an opaque scene";
            EXPECT_EQ(s.eye, core::Eye::cyclop);
        }
        if (s.kind == core::TaskKind::readback) {
            ++readbacks;
            EXPECT_TRUE(s.color);
            EXPECT_FALSE(s.depth) << "depth read back for a 2D plan";
            EXPECT_FALSE(s.alpha) << "alpha kept for an opaque scene";
        }
    }
    EXPECT_EQ(draws, 2);
    EXPECT_EQ(readbacks, 1);
    for (const auto& s : second_frame.statistics) {
        if (s.kind == core::TaskKind::draw) {
            EXPECT_TRUE(s.unchanged) << "a frame that changed nothing was drawn again";
        }
    }
    EXPECT_EQ(compare(first(first_frame), first(second_frame), 0).over, 0u);
}

TEST(PipelineTest, AFailedTaskFailsTheFrameByNameAndThePipelineGoesOn) {
    const auto scene = load(sphere);
    Pipeline pipeline(scene, Backend::egl);
    auto broken = plan("2D-2.eqc", scene->scene(), small);
    for (auto& channel : broken.channels) {
        for (auto& task : channel.tasks) {
            if (task.kind == core::TaskKind::draw) task.pixel_viewport = {0, 0, 1000, 1000};
        }
    }
    try {
        pipeline.run(broken);
        FAIL() << "a task outside its window ran";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("is not inside the window"), std::string::npos)
            << e.what();
    }
    // The pipeline keeps working after a failed frame.
    EXPECT_EQ(pipeline.run(plan("2D-2.eqc", scene->scene(), small)).destinations.size(), 1u);
}

}  // namespace
}  // namespace tessera::render
