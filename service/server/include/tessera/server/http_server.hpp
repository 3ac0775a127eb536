// The HTTP/1.1 front of the server (Boost.Beast on Asio): accepts on its
// own threads, many connections at once, keep-alive, a body limit and
// timeouts; each request runs on a pool of handler threads, so that a
// request waiting for a frame holds no connection but its own.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "tessera/server/http_routes.hpp"
#include "tessera/server/stream.hpp"

namespace tessera::server {

struct HttpServerOptions {
    std::string host = "127.0.0.1";
    unsigned short port = 0;  // 0: a free port
    int io_threads = 2;
    // Requests served at once; one waiting for a frame holds one.
    int handler_threads = 16;
    // A session's config and scene travel inline; far larger is an error.
    std::size_t body_limit = 4u << 20;
    // A request must arrive within this, and an idle keep-alive
    // connection is closed after it.
    std::chrono::milliseconds read_timeout{30000};
    std::chrono::milliseconds write_timeout{30000};
    // Connections open at once, streams included; one more is answered 503
    // with Retry-After and closed before its request is read.
    int max_connections = 1024;
};

using HttpHandler = std::function<HttpResponse(const HttpRequest&, const RequestContext&)>;
// A request's long-lived answer, or nothing when it is an ordinary request
// for the HttpHandler; throws ApiError for a stream refused.
using StreamHandler =
    std::function<std::optional<StreamAnswer>(const HttpRequest&, const RequestContext&)>;

class HttpServer {
public:
    // Binds and starts serving; throws std::runtime_error naming the
    // address when it cannot bind. Every response's status is counted in
    // `counters`.
    HttpServer(HttpServerOptions options, HttpHandler handler, ApiCounters& counters,
               StreamHandler streams = {});
    // Stops accepting and serving, and waits for the handlers running.
    ~HttpServer();
    HttpServer(const HttpServer&) = delete;
    HttpServer& operator=(const HttpServer&) = delete;

    unsigned short port() const;
    // "http://127.0.0.1:8080"
    std::string url() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// "HOST:PORT" as a host and a port; throws std::invalid_argument naming
// what is wrong.
std::pair<std::string, unsigned short> parse_listen(const std::string& text);

}  // namespace tessera::server
