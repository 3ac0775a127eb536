// The session commands, over the server's HTTP API (api_call.hpp):
//   tessera submit CONFIG --scene SCENE [--url URL] [...]
//       opens a session; prints its id
//   tessera frame ID -o FILE.png|FILE.jpg [--after N] [--timeout-ms T]
//       writes the session's latest frame (or the first newer than N)
//   tessera sessions [--json]
//   tessera close ID
//   tessera reserve (--pipes N | --pipe NODE/INDEX ...) --minutes M
//       reserves pipes from now (or --start TIME) for M minutes; prints its id
// Each sends --api-key (or $TESSERA_API_KEY) as its bearer token to --url
// (or $TESSERA_URL, http://127.0.0.1:8080 when unset).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "api_call.hpp"

namespace tessera::cli {

struct SubmitOptions {
    ApiServer server;
    std::string config;
    std::string scene;
    std::string camera;
    std::string window;  // WxH; empty: the config's sizes
    std::string color_codec;
    std::string depth_codec;
    std::optional<unsigned> latency;
    bool continuous = false;
    bool share_pipes = false;
    // The API's name of the policy for a lost agent; empty: the server's
    // default (replace).
    std::string on_lost_agent;
    double orbit_degrees = 0;
    // While the camera moves: resolution scale, level of detail and,
    // optionally, sample distance scale; empty: full quality.
    std::vector<double> interactive;
    int timeout_ms = 10000;
};

struct FrameOptions {
    ApiServer server;
    std::string session;
    std::string out;
    std::optional<std::uint64_t> after;
    int destination = 0;
    int timeout_ms = 30000;
};

struct SessionsOptions {
    ApiServer server;
    std::string session;  // close: the session
    bool json = false;
    int timeout_ms = 3000;
};

struct ReserveOptions {
    ApiServer server;
    unsigned pipes = 0;
    std::vector<std::string> pipe_ids;
    std::string start;  // RFC 3339; empty: now
    double minutes = 60;
    // What other applications may do with the pipes its sessions leave
    // idle: a Lend value's name without its prefix, in lower case.
    std::string lend = "none";
    int timeout_ms = 3000;
};

// The names --lend takes: LEND_* without the prefix, in lower case.
std::vector<std::string> lend_names();

// Each prints its result to `out`, or why there is none to `err`, and
// returns the process exit code.
int run_submit(const SubmitOptions& options, std::ostream& out, std::ostream& err);
int run_frame(const FrameOptions& options, std::ostream& out, std::ostream& err);
int run_sessions(const SessionsOptions& options, std::ostream& out, std::ostream& err);
int run_close(const SessionsOptions& options, std::ostream& out, std::ostream& err);
int run_reserve(const ReserveOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tessera::cli
