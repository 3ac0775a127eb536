#include "tessera/render/scene.hpp"

#include <gtest/gtest.h>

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
    EXPECT_EQ(error_of(R"({"effects": ["shadows"], "meshes": [{}]})"),
              "bad.json: effects[0]: expected one of lighting transparency volume_shading "
              "anti_aliasing, got \"shadows\"");
    EXPECT_EQ(error_of(R"({"volumes": [{"dimensions": [8, 8, 8]}]})"),
              "bad.json: volumes[0].transfer_function: expected a transfer function, got "
              "{\"dimensions\":[8,8,8]}");
    EXPECT_EQ(error_of(R"({})"), "bad.json: meshes: expected at least one mesh or volume, got {}");
    EXPECT_NE(error_of("{ not json").find("bad.json: not JSON"), std::string::npos);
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
