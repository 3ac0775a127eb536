// A tessera-server child process with its local agents (and agents joined
// beside it), for the length of a benchmark's measurement: started with
// its output in files, asked to stop (SIGTERM, so that it stops its
// agents) and killed after a grace period when the object goes away,
// whatever happened meanwhile. The benches of the frame pipeline, the
// streams and recovery share it.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>

namespace tessera::bench {

struct ServerOptions {
    std::filesystem::path executable;   // tessera-server
    int workers = 4;                    // local agents, one pipe each
    std::string backend = "synthetic";  // their render backend: synthetic, egl, osmesa
    std::filesystem::path log_folder;   // server.out and server.err go there
    std::string log_level = "warn";
    // The HTTP API, on a free loopback port, takes this admin token; the
    // benches speak to the server through it alone.
    std::string admin_token = "bench-admin-token";
    // Agents that join_agent starts join with it.
    std::string join_token = "bench-join-token";
};

class ServerProcess {
public:
    // Starts the server and waits until it names its endpoint and every
    // agent is alive. Throws std::runtime_error with the server's log tail
    // when it does not within `startup`.
    ServerProcess(const ServerOptions& options, std::chrono::milliseconds startup);
    ~ServerProcess();
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    const std::string& endpoint() const { return endpoint_; }
    // The HTTP API's port and its admin token.
    unsigned short port() const { return port_; }
    // The gRPC API's HOST:PORT.
    const std::string& grpc_address() const { return grpc_address_; }
    const std::string& admin_token() const { return admin_token_; }
    pid_t pid() const { return pid_; }
    // The end of the server's log, for error messages.
    std::string log_tail(std::size_t bytes = 2000) const;
    // Throws std::runtime_error when the server exited.
    void check_alive();
    // CPU seconds the server, and the processes below it (the agents and
    // their render clients), used so far, from /proc; a process that
    // exited meanwhile no longer counts.
    double server_cpu_seconds() const;
    double agents_cpu_seconds() const;
    // The server's resident memory now (VmRSS), 0 once it is gone.
    std::size_t rss_bytes() const;

    // Starts agent `name`, one pipe of the options' backend, joining the
    // server from beside it (`tessera-worker join`, tessera-server's
    // sibling); it runs until kill_agent or until this object goes.
    void join_agent(const std::string& name);
    // Kills agent `name`, a local one of the server's or one joined, with
    // SIGKILL: a crash, not a stop.
    void kill_agent(const std::string& name);

private:
    void stop(std::chrono::milliseconds grace);

    ServerOptions options_;
    pid_t pid_ = -1;
    bool exited_ = false;
    std::string endpoint_;
    unsigned short port_ = 0;
    std::string grpc_address_;
    std::string admin_token_;
    std::filesystem::path out_, err_;
    std::map<std::string, pid_t> joined_;  // by agent name
};

}  // namespace tessera::bench
