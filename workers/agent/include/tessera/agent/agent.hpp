// The worker agent: joins a tessera-server's control socket, registers this
// process's pipes, heartbeats, registers again when the server forgot it
// (a server restart), and leaves when told to stop.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/transport/shared_memory.hpp"

namespace tessera::agent {

// What one pipe offers. Empty strings and 0 mean "not probed".
struct PipeOffer {
    int index = 0;
    std::string backend = "egl";  // "egl", "osmesa" or "glfw"
    std::string gl_version;
    std::string gl_renderer;
    std::uint64_t memory_bytes = 0;
};

struct AgentOptions {
    std::string server;  // tcp://HOST:PORT
    // The server's join token: the agent's CurveZMQ keys and the server's
    // public key derive from it. Required.
    std::string join_token;
    std::string name;
    std::string host;  // this host's name, as the server lists it
    // Where the server and peers reach this agent's render clients; empty:
    // `host`.
    std::string advertise_host;
    // The memory file system render clients put frame planes in for
    // processes of this host (shared_memory.hpp).
    std::string shared_memory{transport::shared_memory_root};
    std::vector<PipeOffer> pipes;
    // The executable each session's render client runs in, a process of
    // its own (render_client_process.hpp): `EXECUTABLE render-client`.
    std::string render_client;
    // How long to wait for an answer to a register before sending it again,
    // and before retrying a name that is taken.
    std::chrono::milliseconds register_retry{1000};
};

// The server turned the agent down for a reason retrying cannot fix: another
// protocol version, or a registration it finds invalid.
class Refused : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Runs while `keep_running` returns true (called at least every 100 ms),
// then sends a leave. Throws Refused, or std::runtime_error when the
// endpoint cannot be connected to.
void run_agent(const AgentOptions& options, const std::function<bool()>& keep_running);

// `count` pipes of `backend` sharing this host's physical memory evenly,
// since without a GPU that is the memory their contexts draw from.
std::vector<PipeOffer> host_pipes(int count, const std::string& backend);

// gethostname(), or "localhost" where it fails.
std::string this_host();

}  // namespace tessera::agent
