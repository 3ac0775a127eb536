// The public API's route table: every method at its REST path and at
// `POST /tessera.v1.<Service>/<Method>` (the Connect protocol's unary JSON
// form), one handler for both. A request's JSON body, path parameters and
// query parameters fill the method's request message (the protobuf JSON
// mapping, unknown fields rejected with the field named); the handler sends
// control messages to the control loop and its response message goes back
// as JSON, or, for a frame's REST form, as the image itself, which the
// server's frame broker gives, never the control loop.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tessera/server/http_control.hpp"
#include "tessera/server/stream.hpp"

namespace tessera::server {

class KeyTable;

struct HttpRequest {
    std::string method;  // GET, POST, PUT, DELETE, ...
    std::string target;  // path and query: "/v1/sessions/s1/frame.png?after=3"
    std::string body;
    std::string authorization;  // the Authorization header; empty: none
    bool websocket = false;     // a WebSocket upgrade
    std::string content_type;   // the Content-Type header; empty: none
    // The Connect protocol's Connect-Protocol-Version header; empty: none.
    std::string connect_protocol_version;
    std::string connect_timeout_ms;  // Connect-Timeout-Ms; empty: none
    std::string content_encoding;    // Content-Encoding; empty: none
    std::string accept_encoding;     // Accept-Encoding; empty: none
    // How the messages of a stream's envelopes (Connect-Content-Encoding)
    // or of gRPC-Web's frames (grpc-encoding) are compressed; empty: none.
    std::string connect_content_encoding;
    std::string grpc_encoding;
};

struct HttpResponse {
    int status = 200;
    std::string content_type = "application/json";
    std::vector<std::pair<std::string, std::string>> headers;
    std::string body;
};

// Who asks: the connection's peer; the bearer token is the request's.
struct RequestContext {
    std::string peer;  // "127.0.0.1:51234"
};

// One row of the table: a REST method and path ("{id}" a parameter), the
// rpc it serves ("tessera.v1.Sessions/GetSession"; empty for the plain
// HTTP endpoints /healthz and /metrics), the status of success.
struct Route {
    std::string method;
    std::string path;
    std::string rpc;
    int status = 200;
};

// Answers of the API, for /metrics: HTTP responses by status, gRPC calls
// by code name ("ok", "not_found"); the servers count, the routes read.
class ApiCounters {
public:
    void count(int status);
    void count_grpc(const std::string& code);
    std::map<int, std::uint64_t> by_status() const;
    std::map<std::string, std::uint64_t> grpc_by_code() const;

private:
    mutable std::mutex mutex_;
    std::map<int, std::uint64_t> counts_;
    std::map<std::string, std::uint64_t> grpc_counts_;
};

struct RoutesOptions {
    // The control server's link for this process (ControlServer::operator_link()).
    ControlLink control;
    // The tokens requests are judged by before anything of them is parsed
    // (ControlServer::keys()); required.
    std::shared_ptr<const KeyTable> keys;
    // Where `config` names resolve (NAME.eqc) and `scene` names
    // (scenes/NAME.json).
    std::filesystem::path configs;
    // The web page's files, served at "/" (index.html) and "/NAME.EXT";
    // empty: no page.
    std::filesystem::path web;
    std::chrono::milliseconds control_timeout{10000};
    // Frame requests may wait (for a newer frame, or a session's first),
    // holding a handler thread each for as long: at most this many are
    // answered at once, so that the rest of the API keeps threads; beyond,
    // unavailable (503, Retry-After) at once.
    int max_waiting_frames = 8;
    // The longest `timeout_ms` a frame request may ask for; more is refused.
    std::chrono::milliseconds max_frame_wait{60000};
    // The most a compressed body may hold, as the HTTP server bounds the
    // body itself (HttpServerOptions::body_limit).
    std::size_t body_limit = 4u << 20;
};

class Routes {
public:
    Routes(RoutesOptions options, const ApiCounters& counters);
    ~Routes();
    Routes(const Routes&) = delete;
    Routes& operator=(const Routes&) = delete;

    // Never throws: every failure is an error response.
    HttpResponse handle(const HttpRequest& request, const RequestContext& context) const;

    // The long-lived answer of a stream path (the WebSocket at
    // /v1/sessions/{id}/ws, the MJPEG stream at .../stream.mjpeg), or
    // nothing for any other request. Throws ApiError for a stream refused
    // (no key, no such session, no WebSocket upgrade).
    std::optional<StreamAnswer> stream(const HttpRequest& request,
                                       const RequestContext& context) const;

    const std::vector<Route>& table() const;

    // Whether the control loop answers, as /healthz says; waits at most
    // the control timeout.
    bool serving() const;

    // One unary call of the typed API as another transport (gRPC) carries
    // it: the rpc ("tessera.v1.Sessions/GetSession"), the bearer token,
    // the caller's bound on the answer, the request in binary protobuf; the
    // response in binary protobuf. The same methods as every route, the
    // caller judged before the request is parsed. Throws ApiError.
    std::string unary(const std::string& rpc, const std::string& credential,
                      std::optional<std::chrono::milliseconds> deadline,
                      const std::string& request) const;
    // One server-streaming call, as `unary` takes one: its messages go to
    // `call` until the stream ends, when this returns, or the client is gone.
    void server_stream(const std::string& rpc, const std::string& credential,
                       const std::string& request, const StreamCall& call) const;

    // Ends the calls waiting on the control loop or for frames, and every
    // later one (unavailable): the server is stopping.
    void shutdown();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::server
