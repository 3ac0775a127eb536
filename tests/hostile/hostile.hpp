// The hostile suite's one server and its helpers: a real tessera-server
// with two local synthetic agents, its state under a folder of the suite,
// small quotas, two applications (alpha, beta), and a data folder holding
// a symlink that leads out of it. Each test one attack, each asserting the
// refusal it gets and that the server serves on afterwards.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "process.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"

namespace tessera::hostile {

namespace fs = std::filesystem;
using json = nlohmann::json;
using integration::Process;
using integration::read_text;
using integration::test_folder;
using integration::TestServer;
using integration::wait_until;
using server::header;
using server::HttpClient;
using server::HttpResponse;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using ::testing::Not;

inline const std::string admin_token = "hostile-test-admin";
inline const std::string metrics_token = "hostile-test-metrics";
inline const std::string join_token = "hostile-test-join-token";
// Two synthetic agents start in well under 5 s; a loaded 2-core machine may
// take far longer.
inline constexpr std::chrono::milliseconds startup{60000};

// JSON opened `depth` times and never closed: what crashed a parser that
// recursed without a bound.
std::string nested(std::size_t depth);
// The `code` and `message` of an error body (what it is when no JSON).
std::string code_of(const HttpResponse& response);
std::string message_of(const HttpResponse& response);
// A folder beside `folder` for a second server's logs.
fs::path test_folder_again(const fs::path& folder);
// Socket inodes a process holds open, from /proc/PID/fd.
std::set<std::string> sockets_of(pid_t pid);
// The processes whose parent is `pid`.
std::vector<pid_t> children_of(pid_t pid);

class Hostile : public ::testing::Test {
protected:
    static void SetUpTestSuite();
    static void TearDownTestSuite();
    // Whatever a test did, the server still answers.
    void TearDown() override;

    static std::unique_ptr<HttpClient> client(const std::string& token) {
        return server_->client(token);
    }
    // A session of a sample config with `scene_inline` as its scene.
    static HttpResponse open_inline(HttpClient& as, const std::string& scene,
                                    json extra = json::object());

    static inline fs::path* folder_ = nullptr;
    static inline TestServer* server_ = nullptr;
    static inline std::string alpha_key_;
    static inline std::string beta_key_;
};

}  // namespace tessera::hostile
