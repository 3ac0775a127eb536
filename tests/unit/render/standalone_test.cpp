#include "tessera/render/standalone.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tessera/render/image_file.hpp"
#include "tessera/render/scene.hpp"

namespace tessera::render {
namespace {

namespace fs = std::filesystem;

TEST(StandaloneTest, ParsesWindowSizes) {
    EXPECT_EQ(parse_window_size("1280x1024"), (core::PixelViewport{0, 0, 1280, 1024}));
    for (const char* bad : {"1280", "0x10", "12x-3", "axb", "1280x1024x2"}) {
        try {
            parse_window_size(bad);
            FAIL() << bad;
        } catch (const std::invalid_argument& e) {
            EXPECT_EQ(std::string(e.what()), std::string("--window: got \"") + bad +
                                                 "\", expected WIDTHxHEIGHT such as 1280x1024");
        }
    }
}

class StandaloneRenderTest : public testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("tessera_standalone_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
        options_.config = fs::path(TESSERA_SOURCE_DIR) / "configs/2D-2.eqc";
        options_.scene = fs::path(TESSERA_SOURCE_DIR) / "configs/scenes/sphere.json";
        options_.window = core::PixelViewport{0, 0, 80, 64};
        options_.out = dir_ / "out.png";
        options_.stats = dir_ / "stats.json";
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
    RenderOptions options_;
};

TEST_F(StandaloneRenderTest, WritesTheDestinationAndStatistics) {
    options_.frames = 2;
    const auto frames = render_standalone(options_);
    ASSERT_EQ(frames.size(), 2u);
    const auto image = read_color(options_.out);
    EXPECT_EQ(image.viewport, (core::PixelViewport{0, 0, 80, 64}));
    EXPECT_EQ(image.color, frames.back().destinations.front().image.color);
    std::ifstream in(options_.stats);
    const auto stats = nlohmann::json::parse(in);
    ASSERT_EQ(stats["frames"].size(), 2u);
    // Two channels draw in the first frame; the second repeats it.
    EXPECT_EQ(stats["totals"]["draws"], 2);
    EXPECT_EQ(stats["totals"]["draws_unchanged"], 2);
    EXPECT_EQ(stats["totals"]["depth_readbacks"], 0);
    EXPECT_EQ(stats["totals"]["alpha_readbacks"], 0);
    EXPECT_EQ(stats["totals"]["multisampled_draws"], 0);
}

TEST_F(StandaloneRenderTest, WritesDepthWhenThePlanHasIt) {
    options_.config = fs::path(TESSERA_SOURCE_DIR) / "configs/DB-2-ds.eqc";
    options_.depth_out = dir_ / "depth.exr";
    render_standalone(options_);
    EXPECT_TRUE(fs::exists(options_.depth_out));
}

TEST_F(StandaloneRenderTest, ABadSceneIsAnErrorNamingTheField) {
    options_.scene = dir_ / "bad.json";
    std::ofstream(options_.scene) << R"({"meshes": [{"triangles": "many"}]})";
    try {
        render_standalone(options_);
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_EQ(std::string(e.what()), options_.scene.string() +
                                             ": meshes[0].triangles: expected a positive integer, "
                                             "got \"many\"");
    }
    EXPECT_FALSE(fs::exists(options_.out));
}

TEST_F(StandaloneRenderTest, AnUnknownCameraPresetIsNamed) {
    options_.camera = "overhead";
    EXPECT_THROW(render_standalone(options_), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::render
