#include "tessera/render/scene_data.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tessera/render/scene.hpp"

namespace tessera::render {
namespace {

namespace fs = std::filesystem;

class SceneDataTest : public testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("tessera_scene_data_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    Scene scene(const std::string& json) { return parse_scene(json, "test.json", dir_); }
    fs::path dir_;
};

TEST_F(SceneDataTest, ProceduralMeshesHaveAboutTheTrianglesAsked) {
    for (long long n : {1000LL, 100000LL}) {
        const SceneData sphere(
            scene(R"({"meshes": [{"shape": "sphere", "triangles": )" + std::to_string(n) + "}]}"));
        EXPECT_NEAR(double(sphere.triangles()), double(n), 0.05 * double(n));
        const SceneData wave(
            scene(R"({"meshes": [{"shape": "wave", "triangles": )" + std::to_string(n) + "}]}"));
        EXPECT_NEAR(double(wave.triangles()), double(n), 0.05 * double(n));
    }
}

TEST_F(SceneDataTest, ReadsOffMeshes) {
    std::ofstream(dir_ / "quad.off")
        << "OFF\n# a square\n4 1 0\n0 0 0\n2 0 0\n2 2 0\n0 2 0\n4 0 1 2 3\n";
    const SceneData data(scene(R"({"meshes": [{"file": "quad.off"}]})"));
    EXPECT_EQ(data.triangles(), 2u);
}

TEST_F(SceneDataTest, ABrokenOffFileNamesTheFace) {
    std::ofstream(dir_ / "bad.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
    try {
        SceneData data(scene(R"({"meshes": [{"file": "bad.off"}]})"));
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.off: face 0: vertex index out of range"),
                  std::string::npos)
            << e.what();
    }
}

TEST_F(SceneDataTest, ReadsRawVolumesWithTheirHeader) {
    std::vector<unsigned char> voxels(4 * 5 * 6, 7);
    std::ofstream(dir_ / "v.raw", std::ios::binary)
        .write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size()));
    const char* tf =
        R"("transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [255, 1]]})";
    const SceneData data(
        scene(std::string(R"({"volumes": [{"file": "v.raw", "raw": {"dimensions": [4, 5, 6]}, )") +
              tf + "}]}"));
    EXPECT_EQ(data.voxels(), 120u);
    try {
        SceneData(scene(
            std::string(R"({"volumes": [{"file": "v.raw", "raw": {"dimensions": [40, 5, 6]}, )") +
            tf + "}]}"));
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find(
                      "raw volume too small, got 120 bytes but the header needs 1200"),
                  std::string::npos)
            << e.what();
    }
}

TEST_F(SceneDataTest, AnUnknownFormatIsNamed) {
    std::ofstream(dir_ / "mesh.xyz") << "1 2 3\n";
    try {
        SceneData(scene(R"({"meshes": [{"file": "mesh.xyz"}]})"));
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("unknown mesh format"), std::string::npos);
    }
}

// The shipped data sets, when deploy/fetch-data.sh has fetched them.
void expect_shipped(const char* file, std::size_t triangles, std::size_t voxels) {
    Scene s;
    try {
        s = load_scene(fs::path(TESSERA_SOURCE_DIR) / "configs/scenes" / file);
    } catch (const SceneError& e) {
        GTEST_SKIP() << "data not fetched (" << e.what() << ")";
    }
    const SceneData data(std::move(s));
    EXPECT_EQ(data.triangles(), triangles);
    EXPECT_EQ(data.voxels(), voxels);
}

TEST(ShippedSceneTest, TheDragonHasItsTriangles) { expect_shipped("dragon.json", 871414, 0); }
TEST(ShippedSceneTest, TheHeadIsTheColin27Volume) {
    expect_shipped("head.json", 0, 181u * 217u * 181u);
}
TEST(ShippedSceneTest, TheFrogIsItsLabelVolume) {
    expect_shipped("frog.json", 0, 500u * 470u * 136u);
}

}  // namespace
}  // namespace tessera::render
