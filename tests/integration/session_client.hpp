// A test's hands on a TestServer's sessions, as a user's: its HTTP API as
// its admin, the `tessera` command with the API's flags, and the PNG
// files that command writes. Agents join with `join_token` when the
// server was started `with_tokens`.
#pragma once

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "process.hpp"
#include "tessera/server/http_client.hpp"
#include "tessera/v1/service.pb.h"
#include "test_server.hpp"

namespace tessera::integration {

inline const std::string bin = TESSERA_BIN_DIR;
inline const std::filesystem::path source = TESSERA_SOURCE_DIR;

// Starting a worker (VTK, a GL context probe) takes seconds on a loaded
// 2-core machine; 60 s bounds waits that normally end within 5.
constexpr std::chrono::milliseconds startup{60000};

inline const std::string admin_token = "sessions-test-admin";
inline const std::string join_token = "sessions-test-join-token";

// A server's `flags` with its agents joining with `join_token`, its HTTP
// API with `admin_token` as admin.
std::vector<std::string> with_tokens(std::vector<std::string> flags);

// `method target` on the server's HTTP API as its admin; the body parsed
// as `Out`. Fails the test (EXPECT) on an error status or a body that is
// not `Out`.
template <class Out>
Out api(const TestServer& server, const std::string& method, const std::string& target,
        const std::string& body = {}) {
    server::HttpClient client("127.0.0.1", server.port(), std::chrono::milliseconds(10000));
    client.set_bearer(admin_token);
    const auto response = client.send(method, target, body);
    EXPECT_LT(response.status, 300) << method << " " << target << ": " << response.body;
    Out out;
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = true;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(response.body, &out, options).ok())
        << response.body;
    return out;
}

// How many of the server's nodes are alive.
int alive(const TestServer& server);

// The exit code of a command, or -1 when it did not exit by itself
// within 120 s; its output in `folder`/TAG.out and TAG.err.
int run(const std::vector<std::string>& argv, const std::filesystem::path& folder,
        const std::string& tag);

// A `tessera` command with the API's flags, speaking as `key` (an
// application's API key, or the admin token).
std::vector<std::string> tessera_command(const TestServer& server, std::vector<std::string> words,
                                         const std::string& key = admin_token);

// `tessera-worker join` of the server as agent `name` on 127.0.0.1 with
// `pipes` pipes, its output in `folder`/NAME.out and NAME.err.
std::unique_ptr<Process> join(const TestServer& server, const std::filesystem::path& folder,
                              const std::string& name, int pipes = 1);

struct Pixels {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
};

// `tessera-worker render` of configs/`config` with configs/scenes/`scene`
// in one process, 320x256 as submit's windows: the image a session of
// them must equal. The file it wrote, in `folder`.
std::filesystem::path render_in_place(const std::filesystem::path& folder,
                                      const std::string& config, const std::string& scene);

// An image file's pixels as RGBA8; empty when it cannot be read.
Pixels read_png(const std::filesystem::path& file);
// Over the color channels; infinite when equal.
double psnr(const Pixels& a, const Pixels& b);

// `tessera submit` of configs/`config` with configs/scenes/`scene` in a
// 320x256 window, and `flags`; the session's id (the test fails when the
// command does).
std::string submit(const TestServer& server, const std::filesystem::path& folder,
                   const std::string& config, const std::string& scene,
                   std::vector<std::string> flags = {});

// `tessera frame id` into `folder`/NAME.png; that file.
std::filesystem::path fetch(const TestServer& server, const std::filesystem::path& folder,
                            const std::string& id, const std::string& name);

// A session as the API lists it, and its last frame's statistics.
struct SessionView {
    v1::Session session;
    v1::FrameReportSummary last_frame;
};

SessionView session_info(const TestServer& server, const std::string& id);

// An on-demand session renders one more frame.
void render_one_more(const TestServer& server, const std::string& id);

}  // namespace tessera::integration
