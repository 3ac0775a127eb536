// Whole plans on the synthetic backend through the in-process pipeline:
// every decomposition, eye pass and compositing schedule of a frame
// against one channel drawing the whole view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "sort_last_config.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "window_tasks.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

using test::scene_from;

std::shared_ptr<const SceneData> scene_file(const std::string& name) {
    return std::make_shared<const SceneData>(
        load_scene(std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/" + name));
}

// Whole plans through the in-process pipeline, against one channel drawing
// the whole view: an odd window size, so that splits do not fall on cells.
constexpr PixelViewport odd{0, 0, 161, 97};

std::string read(const std::string& path) {
    std::ifstream in(std::string(TESSERA_SOURCE_DIR) + "/" + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

core::FramePlan plan(const std::string& config, const Scene& scene,
                     std::optional<core::Camera> camera = std::nullopt) {
    core::PlanRequest request;
    request.camera = camera ? *camera : scene.cameras.front().camera;
    request.window = odd;
    return core::plan_frame(core::parse_config(read("configs/" + config), config), request);
}

int largest_difference(const composite::Image& a, const composite::Image& b) {
    EXPECT_EQ(a.viewport, b.viewport);
    EXPECT_EQ(a.color.size(), b.color.size());
    int largest = 0;
    for (std::size_t i = 0; i < std::min(a.color.size(), b.color.size()); ++i) {
        largest = std::max(largest, std::abs(int(a.color[i]) - int(b.color[i])));
    }
    return largest;
}

TEST(SyntheticPipelineTest, EveryDecompositionEqualsTheSingleChannelImageBitForBit) {
    const auto scene = scene_file("sphere.json");
    Pipeline pipeline(scene, Backend::synthetic);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene()));
    ASSERT_EQ(full.destinations.size(), 1u);
    for (const char* config : {"2D-2.eqc", "2D-3.eqc", "2D-4.eqc", "DB-2-ds.eqc", "DB-3-ds.eqc",
                               "DB-4-ds.eqc", "DB-4-bs.eqc", "DB-6-rk.eqc"}) {
        const auto frame = pipeline.run(plan(config, scene->scene()));
        ASSERT_EQ(frame.destinations.size(), 1u) << config;
        const auto& image = frame.destinations.front().image;
        EXPECT_EQ(largest_difference(image, full.destinations.front().image), 0) << config;
    }
}

// DPlex: whichever channel's turn a frame is, it shows the single channel's image.
TEST(SyntheticPipelineTest, EveryDPlexPhaseEqualsTheSingleChannelImageBitForBit) {
    const auto scene = scene_file("sphere.json");
    Pipeline pipeline(scene, Backend::synthetic);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene()));
    core::PlanRequest request;
    request.camera = scene->scene().cameras.front().camera;
    request.window = odd;
    const auto config = core::parse_config(read("configs/DPlex-2.eqc"), "DPlex-2.eqc");
    for (request.frame = 0; request.frame < 4; ++request.frame) {
        const auto frame = pipeline.run(core::plan_frame(config, request));
        ASSERT_EQ(frame.destinations.size(), 1u);
        EXPECT_EQ(
            largest_difference(frame.destinations.front().image, full.destinations.front().image),
            0)
            << "frame " << request.frame;
    }
}

// Each eye's image, routed from its channel to the destination, equals the
// single channel drawing with that eye's view.
TEST(SyntheticPipelineTest, StereoEyesEqualTheSingleChannelWithEachEyesView) {
    const auto scene = scene_file("sphere.json");
    Pipeline pipeline(scene, Backend::synthetic);
    const auto stereo_plan = plan("eye.eqc", scene->scene());
    const auto stereo = pipeline.run(stereo_plan);
    ASSERT_EQ(stereo.destinations.size(), 2u);
    for (const auto& eye_image : stereo.destinations) {
        const PlanTask* eye_draw = nullptr;
        for (const auto& channel : stereo_plan.channels) {
            for (const auto& t : channel.tasks) {
                if (t.kind == TaskKind::draw && t.eye == eye_image.eye) eye_draw = &t;
            }
        }
        ASSERT_NE(eye_draw, nullptr);
        auto mono = plan("1-window.eqc", scene->scene());
        for (auto& channel : mono.channels) {
            for (auto& t : channel.tasks) t.view_matrix = eye_draw->view_matrix;
        }
        const auto single = pipeline.run(mono);
        EXPECT_EQ(largest_difference(eye_image.image, single.destinations.front().image), 0)
            << "eye " << int(eye_image.eye);
    }
    EXPECT_GT(largest_difference(stereo.destinations[0].image, stereo.destinations[1].image), 0)
        << "the eyes see the same picture";
}

TEST(SyntheticPipelineTest, VolumeSlabsAlphaCompositedAreWithinOneStepPerSlab) {
    const auto scene = scene_file("blobs.json");
    Pipeline pipeline(scene, Backend::synthetic);
    const auto full = pipeline.run(plan("1-window.eqc", scene->scene()));
    const auto slabs = pipeline.run(plan("volume-DB-alpha.eqc", scene->scene()));
    // Each pixel is one slab's, blended over the others' transparent black
    // in float and rounded to 8 bits: one step at most per compositing step
    // (three slabs), not bit-exact in general; the flattening onto the
    // background is the same in both.
    EXPECT_LE(largest_difference(slabs.destinations.front().image, full.destinations.front().image),
              3);
    for (const auto& s : slabs.statistics) {
        if (s.kind == TaskKind::readback) {
            EXPECT_TRUE(s.alpha);
        }
    }
}

TEST(SyntheticPipelineTest, ACameraChangeChangesTheFrame) {
    const auto scene = scene_file("sphere.json");
    Pipeline pipeline(scene, Backend::synthetic);
    const auto before = pipeline.run(plan("2D-2.eqc", scene->scene()));
    core::Camera moved = scene->scene().cameras.front().camera;
    moved.position.x += 0.2;
    const auto after = pipeline.run(plan("2D-2.eqc", scene->scene(), moved));
    EXPECT_GT(
        largest_difference(before.destinations.front().image, after.destinations.front().image), 0);
    for (const auto& s : after.statistics) {
        if (s.kind == TaskKind::draw) {
            EXPECT_FALSE(s.unchanged);
        }
    }
}

// Every compositing schedule as sessions run it: the planner's frames, run
// by the in-process pipeline, for 2 to 8 children (odd counts included).
// Depth composites equal one channel drawing all of the data bit for bit;
// alpha composites stay within one 8-bit level of direct send, which blends
// every slab of a pixel in one pass.

// `n` channels of the odd window's size, the data split into n ranges
// under `compositing`, the frames carrying `buffers`.
std::string schedule_config(const std::string& compositing, int n, const std::string& buffers) {
    return support::sort_last_config({compositing, n, odd.w, odd.h, buffers});
}

composite::Image frame_of(Pipeline& pipeline, const Scene& scene, const std::string& text) {
    core::PlanRequest request;
    request.camera = scene.cameras.front().camera;
    request.window = odd;
    const auto frame =
        pipeline.run(core::plan_frame(core::parse_config(text, "schedule.eqc"), request));
    EXPECT_EQ(frame.destinations.size(), 1u);
    return frame.destinations.at(0).image;
}

// Pixels whose color differs from the bottom-left one, the background's.
std::size_t drawn_pixels(const composite::Image& image) {
    std::size_t drawn = 0;
    for (std::size_t i = 0; i < image.color.size(); i += 4) {
        drawn += !std::equal(&image.color[i], &image.color[i] + 4, image.color.begin());
    }
    return drawn;
}

const char* const schedules[] = {"direct_send", "binary_swap", "radix_k", "radix_k 2", "radix_k 3"};

TEST(SortLastSchedules, DepthCompositesEqualOneChannelDrawingEverythingBitForBit) {
    const auto scene = scene_from(R"({"background": [0, 0, 0.2], "meshes": [{"triangles": 400}]})");
    Pipeline pipeline(scene, Backend::synthetic);
    const composite::Image whole =
        frame_of(pipeline, scene->scene(), schedule_config("direct_send", 1, "COLOR DEPTH"));
    // The mesh covers a good part of the view: equality says something.
    ASSERT_GT(drawn_pixels(whole), std::size_t(odd.w * odd.h / 10));
    for (const char* compositing : schedules) {
        for (int n = 2; n <= 8; ++n) {
            const composite::Image image =
                frame_of(pipeline, scene->scene(), schedule_config(compositing, n, "COLOR DEPTH"));
            EXPECT_EQ(largest_difference(image, whole), 0) << compositing << ", " << n;
        }
    }
}

TEST(SortLastSchedules, AlphaCompositesStayWithinOneLevelOfTheOnePassBlend) {
    const auto scene = scene_from(R"({"background": [0.1, 0.1, 0.1], "effects": ["transparency"],
        "meshes": [{"triangles": 400, "opacity": 0.5}]})");
    Pipeline pipeline(scene, Backend::synthetic);
    for (int n = 2; n <= 8; ++n) {
        const composite::Image one_pass =
            frame_of(pipeline, scene->scene(), schedule_config("direct_send", n, "COLOR"));
        ASSERT_GT(drawn_pixels(one_pass), std::size_t(odd.w * odd.h / 10));
        for (const char* compositing : schedules) {
            const composite::Image image =
                frame_of(pipeline, scene->scene(), schedule_config(compositing, n, "COLOR"));
            // Each round stores its blend in the window's 8 bits; direct
            // send rounds once, the others once per round.
            EXPECT_LE(largest_difference(image, one_pass), 1) << compositing << ", " << n;
        }
    }
}

// A translucent frame is shown over the scene's opaque background: alpha
// 255 everywhere, and where no slab drew (outside sparse coverage's disk),
// the background's 0.1 rounded half up, 26 of 255.
TEST(SortLastSchedules, TranslucentFramesAreShownOverTheBackground) {
    const auto scene = scene_from(R"({"background": [0.1, 0.1, 0.1], "effects": ["transparency"],
        "synthetic_coverage": "sparse", "meshes": [{"triangles": 400, "opacity": 0.5}]})");
    Pipeline pipeline(scene, Backend::synthetic);
    const composite::Image shown =
        frame_of(pipeline, scene->scene(), schedule_config("direct_send", 2, "COLOR"));
    for (std::size_t i = 0; i < shown.color.size(); i += 4) {
        ASSERT_EQ(shown.color[i + 3], 255) << "pixel " << i / 4;
    }
    EXPECT_EQ(std::vector<int>(shown.color.begin(), shown.color.begin() + 4),
              (std::vector<int>{26, 26, 26, 255}));
    ASSERT_GT(drawn_pixels(shown), std::size_t(odd.w * odd.h / 5));
}

}  // namespace
}  // namespace tessera::render
