// `tessera view`'s failures before any window: a bad URL, no key, no
// server. Each is one line naming what is wrong, and exit code 1.
#include "view_command.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;

ViewOptions view_of(std::string url, std::string api_key) {
    ViewOptions options;
    options.url = std::move(url);
    options.api_key = std::move(api_key);
    return options;
}

TEST(ViewCommand, RefusesAUrlThatNamesNoSession) {
    const ViewOptions options = view_of("http://127.0.0.1:1/v1/nodes", "k");
    std::ostringstream out, err;
    EXPECT_EQ(run_view(options, out, err), 1);
    EXPECT_EQ(err.str(),
              "tessera: SESSION_URL: got \"http://127.0.0.1:1/v1/nodes\": not a session's URL, "
              "expected http://HOST:PORT/v1/sessions/ID\n");
}

TEST(ViewCommand, AsksForAKey) {
    const ViewOptions options = view_of("http://127.0.0.1:1/v1/sessions/s1", "");
    std::ostringstream out, err;
    EXPECT_EQ(run_view(options, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr("--api-key: the session's stream needs one"));
}

TEST(ViewCommand, SaysWhenNoServerListens) {
    // Nothing listens on port 1 of loopback.
    ViewOptions options = view_of("http://127.0.0.1:1/v1/sessions/s1", "k");
    options.timeout_ms = 2000;
    std::ostringstream out, err;
    EXPECT_EQ(run_view(options, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr("tessera: view: cannot connect to http://127.0.0.1:1: "));
    EXPECT_EQ(out.str(), "");
}

}  // namespace
}  // namespace tessera::cli
