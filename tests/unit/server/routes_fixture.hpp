// What the tests of the API's transports run the routes on: a real control
// loop on its own thread with an agent registered by hand, or a loop bound
// and never served.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "tessera/server/control_server.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/server/http_routes.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/transport/curve.hpp"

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

// An agent of one pipe, registered by hand; it never starts what it is sent,
// so its sessions stay starting.
class Agent {
public:
    explicit Agent(const std::string& endpoint) {
        socket_.set(zmq::sockopt::linger, 0);
        const auto keys = transport::join_keys(join_token);
        transport::make_curve_client(socket_, keys.agent, keys.server.public_key);
        socket_.connect(endpoint);
        auto message = envelope();
        message.mutable_registration()->set_name("vm1");
        message.mutable_registration()->set_host("vm");
        message.mutable_registration()->add_pipes()->set_index(0);
        socket_.send(zmq::buffer(encode(message)));
        zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
        // Far beyond a loopback round trip.
        EXPECT_EQ(zmq::poll(items, 1, milliseconds(5000)), 1);
    }

private:
    zmq::context_t context_{1};
    zmq::socket_t socket_{context_, zmq::socket_type::dealer};
};

// The routes' options on `serving`'s control loop, the sample configs'.
inline RoutesOptions routes_on(const Serving& serving) {
    RoutesOptions o;
    o.control = serving.operator_link();
    o.configs = std::filesystem::path(TESSERA_SOURCE_DIR) / "configs";
    o.control_timeout = milliseconds(5000);
    o.keys = serving.keys();
    return o;
}

// A Connect envelope or gRPC-Web frame: a flags byte, the data's length in
// 4 bytes, big endian, the data.
struct Prefixed {
    int flags = 0;
    std::string data;
};

inline std::string length_prefixed(const std::string& data, char flags = 0) {
    const auto n = static_cast<std::uint32_t>(data.size());
    return std::string{flags, char(n >> 24), char(n >> 16), char(n >> 8), char(n)} + data;
}

// Every envelope or frame of `bytes`, which must hold whole ones.
inline std::vector<Prefixed> all_length_prefixed(std::string bytes) {
    std::vector<Prefixed> out;
    while (bytes.size() >= 5) {
        const std::uint32_t n = std::uint32_t(std::uint8_t(bytes[1])) << 24 |
                                std::uint32_t(std::uint8_t(bytes[2])) << 16 |
                                std::uint32_t(std::uint8_t(bytes[3])) << 8 |
                                std::uint32_t(std::uint8_t(bytes[4]));
        EXPECT_GE(bytes.size() - 5, n) << "a torn envelope";
        out.push_back({std::uint8_t(bytes[0]), bytes.substr(5, n)});
        bytes.erase(0, std::min<std::size_t>(bytes.size(), 5 + n));
    }
    EXPECT_TRUE(bytes.empty()) << "a torn envelope";
    return out;
}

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
