// A render client: one session's share of an agent, the paper's render
// client process. It loads the session's scene once, runs its pipes (one
// thread each, through tessera_render's Pipeline) on the frames the server
// sends, sends each output frame straight to the render clients that
// consume it, and reports every frame (statistics, and a destination's
// final image) to the server.
//
// Threads: the inbox thread owns the inbox socket (tasks from the server,
// frames from peers); the frame thread owns the scene, the pipeline and the
// report socket and runs frames in order; pipe threads send output frames
// through the outbox, whose mutex owns the sockets to peers.
//
// Peers and the server on the same host and user are reached through
// ipc:// sockets in private folders (transport/local_link.hpp), all others
// over TCP with CurveZMQ.
#pragma once

#include <memory>
#include <string>

#include "tessera/transport/shared_memory.hpp"
#include "tessera/v1/session.pb.h"

namespace tessera::agent {

struct RenderClientOptions {
    std::string agent_name;
    std::string backend = "egl";  // render::parse_backend's names
    // The address peers and the server reach this host at; the inbox binds
    // every interface on a free port.
    std::string advertise_host = "127.0.0.1";
    // Where planes to processes of this host go: a memory file system.
    std::string shared_memory{transport::shared_memory_root};
    tessera::v1::StartSession start;
};

class RenderClient {
public:
    // Binds the inbox and starts loading the scene on the frame thread;
    // throws std::runtime_error when the inbox cannot be bound.
    explicit RenderClient(RenderClientOptions options);
    // Stops: frames under way are given up, the threads joined (at once
    // after stop() once stopped() is true).
    ~RenderClient();
    RenderClient(const RenderClient&) = delete;
    RenderClient& operator=(const RenderClient&) = delete;

    enum class State { starting, ready, failed };
    State state() const;
    // Why it failed; empty otherwise.
    std::string failure() const;
    // Where the server and peers send to: tcp://ADVERTISE_HOST:PORT.
    const std::string& inbox() const;
    // Where peers of this host and user send frame parts to, without
    // CURVE (ipc://, transport/local_link.hpp); empty when there is none.
    const std::string& local_inbox() const;
    // This process's transport::host_identity().
    const std::string& host() const;

    // Asks the threads to stop without waiting for them: frames under way
    // are given up. The agent's control loop must not block on a frame.
    void stop(const std::string& reason);
    // True once both threads have ended.
    bool stopped() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::agent
