#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tessera/server/field_error.hpp"
#include "tessera/server/session.hpp"

namespace tessera::server {
namespace {

using ::testing::HasSubstr;

std::string text_of(const std::string& relative) {
    std::ifstream in(std::string(TESSERA_SOURCE_DIR) + "/configs/" + relative);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_FALSE(text.str().empty()) << relative;
    return text.str();
}

v1::OpenSession request_of(const std::string& config, const std::string& scene) {
    v1::OpenSession request;
    request.set_config_name(config);
    request.set_config_text(text_of(config));
    request.set_scene_json(scene);
    request.set_width(64);
    request.set_height(48);
    return request;
}

// A small volume of its own, so that the test reads no data file.
const std::string volume = R"({"volumes":[{"dimensions":[4,4,4],
    "transfer_function":{"color":[[0,1,1,1]],"opacity":[[0,0.5]]}}]})";
const std::string translucent_mesh =
    R"({"effects":["transparency"],"meshes":[{"shape":"sphere","opacity":0.5}]})";
const std::string opaque_mesh = R"({"meshes":[{"shape":"sphere"}]})";

TEST(SessionSetup, DepthCompositedSlabsOfAVolumeAreRefusedNamingWhy) {
    try {
        (void)make_setup(request_of("DB-3-ds.eqc", volume), 16384, 8);
        ADD_FAILURE() << "a depth-composited DB config of a volume scene was accepted";
    } catch (const FieldError& e) {
        EXPECT_EQ(e.field(), "config");
        EXPECT_THAT(e.what(), HasSubstr("by depth, which keeps the nearest slab's pixels"));
        EXPECT_THAT(e.what(), HasSubstr("a scene with volumes"));
        EXPECT_THAT(e.what(), HasSubstr("buffer [ COLOR ]"));
    }
    try {
        (void)make_setup(request_of("DB-2-ds.eqc", translucent_mesh), 16384, 8);
        ADD_FAILURE() << "a depth-composited DB config of translucent meshes was accepted";
    } catch (const FieldError& e) {
        EXPECT_THAT(e.what(), HasSubstr("a scene with translucent meshes"));
    }
}

TEST(SessionSetup, AlphaCompositedSlabsAndOpaqueScenesAreAccepted) {
    EXPECT_NO_THROW((void)make_setup(request_of("volume-DB-alpha.eqc", volume), 16384, 8));
    EXPECT_NO_THROW((void)make_setup(request_of("DB-3-ds.eqc", opaque_mesh), 16384, 8));
    // No sort-last compound, nothing to drop.
    EXPECT_NO_THROW((void)make_setup(request_of("2D-2.eqc", volume), 16384, 8));
    EXPECT_NO_THROW((void)make_setup(request_of("1-window.eqc", translucent_mesh), 16384, 8));
}

// A range of a mesh is a run of its triangles, anywhere in depth: blending
// ranges back to front cannot give the whole scene's picture.
TEST(SessionSetup, RangesOfTranslucentMeshesAreRefusedNamingWhy) {
    try {
        (void)make_setup(request_of("volume-DB-alpha.eqc", translucent_mesh), 16384, 8);
        ADD_FAILURE() << "alpha-composited ranges of translucent meshes were accepted";
    } catch (const FieldError& e) {
        EXPECT_EQ(e.field(), "config");
        EXPECT_THAT(e.what(), HasSubstr("of a scene with translucent meshes, whose ranges "
                                        "interleave in depth"));
        EXPECT_THAT(e.what(), HasSubstr("the range [0 0.333"));
    }
    // Tiles draw every triangle.
    EXPECT_NO_THROW((void)make_setup(request_of("2D-2.eqc", translucent_mesh), 16384, 8));
}

// Blended slabs draw into float color planes, which VTK's multisample
// resolve would round to 8 bits again; FXAA filters the composited frame.
TEST(SessionSetup, MultisampledSlabsThatBlendAreRefusedNamingTheRemedy) {
    std::string multisampled = volume;
    multisampled.insert(1, R"("effects": ["anti_aliasing"], )");
    try {
        (void)make_setup(request_of("volume-DB-alpha.eqc", multisampled), 16384, 8);
        ADD_FAILURE() << "multisampled float planes were accepted";
    } catch (const FieldError& e) {
        EXPECT_THAT(e.what(), HasSubstr("rgba16f color planes"));
        EXPECT_THAT(e.what(), HasSubstr("\"anti_aliasing\" (4 samples)"));
        EXPECT_THAT(e.what(), HasSubstr("use \"fxaa\""));
    }
    EXPECT_NO_THROW((void)make_setup(request_of("2D-2.eqc", multisampled), 16384, 8));
}

std::string lit_mesh_with(const std::string& effect) {
    return R"({"effects":["lighting",")" + effect + R"("],"lights":[{"kind":"scene"}],
        "meshes":[{"shape":"sphere"}]})";
}

// Every effect is exact under every compound: ambient occlusion and FXAA
// work on the composited frame, and every part bakes its shadow maps from
// the whole scene. A scene with ambient occlusion has its frames read back
// with depth, tiles included, for the occlusion to read.
TEST(SessionSetup, EveryEffectRunsUnderEveryCompound) {
    for (const char* config : {"1-window.eqc", "eye.eqc", "2D-2.eqc", "DB-3-ds.eqc"}) {
        for (const char* effect : {"shadows", "ambient_occlusion", "fxaa", "anti_aliasing"}) {
            EXPECT_NO_THROW((void)make_setup(request_of(config, lit_mesh_with(effect)), 16384, 8))
                << effect << " on " << config;
        }
    }
    EXPECT_TRUE(make_setup(request_of("2D-2.eqc", lit_mesh_with("ambient_occlusion")), 16384, 8)
                    .destination_depth);
    EXPECT_FALSE(
        make_setup(request_of("2D-2.eqc", lit_mesh_with("fxaa")), 16384, 8).destination_depth);
}

TEST(SessionSetup, InteractiveKnobsOutsideTheirBoundsAreRefusedByField) {
    const std::vector<std::pair<std::string, std::function<void(v1::InteractiveQuality&)>>> bad{
        {"interactive.resolution_scale", [](auto& q) { q.set_resolution_scale(0.05); }},
        {"interactive.resolution_scale", [](auto& q) { q.set_resolution_scale(1.5); }},
        {"interactive.resolution_scale",
         [](auto& q) { q.set_resolution_scale(std::numeric_limits<double>::quiet_NaN()); }},
        {"interactive.lod", [](auto& q) { q.set_lod(-0.5); }},
        {"interactive.lod", [](auto& q) { q.set_lod(2); }},
        {"interactive.sample_distance_scale", [](auto& q) { q.set_sample_distance_scale(0.5); }},
        {"interactive.sample_distance_scale", [](auto& q) { q.set_sample_distance_scale(17); }},
        {"interactive.still_after_ms", [](auto& q) { q.set_still_after_ms(10001); }},
    };
    for (const auto& [field, set] : bad) {
        v1::OpenSession request = request_of("DB-3-ds.eqc", opaque_mesh);
        set(*request.mutable_interactive());
        try {
            (void)make_setup(request, 16384, 8);
            ADD_FAILURE() << field << " accepted";
        } catch (const FieldError& e) {
            EXPECT_EQ(e.field(), field) << e.what();
        }
    }
}

TEST(SessionSetup, InteractiveDefaultsAreFullQualityAndARestOf300Ms) {
    v1::OpenSession request = request_of("DB-3-ds.eqc", opaque_mesh);
    request.mutable_interactive();
    const SessionSetup plain = make_setup(request, 16384, 8);
    EXPECT_EQ(plain.resolution_scale, 1);
    EXPECT_EQ(plain.rest, std::chrono::milliseconds(300));
    request.mutable_interactive()->set_resolution_scale(0.25);
    request.mutable_interactive()->set_still_after_ms(50);
    const SessionSetup set = make_setup(request, 16384, 8);
    EXPECT_EQ(set.resolution_scale, 0.25);
    EXPECT_EQ(set.rest, std::chrono::milliseconds(50));
}

}  // namespace
}  // namespace tessera::server
