// A tessera-server child process serving the HTTP API, with its local
// synthetic agents, for the length of a measurement: started with its
// output in files, asked to stop (SIGTERM, so that it stops its agents)
// and killed after a grace period when the object goes away.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>

namespace tessera::bench {

struct HttpServerSpec {
    std::filesystem::path executable;  // tessera-server
    int workers = 2;                   // local agents, one pipe each
    std::string backend = "synthetic";
    std::string admin_token;
    std::filesystem::path log_folder;  // server.out and server.err go there
    std::string log_level = "warn";
};

class HttpServerProcess {
public:
    // Starts the server on loopback ports chosen free and waits until it
    // names its HTTP address and every agent is alive. Throws
    // std::runtime_error with the server's log tail when it does not
    // within `startup`.
    HttpServerProcess(const HttpServerSpec& spec, std::chrono::milliseconds startup);
    ~HttpServerProcess();
    HttpServerProcess(const HttpServerProcess&) = delete;
    HttpServerProcess& operator=(const HttpServerProcess&) = delete;

    unsigned short port() const { return port_; }
    pid_t pid() const { return pid_; }
    // Throws std::runtime_error with the log tail when the server exited.
    void check_alive();
    // The server's resident memory now (VmRSS), 0 once it is gone.
    std::size_t rss_bytes() const;
    std::string log_tail(std::size_t bytes = 2000) const;

private:
    void stop(std::chrono::milliseconds grace);

    pid_t pid_ = -1;
    bool exited_ = false;
    unsigned short port_ = 0;
    std::filesystem::path out_, err_;
};

}  // namespace tessera::bench
