// What the tests of the API's transports run the routes on: a real control
// loop on its own thread, or one bound and never served.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "tessera/server/control_server.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/server/http_routes.hpp"

namespace tessera::server::test {

using std::chrono::milliseconds;

// The admin's bearer token of the control server these tests run.
inline const std::string admin_token = "routes-test-admin";
inline const std::string join_token = "routes-test-join-token";

// A real control loop on its own thread, stopped and joined with the test.
// Agents stay alive for the whole test without heartbeats.
class Serving {
public:
    Serving() : server_(options()) {
        thread_ = std::thread([this] { server_.run([this] { return !stop_.load(); }); });
    }
    ~Serving() {
        stop_.store(true);
        thread_.join();
    }
    const std::string& endpoint() const { return server_.endpoint(); }
    std::shared_ptr<const KeyTable> keys() const { return server_.keys(); }
    ControlLink operator_link() const { return server_.operator_link(); }

private:
    static ControlServerOptions options() {
        ControlServerOptions o;
        o.heartbeat_timeout = milliseconds(600000);
        o.admin_token_hash = key_hash(admin_token);
        o.join_token = join_token;
        return o;
    }
    ControlServer server_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

// Routes on a control server that is bound and never served: calls get no
// reply, and end at `control_timeout`.
struct SilentRoutes {
    explicit SilentRoutes(milliseconds control_timeout)
        : silent(options()), routes(routes_options(control_timeout), counters) {}

    static ControlServerOptions options() {
        ControlServerOptions o;
        o.admin_token_hash = key_hash(admin_token);
        o.join_token = join_token;
        return o;
    }
    RoutesOptions routes_options(milliseconds control_timeout) {
        RoutesOptions o;
        o.control = silent.operator_link();
        o.keys = silent.keys();
        o.configs = std::filesystem::path(TESSERA_SOURCE_DIR) / "configs";
        o.control_timeout = control_timeout;
        return o;
    }

    ControlServer silent;
    ApiCounters counters;
    Routes routes;
};

}  // namespace tessera::server::test
