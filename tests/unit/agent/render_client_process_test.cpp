// The agent's side of a render client in a process of its own
// (render_client_process.cpp), against stand-ins for `tessera-worker
// render-client` written as shell scripts: how a process that ends unasked
// is told apart from one that says it failed, what a status that is no
// status does, and how a stop ends it, within its grace or past it.
#include "tessera/agent/render_client_process.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

namespace tessera::agent {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using ::testing::HasSubstr;

// An executable script in a folder of this test process's own.
std::string script(const std::string& name, const std::string& body) {
    const fs::path folder = fs::temp_directory_path() /
                            ("tessera-render-client-process-test-" + std::to_string(getpid()));
    fs::create_directories(folder);
    const fs::path file = folder / name;
    std::ofstream(file) << "#!/bin/sh\n" << body << "\n";
    fs::permissions(file, fs::perms::owner_all);
    return file.string();
}

RenderClientOptions options() {
    RenderClientOptions o;
    o.agent_name = "a";
    o.backend = "synthetic";
    o.start.set_session_id("s1");
    return o;
}

// Polls `done` every 10 ms for at most `timeout`.
bool within(milliseconds timeout, const std::function<bool()>& done) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        if (done()) return true;
        std::this_thread::sleep_for(milliseconds(10));
    }
    return done();
}

TEST(RenderClientProcess, OneKilledByASignalCrashedAndSaysWhich) {
    RenderClientProcess client(script("segv", "kill -SEGV $$"));
    client.launch(options());
    ASSERT_TRUE(
        within(milliseconds(5000), [&] { return client.state() == RenderClient::State::failed; }));
    EXPECT_TRUE(client.crashed());
    EXPECT_THAT(client.failure(), HasSubstr("killed by signal 11 (Segmentation fault)"));
    EXPECT_TRUE(client.stopped());
}

TEST(RenderClientProcess, OneThatEndsWithoutAStatusCrashedToo) {
    RenderClientProcess client(script("exit", "exit 3"));
    client.launch(options());
    ASSERT_TRUE(
        within(milliseconds(5000), [&] { return client.state() == RenderClient::State::failed; }));
    EXPECT_TRUE(client.crashed());
    EXPECT_THAT(client.failure(), HasSubstr("exited with status 3"));
}

TEST(RenderClientProcess, AStatusThatIsNoStatusEndsItAsFailedNotCrashed) {
    // A length past any status: the agent reads no further.
    RenderClientProcess client(script("garbage", "printf '\\377\\377\\377\\377'; exec sleep 30"));
    client.launch(options());
    ASSERT_TRUE(
        within(milliseconds(5000), [&] { return client.state() == RenderClient::State::failed; }));
    EXPECT_FALSE(client.crashed());
    EXPECT_THAT(client.failure(), HasSubstr("4294967295 bytes, expected at most"));
    EXPECT_TRUE(within(milliseconds(5000), [&] { return client.stopped(); }))
        << "killed, not left behind";
}

TEST(RenderClientProcess, StoppedItsInputEndsAndSoDoesIt) {
    // As a render client does: runs until its standard input closes.
    RenderClientProcess client(script("reader", "cat > /dev/null"));
    client.launch(options());
    std::this_thread::sleep_for(milliseconds(100));
    EXPECT_EQ(client.state(), RenderClient::State::starting);
    EXPECT_FALSE(client.stopped());
    client.stop();
    EXPECT_TRUE(within(milliseconds(5000), [&] { return client.stopped(); }));
    EXPECT_FALSE(client.crashed()) << "asked to stop, it did not crash";
}

TEST(RenderClientProcess, OneThatDoesNotStopWithinItsGraceIsKilled) {
    RenderClientProcess client(script("stubborn", "exec sleep 60"));
    client.launch(options());
    client.stop();
    const auto asked = std::chrono::steady_clock::now();
    EXPECT_TRUE(
        within(RenderClientProcess::grace + milliseconds(3000), [&] { return client.stopped(); }));
    EXPECT_GE(std::chrono::steady_clock::now() - asked, RenderClientProcess::grace);
}

TEST(RenderClientProcess, NoExecutableIsAnError) {
    EXPECT_THROW(RenderClientProcess(""), std::runtime_error);
}

TEST(RenderClientProcess, ASpareWaitsForItsLaunchAndIsLaunchedOnce) {
    RenderClientProcess spare(script("spare", "cat > /dev/null"));
    std::this_thread::sleep_for(milliseconds(100));
    EXPECT_EQ(spare.state(), RenderClient::State::starting) << "waiting, not failed";
    spare.launch(options());
    EXPECT_THROW(spare.launch(options()), std::logic_error);
    spare.stop();
    EXPECT_TRUE(within(milliseconds(5000), [&] { return spare.stopped(); }));
    EXPECT_FALSE(spare.crashed());
}

}  // namespace
}  // namespace tessera::agent
