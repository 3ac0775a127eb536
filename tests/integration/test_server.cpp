#include "test_server.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <regex>

namespace tessera::integration {

using std::chrono::milliseconds;

TestServer::TestServer(const std::filesystem::path& folder, std::vector<std::string> flags,
                       const std::string& tag)
    : log_(folder / (tag + ".err")) {
    const auto out = folder / (tag + ".out");
    std::vector<std::string> argv{TESSERA_BIN_DIR "/tessera-server", "--listen", "127.0.0.1:0"};
    if (std::find(flags.begin(), flags.end(), "--workers") == flags.end()) {
        argv.insert(argv.end(), {"--workers", "tcp://127.0.0.1:0"});
    }
    if (std::find(flags.begin(), flags.end(), "--heartbeat-timeout-ms") == flags.end()) {
        argv.insert(argv.end(), {"--heartbeat-timeout-ms", "30000"});
    }
    argv.insert(argv.end(), flags.begin(), flags.end());
    process_ = std::make_unique<Process>(argv, out, log_);
    const std::regex lines(R"(^workers: (tcp://\S+)\nhttp: http://127\.0\.0\.1:(\d+)\n)");
    std::smatch m;
    std::string text;
    EXPECT_TRUE(wait_until(
        [&] {
            text = read_text(out);
            return std::regex_search(text, m, lines);
        },
        milliseconds(10000)))
        << read_text(log_);
    if (std::regex_search(text, m, lines)) {
        endpoint_ = m[1].str();
        port_ = static_cast<unsigned short>(std::stoi(m[2].str()));
    }
}

TestServer::~TestServer() { stop(); }

std::optional<int> TestServer::stop() {
    if (!status_) {
        process_->signal(SIGTERM);
        status_ = process_->wait_for_exit(milliseconds(10000));
    }
    return status_;
}

std::optional<int> TestServer::wait_for_exit(milliseconds timeout) {
    if (!status_) status_ = process_->wait_for_exit(timeout);
    return status_;
}

std::unique_ptr<server::HttpClient> TestServer::client(const std::string& token) const {
    auto out = std::make_unique<server::HttpClient>("127.0.0.1", port_);
    out->set_bearer(token);
    return out;
}

bool TestServer::wait_for_nodes(server::HttpClient& client, int count, milliseconds timeout) const {
    return wait_until(
        [&] {
            const auto response = client.send("GET", "/v1/nodes");
            if (response.status != 200) return false;
            const auto nodes = nlohmann::json::parse(response.body);
            int alive = 0;
            for (const auto& node : nodes["nodes"]) alive += node["state"] == "alive";
            return alive == count;
        },
        timeout);
}

}  // namespace tessera::integration
