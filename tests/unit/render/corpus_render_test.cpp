// Every sample config and every config of the Equalizer distribution
// through the in-process pipeline on the synthetic backend, each a test of
// its own: each that plans renders frames 0 and 1 (a DPlex config's two
// phases), with an image of its size for every destination of the plan.
// One the planner refuses as unsupported is skipped with the refusal, so
// that the counts say how many render and how many name what the planner
// does not do yet; so is one a session of the opaque sphere would be
// refused with (volume-DB-alpha blends slabs, the sphere's meet by depth).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "equalizer_corpus.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"

namespace tessera::render {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

const std::shared_ptr<const SceneData>& sphere() {
    static const auto scene = std::make_shared<const SceneData>(
        load_scene(support::sample_configs() / "scenes" / "sphere.json"));
    return scene;
}

class CorpusRender : public ::testing::TestWithParam<fs::path> {};

TEST_P(CorpusRender, RendersEveryDestinationOfItsPlan) {
    const core::ConfigFile file =
        core::parse_config(read(GetParam()), GetParam().filename().string());
    Pipeline pipeline(sphere(), Backend::synthetic);
    for (std::uint64_t frame = 0; frame < 2; ++frame) {
        core::PlanRequest request;
        plan_for(sphere()->scene(), request);
        request.frame = frame;
        request.camera = sphere()->scene().cameras.front().camera;
        core::FramePlan plan;
        try {
            plan = core::plan_frame(file, request);
        } catch (const core::UnsupportedError& refused) {
            GTEST_SKIP() << refused.what();
        }
        ASSERT_FALSE(plan.destinations.empty()) << "frame " << frame;
        try {
            check_compounds(sphere()->scene(), plan);
        } catch (const std::invalid_argument& refused) {
            // A session of it and this opaque scene is refused, as said.
            GTEST_SKIP() << refused.what();
        }
        const FrameResult result = pipeline.run(plan);
        for (std::size_t d = 0; d < plan.destinations.size(); ++d) {
            const auto& size = plan.destinations[d].size;
            const auto shown = std::find_if(
                result.destinations.begin(), result.destinations.end(),
                [&](const DestinationImage& image) { return image.destination == int(d); });
            ASSERT_NE(shown, result.destinations.end())
                << "frame " << frame << ": destination " << d << " not shown";
            EXPECT_EQ(shown->image.viewport.w, size.w) << "destination " << d;
            EXPECT_EQ(shown->image.viewport.h, size.h) << "destination " << d;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Configs, CorpusRender, ::testing::ValuesIn(support::samples_and_corpus()),
                         [](const auto& info) { return support::config_test_name(info.param); });

}  // namespace
}  // namespace tessera::render
