// Anaglyph destinations: both eyes of a frame as one image, each color
// channel from the eye whose mask has it, the same pixels as the two eye
// images of the same plan without the anaglyph, on the synthetic and the
// GL backend.
#include "eye_pairs.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"

namespace tessera::render {
namespace {

using ::testing::HasSubstr;

std::string read(const std::string& path) {
    std::ifstream in(std::string(TESSERA_SOURCE_DIR) + "/" + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::shared_ptr<const SceneData> sphere() {
    static const auto scene = std::make_shared<const SceneData>(
        load_scene(std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json"));
    return scene;
}

// configs/eye.eqc (the left eye drawn on channel2 and sent, the right on
// the destination) with `attributes` on its destination compound.
std::string eye_config(const std::string& attributes) {
    std::string text = read("configs/eye.eqc");
    const std::string destination = "channel ( segment 0 view 0 )";
    text.replace(text.find(destination), destination.size(), destination + "\n" + attributes);
    return text;
}

// The destination draws both eyes itself, as youtube.stereo.eqc's first
// segment does.
std::string own_eyes_config(const std::string& attributes) {
    return R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 1280 1024 ] channel { name "channel1" } } } }
  observer { eye_base 0.065 }
  layout { view { mode STEREO observer 0 } }
  canvas { layout 0 wall { bottom_left [ -.64 -.512 -1 ] bottom_right [ .64 -.512 -1 ]
                           top_left [ -.64 .512 -1 ] }
           segment { channel "channel1" } }
  compound { channel ( segment 0 view 0 ) )" +
           attributes + " } } }\n";
}

FrameResult run(Pipeline& pipeline, const std::string& text) {
    core::PlanRequest request;
    plan_for(sphere()->scene(), request);
    request.camera = sphere()->scene().cameras.front().camera;
    request.window = core::PixelViewport{0, 0, 161, 97};
    return pipeline.run(core::plan_frame(core::parse_config(text, "stereo.eqc"), request));
}

const composite::Image& eye_image(const FrameResult& result, core::Eye eye) {
    for (const auto& shown : result.destinations) {
        if (shown.eye == eye) return shown.image;
    }
    throw std::runtime_error("no image of that eye");
}

// Red from the left eye, green and blue from the right, alpha from the
// right: Equalizer's default masks, bit for bit against the two images
// the same config shows without its stereo_mode.
void expect_anaglyph_of_the_eyes(Backend backend, const std::string& anaglyph,
                                 const std::string& plain) {
    Pipeline pipeline(sphere(), backend);
    const FrameResult eyes = run(pipeline, plain);
    ASSERT_EQ(eyes.destinations.size(), 2u);
    const FrameResult one = run(pipeline, anaglyph);
    ASSERT_EQ(one.destinations.size(), 1u);
    EXPECT_EQ(one.destinations[0].eye, core::Eye::cyclop);
    const composite::Image& left = eye_image(eyes, core::Eye::left);
    const composite::Image& right = eye_image(eyes, core::Eye::right);
    const composite::Image& image = one.destinations[0].image;
    ASSERT_EQ(image.viewport, right.viewport);
    ASSERT_EQ(image.color_format, composite::ColorFormat::rgba8);
    std::size_t eyes_differ = 0;
    for (std::size_t p = 0; p < std::size_t(image.viewport.area()); ++p) {
        ASSERT_EQ(image.color[4 * p], left.color[4 * p]) << "red of pixel " << p;
        for (std::size_t c = 1; c < 4; ++c) {
            ASSERT_EQ(image.color[4 * p + c], right.color[4 * p + c])
                << "channel " << c << " of pixel " << p;
        }
        eyes_differ += left.color[4 * p] != right.color[4 * p];
    }
    EXPECT_GT(eyes_differ, 0u) << "the eyes see the same red: the test shows nothing";
}

TEST(EyePairs, AnEyeCompoundFormAnaglyphIsEachEyeThroughItsMask) {
    expect_anaglyph_of_the_eyes(Backend::synthetic,
                                eye_config("attributes { stereo_mode ANAGLYPH }"), eye_config(""));
}

TEST(EyePairs, ADestinationDrawingBothEyesShowsThemAsOneAnaglyph) {
    expect_anaglyph_of_the_eyes(Backend::synthetic,
                                own_eyes_config("attributes { stereo_mode ANAGLYPH }"),
                                own_eyes_config(""));
}

TEST(EyePairs, AnaglyphOnTheGlBackendIsEachEyeThroughItsMask) {
    expect_anaglyph_of_the_eyes(Backend::egl, eye_config("attributes { stereo_mode ANAGLYPH }"),
                                eye_config(""));
}

DestinationImage eye_of(core::Eye eye, std::uint8_t value) {
    DestinationImage shown;
    shown.destination = 0;
    shown.eye = eye;
    shown.image = composite::make_image({0, 0, 2, 1}, composite::ColorFormat::rgba8, false);
    for (auto& byte : shown.image.color) byte = value;
    return shown;
}

TEST(EyePairs, TheEyesPairInEitherOrder) {
    for (const bool left_first : {true, false}) {
        EyePairs pairs;
        const auto first =
            left_first ? eye_of(core::Eye::left, 200) : eye_of(core::Eye::right, 100);
        const auto second =
            left_first ? eye_of(core::Eye::right, 100) : eye_of(core::Eye::left, 200);
        EXPECT_FALSE(pairs.add(first, core::Anaglyph{}));
        const auto both = pairs.add(second, core::Anaglyph{});
        ASSERT_TRUE(both);
        EXPECT_EQ(both->image.color[0], 200) << "red from the left eye";
        EXPECT_EQ(both->image.color[1], 100) << "green from the right eye";
        core::FramePlan plan;
        plan.destinations.push_back({"channel1", {0, 0, 2, 1}, {0, 0, 2, 1}, {}, core::Anaglyph{}});
        EXPECT_NO_THROW(pairs.check_done(plan));
    }
}

TEST(EyePairs, AnEyeWithoutItsOtherIsAnError) {
    core::FramePlan plan;
    plan.destinations.push_back({"channel1", {0, 0, 2, 1}, {0, 0, 2, 1}, {}, core::Anaglyph{}});
    EyePairs pairs;
    pairs.add(eye_of(core::Eye::left, 1), core::Anaglyph{});
    try {
        pairs.check_done(plan);
        FAIL() << "one eye passed";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("channel1 showed its left eye only"));
    }
    EXPECT_THROW(pairs.add(eye_of(core::Eye::left, 1), core::Anaglyph{}), std::runtime_error);
}

}  // namespace
}  // namespace tessera::render
