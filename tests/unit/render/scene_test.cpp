#include "tessera/render/scene.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace tessera::render {
namespace {

std::string error_of(const std::string& json) {
    try {
        parse_scene(json, "bad.json", ".");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "no error";
}

TEST(SceneTest, ReadsEveryPartOfAScene) {
    const Scene s = parse_scene(R"({
        "name": "all", "background": [0.1, 0.2, 0.3],
        "effects": ["lighting", "transparency", "anti_aliasing"],
        "lights": [{"kind": "scene", "position": [1, 2, 3], "intensity": 0.5}],
        "cameras": [{"name": "near", "position": [0, 0, 1.5]}],
        "meshes": [{"shape": "wave", "triangles": 1000, "opacity": 0.5}],
        "volumes": [{"dimensions": [8, 9, 10], "sample_distance": 2, "labels": true,
                     "transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 1]]}}]
    })",
                                "all.json", ".");
    EXPECT_EQ(s.name, "all");
    EXPECT_EQ(s.background, (Color{0.1, 0.2, 0.3}));
    EXPECT_TRUE(s.effects.has(Effect::anti_aliasing));
    EXPECT_FALSE(s.effects.has(Effect::volume_shading));
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.lights[0].kind, Light::Kind::scene);
    EXPECT_EQ(s.camera("near").position.z, 1.5);
    EXPECT_EQ(s.meshes[0].shape, Mesh::Shape::wave);
    EXPECT_EQ(s.volumes[0].dimensions, (std::array<int, 3>{8, 9, 10}));
    EXPECT_TRUE(s.volumes[0].labels);
    EXPECT_FALSE(s.opaque());
}

TEST(SceneTest, DefaultsToOpaqueWithCameraPresets) {
    const Scene s = parse_scene(R"({"meshes": [{}]})", "plain.json", ".");
    EXPECT_EQ(s.name, "plain");
    EXPECT_TRUE(s.opaque());
    EXPECT_TRUE(s.effects.empty());
    EXPECT_EQ(s.cameras.front().name, "front");
    EXPECT_NO_THROW(s.camera("iso"));
    try {
        s.camera("overhead");
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("it has front, side, top, iso"), std::string::npos);
    }
}

TEST(SceneTest, ErrorsNameTheFileTheFieldAndWhatWasExpected) {
    EXPECT_EQ(error_of(R"({"meshes": [{"triangles": -3}]})"),
              "bad.json: meshes[0].triangles: expected a positive integer, got -3");
    EXPECT_EQ(error_of(R"({"meshes": [{"shape": "cube"}]})"),
              "bad.json: meshes[0].shape: expected one of sphere wave, got \"cube\"");
    EXPECT_EQ(error_of(R"({"background": [0, 0], "meshes": [{}]})"),
              "bad.json: background: expected an array of 3 numbers, got [0,0]");
    EXPECT_EQ(error_of(R"({"meshes": [{"opacity": 0.5}]})"),
              "bad.json: meshes[0].opacity: expected 1 unless \"effects\" lists "
              "\"transparency\", got 0.5");
    EXPECT_EQ(error_of(R"({"effects": ["shade"], "meshes": [{}]})"),
              "bad.json: effects[0]: expected one of lighting transparency volume_shading "
              "anti_aliasing shadows ambient_occlusion fxaa, got \"shade\"");
    EXPECT_EQ(error_of(R"({"volumes": [{"dimensions": [8, 8, 8]}]})"),
              "bad.json: volumes[0].transfer_function: expected a transfer function, got "
              "{\"dimensions\":[8,8,8]}");
    EXPECT_EQ(error_of(R"({})"), "bad.json: meshes: expected at least one mesh or volume, got {}");
    EXPECT_NE(error_of("{ not json").find("bad.json: not JSON"), std::string::npos);
}

TEST(SceneEffectsTest, ANameTakesTheDefaultsAndAnObjectSetsParameters) {
    const Scene s = parse_scene(R"({"effects": [
        "lighting", {"name": "shadows", "map_size": 2048},
        {"name": "ambient_occlusion", "radius": 0.1, "kernel_size": 64, "bias": 0.02, "blur": true},
        {"name": "anti_aliasing", "samples": 8}, "fxaa"],
        "lights": [{"kind": "scene"}], "meshes": [{}]})",
                                "fx.json", ".");
    EXPECT_TRUE(s.effects.has(Effect::shadows));
    EXPECT_TRUE(s.effects.has(Effect::fxaa));
    EXPECT_FALSE(s.effects.has(Effect::transparency));
    EXPECT_EQ(s.effect.shadows.map_size, 2048);
    EXPECT_EQ(s.effect.ambient_occlusion.radius, 0.1);
    EXPECT_EQ(s.effect.ambient_occlusion.kernel_size, 64);
    EXPECT_EQ(s.effect.ambient_occlusion.bias, 0.02);
    EXPECT_TRUE(s.effect.ambient_occlusion.blur);
    EXPECT_EQ(s.effect.anti_aliasing.samples, 8);
    EXPECT_EQ(s.effect.fxaa.endpoint_search_iterations, 12);

    const Scene t = parse_scene(
        R"({"effects": [{"name": "transparency", "peels": 8, "occlusion_ratio": 0.1}],
            "meshes": [{"opacity": 0.5}]})",
        "fx.json", ".");
    EXPECT_EQ(t.effect.transparency.peels, 8);
    EXPECT_EQ(t.effect.transparency.occlusion_ratio, 0.1);
}

TEST(SceneEffectsTest, AParameterOutOfRangeOrUnknownIsAnError) {
    EXPECT_EQ(error_of(R"({"effects": [{"name": "anti_aliasing", "samples": 3}], "meshes": [{}]})"),
              "bad.json: effects[0].samples: expected 2, 4 or 8, got 3");
    EXPECT_EQ(error_of(R"({"effects": [{"name": "fxaa", "strength": 1}], "meshes": [{}]})"),
              "bad.json: effects[0].strength: unknown field; expected one of name "
              "relative_contrast_threshold hard_contrast_threshold subpixel_blend_limit "
              "subpixel_contrast_threshold endpoint_search_iterations, got 1");
    EXPECT_EQ(error_of(R"({"effects": [{"map_size": 512}], "meshes": [{}]})"),
              "bad.json: effects[0].name: expected the effect's name, got {\"map_size\":512}");
    EXPECT_EQ(error_of(R"({"effects": ["lighting", {"name": "lighting"}], "meshes": [{}]})"),
              "bad.json: effects[1].name: expected each effect once, got \"lighting\"");
    EXPECT_EQ(error_of(R"({"effects": [3], "meshes": [{}]})"),
              "bad.json: effects[0]: expected an effect's name or an object with its \"name\", "
              "got 3");
    EXPECT_EQ(
        error_of(
            R"({"effects": [{"name": "ambient_occlusion", "kernel_size": 1.5}], "meshes": [{}]})"),
        "bad.json: effects[0].kernel_size: expected an integer in [1, 1000], got 1.5");
}

TEST(SceneEffectsTest, ShadowsNeedLightingASceneLightAndOpaqueMeshes) {
    EXPECT_EQ(error_of(R"({"effects": ["shadows"], "lights": [{"kind": "scene"}],
                           "meshes": [{}]})"),
              "bad.json: effects: expected \"lighting\" with \"shadows\": shadows are where a "
              "light does not reach, and an unlit scene has no light, got [\"shadows\"]");
    EXPECT_EQ(error_of(R"({"effects": ["lighting", "shadows"], "meshes": [{}]})"),
              "bad.json: lights: expected a light of kind \"scene\" for \"shadows\": a "
              "headlight casts every shadow straight behind what it lights, out of view, got []");
    EXPECT_EQ(error_of(R"({"effects": ["lighting", "shadows", "transparency"],
                           "lights": [{"kind": "scene"}], "meshes": [{"opacity": 0.5}]})"),
              "bad.json: effects: expected an opaque scene for \"shadows\": shadow maps are drawn "
              "for opaque meshes, and this scene has translucent meshes, got "
              "[\"lighting\",\"shadows\",\"transparency\"]");
}

TEST(SceneEffectsTest, AmbientOcclusionNeedsAnOpaqueScene) {
    EXPECT_EQ(error_of(R"({"effects": ["ambient_occlusion"], "volumes": [{"dimensions": [8, 8, 8],
                           "transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 1]]}}]})"),
              "bad.json: effects: expected an opaque scene for \"ambient_occlusion\": it darkens "
              "surfaces by the depth of opaque ones near them, and this scene has volumes, got "
              "[\"ambient_occlusion\"]");
}

TEST(SceneEffectsTest, EveryEffectHasOneName) {
    for (const Effect e :
         {Effect::lighting, Effect::transparency, Effect::volume_shading, Effect::anti_aliasing,
          Effect::shadows, Effect::ambient_occlusion, Effect::fxaa}) {
        // Shadows need lighting beside them.
        const std::string lighting = e == Effect::shadows ? R"("lighting", )" : "";
        const std::string json = R"({"effects": [)" + lighting + "\"" +
                                 std::string(effect_name(e)) +
                                 R"("], "lights": [{"kind": "scene"}], "meshes": [{}]})";
        EXPECT_TRUE(parse_scene(json, "fx.json", ".").effects.has(e)) << effect_name(e);
    }
}

TEST(SceneTest, AnUnknownFieldIsAnErrorNotADefault) {
    EXPECT_EQ(error_of(R"({"meshes": [{"colour": [1, 0, 0]}]})"),
              "bad.json: meshes[0].colour: unknown field; expected one of file shape triangles "
              "color opacity, got [1,0,0]");
}

TEST(SceneTest, AMissingDataFileNamesThePlacesSearched) {
    const std::string e = error_of(R"({"meshes": [{"file": "nowhere/missing.ply"}]})");
    EXPECT_NE(e.find("bad.json: meshes[0].file: no file nowhere/missing.ply; searched"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("deploy/fetch-data.sh"), std::string::npos);
}

TEST(SceneTest, RelativeFilesResolveBesideTheScene) {
    const auto dir = std::filesystem::temp_directory_path() / "tessera_scene_test";
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "mesh.stl") << "solid x\nendsolid x\n";
    const Scene s = parse_scene(R"({"meshes": [{"file": "mesh.stl"}]})", "s.json", dir);
    EXPECT_EQ(s.meshes[0].file, dir / "mesh.stl");
    std::filesystem::remove_all(dir);
}

// A scene names files only inside its data folders: a path out of them is
// refused with one message whether or not its target exists, so that
// errors cannot tell what lies on the host.
class SceneFilesTest : public ::testing::Test {
protected:
    void SetUp() override {
        // Folders of its own per test and process: ctest runs this
        // fixture's tests at once, each creating and removing them.
        root_ = std::filesystem::temp_directory_path() /
                ("tessera_scene_files_" +
                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
                 "_" + std::to_string(getpid()));
        dir_ = root_ / "data";
        outside_ = root_ / "outside";
        std::filesystem::remove_all(root_);
        std::filesystem::create_directories(dir_);
        std::filesystem::create_directories(outside_);
        std::ofstream(outside_ / "secret.raw") << std::string(64, 'x');
        std::filesystem::create_symlink(outside_ / "secret.raw", dir_ / "link.raw");
        std::filesystem::create_symlink(outside_ / "absent.raw", dir_ / "dangling.raw");
    }
    void TearDown() override { std::filesystem::remove_all(root_); }

    std::string error_of(const std::string& file) const {
        const std::string json = R"({"volumes": [{"file": ")" + file +
                                 R"(", "raw": {"dimensions": [4, 4, 4]},
                                 "transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 1]]}}]})";
        try {
            parse_scene(json, "s.json", dir_);
        } catch (const SceneError& e) {
            return e.what();
        }
        return "no error";
    }

    // The message with the name as given taken out: what a prober compares.
    std::string refusal_of(const std::string& file) const {
        std::string e = error_of(file);
        for (auto at = e.find(file); at != std::string::npos; at = e.find(file)) {
            e.erase(at, file.size());
        }
        return e;
    }

    std::filesystem::path root_, dir_, outside_;
};

TEST_F(SceneFilesTest, AnAbsolutePathOutsideIsRefusedAlikeWhetherOrNotItExists) {
    const std::string there = (outside_ / "secret.raw").string();
    const std::string absent = (outside_ / "absent.raw").string();
    EXPECT_NE(error_of(there).find("expected a file in the data folders"), std::string::npos)
        << error_of(there);
    EXPECT_EQ(refusal_of(there), refusal_of(absent));
    EXPECT_EQ(refusal_of("/etc/passwd"), refusal_of("/etc/no-such-file"));
}

TEST_F(SceneFilesTest, DotDotOutIsRefusedAlikeWhetherOrNotItExists) {
    const std::string up = "../outside/";
    EXPECT_NE(error_of(up + "secret.raw").find("expected a file in the data folders"),
              std::string::npos);
    EXPECT_EQ(refusal_of(up + "secret.raw"), refusal_of(up + "absent.raw"));
    EXPECT_EQ(refusal_of("../../../../../../etc/passwd"),
              refusal_of("../../../../../../etc/no-such-file"));
}

TEST_F(SceneFilesTest, ASymlinkOutIsRefusedAlikeWhetherOrNotItsTargetExists) {
    const std::string link = (dir_ / "link.raw").string();
    EXPECT_NE(error_of(link).find("no file"), std::string::npos) << error_of(link);
    EXPECT_EQ(refusal_of(link), refusal_of((dir_ / "dangling.raw").string()));
    // By a relative name, searched in every data folder, the link is no
    // file there; where it leads shows nowhere.
    EXPECT_NE(error_of("link.raw"), "no error");
    EXPECT_EQ(refusal_of("link.raw"), refusal_of("dangling.raw"));
    EXPECT_EQ(error_of("link.raw").find(outside_.string()), std::string::npos);
}

TEST_F(SceneFilesTest, AFileInsideResolvesWithItsLinksFollowed) {
    std::ofstream(dir_ / "inside.raw") << std::string(64, 'x');
    std::filesystem::create_directories(dir_ / "sub");
    EXPECT_EQ(error_of("inside.raw"), "no error");
    EXPECT_EQ(error_of("sub/../inside.raw"), "no error");
    EXPECT_EQ(error_of((dir_ / "inside.raw").string()), "no error");
}

TEST(SceneLimitsTest, RefusesWorkBeyondTheBoundsBeforeAnyFileIsRead) {
    // 4096^3 voxels: 64 GiB as uint8.
    EXPECT_NE(error_of(R"({"volumes": [{"dimensions": [4096, 4096, 4096],
                       "transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 1]]}}]})")
                  .find("volumes[0].dimensions: expected at most 268435456 voxels"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"meshes": [{"triangles": 50000001}]})")
                  .find("meshes[0].triangles: expected at most 50000000"),
              std::string::npos);
    std::string many = R"({"meshes": [)";
    for (int i = 0; i < 257; ++i) many += std::string(i ? "," : "") + "{}";
    many += "]}";
    EXPECT_NE(error_of(many).find("meshes: expected at most 256 items, got 257"), std::string::npos)
        << error_of(many);
}

TEST(SceneLimitsTest, DeeplyNestedJsonIsRefusedWithoutACrash) {
    const std::string deep = R"({"meshes": )" + std::string(200000, '[');
    EXPECT_NE(error_of(deep).find("JSON nested deeper than 64"), std::string::npos);
}

TEST(SceneLimitsTest, ErrorsShowAnOversizedValueShortened) {
    std::string big = R"({"background": [)";
    for (int i = 0; i < 100000; ++i) big += "1,";
    big += "1]}";
    const std::string e = error_of(big);
    EXPECT_LT(e.size(), 600u) << e.size();
    EXPECT_NE(e.find("bytes)"), std::string::npos);
}

TEST(SceneTest, EveryShippedSceneFileParses) {
    const std::filesystem::path scenes =
        std::filesystem::path(TESSERA_SOURCE_DIR) / "configs/scenes";
    int parsed = 0;
    for (const auto& entry : std::filesystem::directory_iterator(scenes)) {
        if (entry.path().extension() != ".json") continue;
        try {
            load_scene(entry.path());
            ++parsed;
        } catch (const SceneError& e) {
            // Only a data set not fetched yet is excused.
            EXPECT_NE(std::string(e.what()).find("run deploy/fetch-data.sh"), std::string::npos)
                << e.what();
        }
    }
    EXPECT_GE(parsed, 3);
}

}  // namespace
}  // namespace tessera::render
