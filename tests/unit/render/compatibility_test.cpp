// The compatibility table: a config that renders, one that names what the
// planner does not do yet, one that is wrong, each with its outcome and
// its reason, and the page that counts them.
#include "tessera/render/compatibility.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace tessera::render {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path source = TESSERA_SOURCE_DIR;

class CompatibilityTest : public ::testing::Test {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() /
                  ("tessera-compatibility-" +
                   std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
        fs::remove_all(folder_);
        fs::create_directories(folder_);
        fs::copy_file(source / "configs" / "DPlex-2.eqc", folder_ / "a-dplex.eqc");
        write("b-pixel.eqc", R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 64 48 ] channel { name "c1" } }
                   window { viewport [ 0 0 64 48 ] channel { name "c2" } } } }
  compound { channel "c1"
    compound { channel "c2" pixel [ 0 0 2 1 ] outputframe {} }
    inputframe { name "frame.c2" } } } })");
        write("c-typo.eqc", "#Equalizer 1.1 ascii\nserver { config { compund { } } }\n");
        write("notes.txt", "not a config");
    }
    void TearDown() override { fs::remove_all(folder_); }

    void write(const std::string& name, const std::string& text) {
        std::ofstream(folder_ / name, std::ios::binary) << text;
    }

    fs::path folder_;
};

TEST_F(CompatibilityTest, EachConfigGetsItsOutcomeAndItsReason) {
    const auto rows = check_compatibility(folder_, source / "configs/scenes/sphere.json");
    ASSERT_EQ(rows.size(), 3u) << "the .eqc files only";
    EXPECT_EQ(rows[0].config, "a-dplex.eqc");
    EXPECT_EQ(rows[0].outcome, CompatibilityRow::Outcome::rendered);
    EXPECT_EQ(rows[0].draws, 1) << "frame 0: one node's turn";
    EXPECT_EQ(rows[0].destinations, 1);
    EXPECT_EQ(rows[1].outcome, CompatibilityRow::Outcome::unsupported);
    EXPECT_THAT(rows[1].reason, HasSubstr("b-pixel.eqc:6:"));
    EXPECT_THAT(rows[1].reason, HasSubstr("unsupported: pixel"));
    EXPECT_EQ(rows[2].outcome, CompatibilityRow::Outcome::refused);
    EXPECT_THAT(rows[2].reason, HasSubstr("c-typo.eqc:2:"));

    const std::string page = compatibility_markdown(rows, "tessera-worker compatibility x");
    EXPECT_THAT(page, HasSubstr("    tessera-worker compatibility x"));
    EXPECT_THAT(page, HasSubstr("3 configs: 1 rendered, 1 name what the planner does not do "
                                "yet (unsupported), 1 refused"));
    EXPECT_THAT(page, HasSubstr("| a-dplex.eqc | 1 | 1 | rendered |  |"));
    EXPECT_THAT(page, HasSubstr("| b-pixel.eqc |  |  | unsupported | b-pixel.eqc:6:"));
}

TEST_F(CompatibilityTest, AFolderThatIsNotThereIsAnError) {
    EXPECT_THROW(check_compatibility(folder_ / "missing", source / "configs/scenes/sphere.json"),
                 std::runtime_error);
}

}  // namespace
}  // namespace tessera::render
