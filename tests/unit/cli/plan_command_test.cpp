#include "plan_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "equalizer_corpus.hpp"

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string configs = std::string(TESSERA_SOURCE_DIR) + "/configs/";

struct Outcome {
    int code;
    std::string out;
    std::string err;
};

Outcome plan(PlanOptions options) {
    std::ostringstream out, err;
    const int code = run_plan(options, out, err);
    return {code, out.str(), err.str()};
}

std::string write_temp(const std::string& name, const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path) << text;
    return path.string();
}

TEST(PlanCommand, ParsesWindowSizes) {
    EXPECT_EQ(parse_window_size("1280x1024"), (core::PixelViewport{0, 0, 1280, 1024}));
    EXPECT_EQ(parse_window_size("1x1"), (core::PixelViewport{0, 0, 1, 1}));
    for (const char* bad : {"", "1280", "x1024", "1280x", "0x10", "-5x10", "12x10x3", "axb"}) {
        EXPECT_EQ(parse_window_size(bad), std::nullopt) << bad;
    }
}

TEST(PlanCommand, JsonHasTheDocumentedShape) {
    const Outcome run = plan({configs + "2D-2.eqc", 3, core::PixelViewport{0, 0, 640, 480}, true});
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const auto json = nlohmann::json::parse(run.out);
    EXPECT_EQ(json.at("frame"), 3);
    ASSERT_FALSE(json.at("channels").empty());
    for (const auto& channel : json.at("channels")) {
        for (const char* key : {"channel", "node", "pipe", "window", "tasks"}) {
            EXPECT_TRUE(channel.contains(key)) << key;
        }
        for (const auto& task : channel.at("tasks")) {
            EXPECT_THAT(task.at("task").get<std::string>(),
                        ::testing::AnyOf("clear", "draw", "readback", "assemble"));
            EXPECT_EQ(task.at("pixel_viewport").size(), 4u);
            EXPECT_EQ(task.at("destination_viewport").size(), 4u);
            EXPECT_EQ(task.at("frustum").size(), 6u);
            EXPECT_EQ(task.at("range").size(), 2u);
            EXPECT_TRUE(task.contains("eye"));
        }
    }
}

TEST(PlanCommand, TextIsTheDefault) {
    const Outcome run =
        plan({configs + "DB-3-ds.eqc", 0, core::PixelViewport{0, 0, 1280, 1024}, false});
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_THAT(run.out, StartsWith("frame 0\n"));
    EXPECT_THAT(run.out, HasSubstr("assemble"));
}

TEST(PlanCommand, BadConfigExitsNonZeroWithTheFaultsPlace) {
    const std::string path = write_temp("tessera-plan-bad.eqc", R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { channel { name "channel1" } } } }
  compound { channel "chanel1" }
} }
)");
    const Outcome run = plan({path, 0, std::nullopt, false});
    EXPECT_EQ(run.code, 1);
    EXPECT_EQ(run.out, "");
    EXPECT_THAT(run.err, StartsWith(path + ":4:22: unknown channel \"chanel1\""));
}

TEST(PlanCommand, SyntaxErrorNamesLineAndColumn) {
    const std::string path = write_temp("tessera-plan-syntax.eqc",
                                        "server { config { compound { vewport [ 0 0 1 1 ] } } }\n");
    const Outcome run = plan({path, 0, std::nullopt, false});
    EXPECT_EQ(run.code, 1);
    EXPECT_THAT(run.err, StartsWith(path + ":1:30: "));
}

TEST(PlanCommand, UnsupportedAttributeIsRefusedByName) {
    const std::string config = (support::equalizer_corpus() / "3-window.PIXEL.eqc").string();
    if (!std::filesystem::exists(config)) GTEST_SKIP() << "no corpus config at " << config;
    const Outcome run = plan({config, 0, std::nullopt, false});
    EXPECT_EQ(run.code, 1);
    EXPECT_THAT(run.err, HasSubstr(": unsupported: pixel"));
}

TEST(PlanCommand, MissingFileSaysSo) {
    const Outcome run = plan({"/nonexistent/config.eqc", 0, std::nullopt, false});
    EXPECT_EQ(run.code, 1);
    EXPECT_EQ(run.err, "/nonexistent/config.eqc: cannot open the config file\n");
}

}  // namespace
}  // namespace tessera::cli
