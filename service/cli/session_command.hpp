// The session commands, over the server's control endpoint (tcp://) or its
// HTTP API (http://HOST:PORT, `tessera-server --listen`):
//   tessera submit CONFIG --scene SCENE --server tcp://HOST:PORT [...]
//       opens a session; prints its id
//   tessera frame ID --server ... -o FILE.png|FILE.jpg [--after N] [--timeout-ms T]
//       writes the session's latest frame (or the first newer than N)
//   tessera sessions --server ... [--json]
//   tessera close ID --server ...
//   tessera reserve --server http://... (--pipes N | --pipe NODE/INDEX ...) --minutes M
//       reserves pipes from now (or --start TIME) for M minutes; prints its id
// Over HTTP each sends --api-key (or $TESSERA_API_KEY) as its bearer token.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace tessera::cli {

struct SubmitOptions {
    std::string server;
    std::string api_key;  // http:// servers: the bearer token
    std::string config;
    std::string scene;
    std::string camera;
    std::string window;  // WxH; empty: the config's sizes
    std::string color_codec;
    std::string depth_codec;
    std::optional<unsigned> latency;
    bool continuous = false;
    bool share_pipes = false;
    double orbit_degrees = 0;
    int timeout_ms = 10000;
};

struct FrameOptions {
    std::string server;
    std::string api_key;
    std::string session;
    std::string out;
    std::optional<std::uint64_t> after;
    int destination = 0;
    int timeout_ms = 30000;
};

struct SessionsOptions {
    std::string server;
    std::string api_key;
    std::string session;  // close: the session
    bool json = false;
    int timeout_ms = 3000;
};

struct ReserveOptions {
    std::string server;
    std::string api_key;
    unsigned pipes = 0;
    std::vector<std::string> pipe_ids;
    std::string start;  // RFC 3339; empty: now
    double minutes = 60;
    int timeout_ms = 3000;
};

// Each prints its result to `out`, or why there is none to `err`, and
// returns the process exit code.
int run_submit(const SubmitOptions& options, std::ostream& out, std::ostream& err);
int run_frame(const FrameOptions& options, std::ostream& out, std::ostream& err);
int run_sessions(const SessionsOptions& options, std::ostream& out, std::ostream& err);
int run_close(const SessionsOptions& options, std::ostream& out, std::ostream& err);
int run_reserve(const ReserveOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tessera::cli
