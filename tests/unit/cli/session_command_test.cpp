// The session commands' failures, without a server: each names what went
// wrong and where, and exits 1.
#include "session_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;

// Nothing listens on port 1 of loopback, so a request finds no server.
constexpr const char* nobody = "tcp://127.0.0.1:1";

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

TEST(SubmitCommand, SaysWhenNoServerAnswers) {
    SubmitOptions options;
    options.server = nobody;
    options.config = std::string(TESSERA_SOURCE_DIR) + "/configs/1-window.eqc";
    options.scene = std::string(TESSERA_SOURCE_DIR) + "/configs/scenes/sphere.json";
    options.timeout_ms = 200;
    std::ostringstream out, err;
    EXPECT_EQ(run_submit(options, out, err), 1);
    EXPECT_EQ(err.str(), "tessera: submit: no reply from 'tcp://127.0.0.1:1' within 200 ms\n");
}

TEST(SessionsCommand, SaysWhenNoServerAnswers) {
    SessionsOptions options;
    options.server = nobody;
    options.timeout_ms = 200;
    std::ostringstream out, err;
    EXPECT_EQ(run_sessions(options, out, err), 1);
    EXPECT_EQ(err.str(), "tessera: sessions: no reply from 'tcp://127.0.0.1:1' within 200 ms\n");
}

}  // namespace
}  // namespace tessera::cli
