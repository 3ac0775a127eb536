// The typed API over gRPC (HTTP/2, without TLS): every rpc of the routes at
// its gRPC path, the standard health service (grpc.health.v1.Health) and
// server reflection, on a port of its own. It holds no method of its own: a
// call is the routes' unary call of the same rpc, its caller judged by the
// bearer token of its `authorization` metadata before its message is parsed,
// its deadline the caller's bound on the answer.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

namespace tessera::server {

class ApiCounters;
class Routes;

struct GrpcServerOptions {
    std::string host = "127.0.0.1";
    unsigned short port = 0;  // 0: a free port
    // Calls answered at once, one thread each, as the HTTP server's
    // handler threads; a call beyond is refused (RESOURCE_EXHAUSTED).
    int max_threads = 16;
    // A larger request message is refused (RESOURCE_EXHAUSTED), as the
    // HTTP server refuses a larger body.
    std::size_t message_limit = 4u << 20;
    // Calls under way at once on one connection; more wait in the client.
    int max_concurrent_streams = 64;
    // A connection without a call this long is closed, and a handshake
    // must end within it, as the HTTP server's read timeout.
    std::chrono::milliseconds idle_timeout{30000};
    // How often the health service asks whether the control loop answers:
    // NOT_SERVING from the start until it does, and whenever it does not.
    std::chrono::milliseconds health_period{2000};
};

class GrpcServer {
public:
    // Binds and starts serving; throws std::runtime_error naming the
    // address when it cannot bind. `routes` and `counters` (each call's
    // code is counted there) must outlive the server.
    GrpcServer(GrpcServerOptions options, const Routes& routes, ApiCounters& counters);
    // Health says NOT_SERVING, then the calls under way get a moment to end
    // (the routes' shutdown ends those waiting, and the health probe's)
    // before they are cancelled.
    ~GrpcServer();
    GrpcServer(const GrpcServer&) = delete;
    GrpcServer& operator=(const GrpcServer&) = delete;

    unsigned short port() const;
    // "127.0.0.1:50051", what a gRPC client dials.
    std::string address() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::server
