// A render client in a process of its own: a fault in one session's
// pipeline (a bad scene, the driver, VTK) ends that session's render client
// only, not the agent and not the other sessions it serves. Both sides of
// the pipe pair between them (agent.proto, RenderClientLaunch and
// RenderClientStatus).
//
// The child dies with the agent (PR_SET_PDEATHSIG, and the end of its
// standard input), so a killed agent leaves no render client behind.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>

#include "tessera/agent/render_client.hpp"

namespace tessera::agent {

// The agent's side: `executable render-client`, started ahead of its
// session and launched on `options` when one comes, so that a session's
// start does not wait for the executable and its libraries to load.
class RenderClientProcess {
public:
    // Throws std::runtime_error when the process cannot be started.
    explicit RenderClientProcess(const std::string& executable);
    // Hands it its session; once only (std::logic_error after that).
    void launch(const RenderClientOptions& options);
    // Stops it, and kills it where it has not ended after its grace.
    ~RenderClientProcess();
    RenderClientProcess(const RenderClientProcess&) = delete;
    RenderClientProcess& operator=(const RenderClientProcess&) = delete;

    // What it said, and whether it ended: polled, never blocking. A
    // process that ended before it was stopped failed; `crashed()` tells
    // whether it ended without saying why.
    RenderClient::State state();
    const std::string& failure() const { return failure_; }
    bool crashed() const { return crashed_; }
    const std::string& inbox() const { return inbox_; }
    const std::string& local_inbox() const { return local_inbox_; }
    const std::string& host() const { return host_; }

    // Asks it to stop without waiting: its standard input closes.
    void stop();
    // True once it ended; a process that outlives its grace after stop()
    // is killed.
    bool stopped();

    // How long a render client may take to stop before it is killed.
    static constexpr std::chrono::seconds grace{5};

private:
    void read_status();
    void reap(bool wait);

    pid_t pid_ = -1;
    int to_child_ = -1;    // its standard input
    int from_child_ = -1;  // its standard output
    std::string received_;
    RenderClient::State state_ = RenderClient::State::starting;
    std::string failure_, inbox_, local_inbox_, host_;
    bool crashed_ = false;
    bool ended_ = false;
    bool launched_ = false;
    std::chrono::steady_clock::time_point stop_asked_{};
};

// The child's side, `tessera-worker render-client`: reads its launch from
// `in`, runs the render client, writes its status to `out` when it is
// ready or fails, and stops when `in` closes (before its launch too: a
// spare the agent no longer needs). Returns the exit status.
int serve_render_client(int in, int out);

}  // namespace tessera::agent
