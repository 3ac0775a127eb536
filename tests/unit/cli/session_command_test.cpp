// The session commands' failures, without a server: each names what went
// wrong and where, and exits 1.
#include "session_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <vector>

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;

// Nothing listens on port 1 of loopback, so a request finds no server.
const ApiServer nobody{"http://127.0.0.1:1", "tsk_some_key"};

TEST(SubmitCommand, NamesAConfigFileThatCannotBeRead) {
    SubmitOptions options;
    options.server = nobody;
    options.config = "/nonexistent/config.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    std::ostringstream out, err;
    EXPECT_EQ(run_submit(options, out, err), 1);
    EXPECT_EQ(err.str(), "tessera: /nonexistent/config.eqc: cannot open the config\n");
    EXPECT_EQ(out.str(), "");
}

TEST(SubmitCommand, RefusesAWindowThatIsNoSize) {
    SubmitOptions options;
    options.server = nobody;
    options.config = std::string(TESSERA_SOURCE_DIR) + "/configs/1-window.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    options.window = "big";
    std::ostringstream out, err;
    EXPECT_EQ(run_submit(options, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr("--window: got \"big\", expected WIDTHxHEIGHT"));
}

TEST(SubmitCommand, RefusesAnInteractiveQualityOfTheWrongLength) {
    SubmitOptions options;
    options.server = nobody;
    options.config = std::string(TESSERA_SOURCE_DIR) + "/configs/1-window.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    for (const std::vector<double>& q : {std::vector<double>{0.5}, {0.5, 0.1, 2, 4}}) {
        options.interactive = q;
        std::ostringstream out, err;
        EXPECT_EQ(run_submit(options, out, err), 1);
        EXPECT_THAT(err.str(), HasSubstr("--interactive: expected RESOLUTION_SCALE,LOD"));
    }
}

TEST(SubmitCommand, SaysWhenNoServerAnswers) {
    SubmitOptions options;
    options.server = nobody;
    options.config = std::string(TESSERA_SOURCE_DIR) + "/configs/1-window.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    options.timeout_ms = 200;
    std::ostringstream out, err;
    EXPECT_EQ(run_submit(options, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr("127.0.0.1:1"));
    EXPECT_EQ(out.str(), "");
}

TEST(SubmitCommand, SpeaksHttpOnlyAndNeedsAKey) {
    SubmitOptions options;
    options.config = std::string(TESSERA_SOURCE_DIR) + "/configs/1-window.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    options.server = {"tcp://127.0.0.1:7000", "tsk_some_key"};
    std::ostringstream out, err;
    EXPECT_EQ(run_submit(options, out, err), 1);
    EXPECT_THAT(err.str(),
                HasSubstr("--url: got \"tcp://127.0.0.1:7000\", expected http://HOST:PORT"));
    options.server = {"http://127.0.0.1:1", ""};
    std::ostringstream out2, err2;
    EXPECT_EQ(run_submit(options, out2, err2), 1);
    EXPECT_THAT(err2.str(), HasSubstr("--api-key: none given"));
}

TEST(SessionsCommand, SaysWhenNoServerAnswers) {
    SessionsOptions options;
    options.server = nobody;
    options.timeout_ms = 200;
    std::ostringstream out, err;
    EXPECT_EQ(run_sessions(options, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr("127.0.0.1:1"));
}

}  // namespace
}  // namespace tessera::cli
