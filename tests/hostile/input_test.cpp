// Malformed and oversized input, before and after authentication, and
// escapes from the data folders: each refused with the field named and
// nothing of the host shown.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <string>

#include "hostile.hpp"

namespace tessera::hostile {
namespace {

TEST_F(Hostile, DeepJsonBeforeAuthenticationIsRefusedUnparsed) {
    const std::string body = R"({"id":)" + nested(200000);
    auto stranger = client("tsk_not_a_key");
    const auto refused = stranger->send("POST", "/tessera.v1.Sessions/GetSession", body);
    EXPECT_EQ(refused.status, 401) << refused.body;
    EXPECT_EQ(code_of(refused), "unauthenticated");
    // Nothing of the body shows: an unknown caller learns nothing of it.
    EXPECT_THAT(message_of(refused), Not(HasSubstr("nested")));
    auto alpha = client(alpha_key_);
    const auto deep = alpha->send("POST", "/tessera.v1.Sessions/GetSession", body);
    EXPECT_EQ(deep.status, 400) << deep.body;
    EXPECT_THAT(message_of(deep), HasSubstr("body: JSON nested deeper than 64"));
}

TEST_F(Hostile, DeepJsonInAnInlineSceneIsRefused) {
    auto alpha = client(alpha_key_);
    const auto refused = open_inline(*alpha, R"({"meshes":)" + nested(200000));
    EXPECT_EQ(refused.status, 400) << refused.body;
    EXPECT_THAT(message_of(refused), HasSubstr("JSON nested deeper than 64"));
}

// Every path out of the data folders gets one answer, whether or not its
// target exists: the error is no oracle for the host's files.
TEST_F(Hostile, SceneFilesOutsideTheDataFoldersAreRefusedAlike) {
    auto alpha = client(alpha_key_);
    const auto refusal = [&](const std::string& file) {
        const std::string scene =
            json{{"volumes",
                  {{{"file", file},
                    {"raw", {{"dimensions", {4, 4, 4}}}},
                    {"transfer_function", {{"color", {{0, 1, 1, 1}}}, {"opacity", {{0, 1}}}}}}}}}
                .dump();
        const auto response = open_inline(*alpha, scene);
        EXPECT_EQ(response.status, 400) << file << ": " << response.body;
        std::string message = message_of(response);
        // The name as given, taken out: what a prober compares.
        for (auto at = message.find(file); at != std::string::npos; at = message.find(file)) {
            message.erase(at, file.size());
        }
        return message;
    };
    const std::string secret = (*folder_ / "outside" / "secret.raw").string();
    const std::string absent = (*folder_ / "outside" / "absent.raw").string();
    const std::string outside = refusal(secret);
    EXPECT_THAT(outside, HasSubstr("expected a file in the data folders"));
    EXPECT_EQ(outside, refusal(absent));
    EXPECT_EQ(refusal("/etc/passwd"), refusal("/etc/no-such-file"));
    EXPECT_EQ(refusal("../../../../../../../etc/passwd"),
              refusal("../../../../../../../etc/no-such-file"));
    // A symlink out of a data folder: no file there, whether or not what it
    // leads to exists, and where it leads shows nowhere.
    EXPECT_EQ(refusal("link.raw"), refusal("dangling.raw"));
    EXPECT_THAT(refusal("link.raw"), Not(HasSubstr((*folder_ / "outside").string())));
}

TEST_F(Hostile, OversizedWindowsAndVolumesAreRefusedBeforeAnyPipeIsHeld) {
    auto alpha = client(alpha_key_);
    const auto wide =
        alpha->send("POST", "/v1/sessions",
                    R"({"config":"1-window","scene":"sphere","width":100000,"height":100})");
    EXPECT_EQ(wide.status, 400) << wide.body;
    EXPECT_THAT(message_of(wide), HasSubstr("width 100000: expected at most 16384"));

    std::ifstream eqc(fs::path(TESSERA_SOURCE_DIR) / "configs/1-window.eqc");
    std::string config((std::istreambuf_iterator<char>(eqc)), {});
    const std::string viewport = "viewport [ 100 100 1280 1024 ]";
    ASSERT_NE(config.find(viewport), std::string::npos);
    config.replace(config.find(viewport), viewport.size(), "viewport [ 0 0 100000 100 ]");
    const auto configured = alpha->send("POST", "/v1/sessions",
                                        json{{"config_text", config}, {"scene", "sphere"}}.dump());
    EXPECT_EQ(configured.status, 400) << configured.body;
    EXPECT_THAT(message_of(configured),
                HasSubstr("channel 'channel1': window 100000x100 pixels, expected at most 16384"));

    const auto volume = open_inline(*alpha, R"({"volumes":[{"dimensions":[4096,4096,4096],
                    "transfer_function":{"color":[[0,1,1,1]],"opacity":[[0,1]]}}]})");
    EXPECT_EQ(volume.status, 400) << volume.body;
    EXPECT_THAT(message_of(volume), HasSubstr("expected at most 268435456 voxels"));

    const auto latency = alpha->send("POST", "/v1/sessions",
                                     R"({"config":"1-window","scene":"sphere","latency":1000})");
    EXPECT_EQ(latency.status, 400) << latency.body;
    EXPECT_THAT(message_of(latency), HasSubstr("latency 1000: expected at most 8"));
}

TEST_F(Hostile, AFrameRequestMayNotWaitWithoutBound) {
    auto alpha = client(alpha_key_);
    const auto waited =
        alpha->send("GET", "/v1/sessions/s999/frame.png?after=0&timeout_ms=86400000");
    EXPECT_EQ(waited.status, 400) << waited.body;
    EXPECT_THAT(message_of(waited), HasSubstr("timeout_ms 86400000: expected at most 60000"));
}

}  // namespace
}  // namespace tessera::hostile
