// A tessera-server of a test: started with its control endpoint on a free
// port and its HTTP API on another, both read from its first lines; stopped
// with SIGTERM (so that it stops its local agents) and killed by Process
// when that takes too long.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "process.hpp"
#include "tessera/server/http_client.hpp"

namespace tessera::integration {

class TestServer {
public:
    // `flags` beyond --listen, --workers (a free port unless `flags` name
    // their own) and the heartbeat timeout, which is far above the default
    // 0.8 s unless `flags` name their own: on a loaded machine an agent may
    // go unheard that long, and only tests about losing agents want that.
    // Its output goes to `folder`/TAG.out and TAG.err. Fails the test
    // (EXPECT) when the server prints no HTTP line within 10 s.
    TestServer(const std::filesystem::path& folder, std::vector<std::string> flags,
               const std::string& tag = "server");
    ~TestServer();
    TestServer(const TestServer&) = delete;
    TestServer& operator=(const TestServer&) = delete;

    // The wait status once it exited after SIGTERM, or nothing after 10 s.
    std::optional<int> stop();
    // The wait status once it exited (of a signal sent by kill()), or
    // nothing after `timeout`.
    std::optional<int> wait_for_exit(std::chrono::milliseconds timeout);
    void kill(int signal) const { process_->signal(signal); }

    pid_t pid() const { return process_->pid(); }
    unsigned short port() const { return port_; }
    const std::string& endpoint() const { return endpoint_; }
    std::string log() const { return read_text(log_); }
    // A client of its HTTP API with `token` as bearer (empty: none).
    std::unique_ptr<server::HttpClient> client(const std::string& token) const;
    // Waits until `count` nodes are alive (as `client` sees them).
    bool wait_for_nodes(server::HttpClient& client, int count,
                        std::chrono::milliseconds timeout) const;

private:
    std::filesystem::path log_;
    std::unique_ptr<Process> process_;
    std::string endpoint_;
    unsigned short port_ = 0;
    std::optional<int> status_;
};

}  // namespace tessera::integration
