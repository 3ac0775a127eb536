// The server's control socket: agents register, heartbeat and leave on it,
// and the HTTP side (over inproc, ControlLink) asks it for the inventory's
// status, runs sessions through it (open, frames, cameras, close) and keeps
// applications and reservations there. It admits sessions onto pipes (free
// ones, or ones reserved for the session's application), queues those that
// asked to wait, and writes what it accepted through to the state store,
// from which a restarted server resumes. One receive loop around the
// Inventory and the sessions, which also serves the report inbox where
// render clients send final images and frame reports, and hands each frame
// a session publishes to the frame broker (frame_broker.hpp), which the
// HTTP side takes frames from; malformed, oversized or foreign-version
// messages are logged and dropped (or refused with the reason), and the
// loop keeps serving. Its jobs live in files of their own (src/control_*.cpp).
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <zmq.hpp>

namespace tessera::server {

class KeyTable;
class FrameBroker;

// How the HTTP side of this process speaks to the control server: over
// inproc, in the server's own ZeroMQ context, where no one outside the
// process can reach; what comes that way is the operator's. Frames it takes
// from the broker the control loop hands them to, never through the loop.
struct ControlLink {
    zmq::context_t* context = nullptr;
    std::string endpoint;  // inproc://...
    std::shared_ptr<FrameBroker> frames;
};

struct ControlServerOptions {
    std::string endpoint = "tcp://127.0.0.1:0";  // port 0: a free port
    // The secret agents join with (CurveZMQ keys derived from it); required.
    std::string join_token;
    // A lost agent is heard of within a second on a LAN: four heartbeats
    // missed. Agents heartbeat from a thread of their own, not their
    // render clients', so a slow frame never looks like a lost agent.
    std::chrono::milliseconds heartbeat_interval{200};
    std::chrono::milliseconds heartbeat_timeout{800};
    // A frame under way this long has a hung render client (a live agent
    // whose session's pipeline stopped): the session's render clients start
    // again. Far beyond any frame measured here (a volume frame on
    // llvmpipe takes a few seconds), so a slow frame is never cut short.
    std::chrono::milliseconds frame_timeout{30000};
    // At a reservation's start, what becomes of other applications'
    // sessions on the pipes it keeps: placed again on pipes they may use
    // (migrate), or ended (end); where migrating finds no pipes, ended.
    enum class Handover { migrate, end };
    Handover reservation_handover = Handover::migrate;
    // This long before a session's pipes go to a reservation, its events
    // say so (SESSION_EVENT_KIND_HANDOVER_DUE).
    std::chrono::seconds handover_warning{30};
    // Control messages are a few hundred bytes; anything far larger is an
    // error or an attack, logged and dropped.
    // A session's config and scene text travel in one message too.
    std::size_t max_message_bytes = 4 * 1024 * 1024;
    // The address render clients reach the server's report inbox at; empty:
    // the endpoint's host (loopback for a wildcard).
    std::string advertise_host;
    // The state store (SQLite): applications, reservations, sessions.
    // Empty: in memory, gone with the process.
    std::filesystem::path state_file;
    // The admin token's key_hash; empty: no caller is the admin but the
    // operator on the control network itself.
    std::string admin_token_hash;
    // The key_hash of a token that may read /metrics and nothing else;
    // empty: only the admin token may.
    std::string metrics_token_hash;
    // Sessions waiting for pipes at most; one more is refused
    // (resource_exhausted), so that waiting costs bounded memory.
    std::size_t max_queued = 64;
    // Per application (the admin is not bound): sessions queued or open,
    // and reservations held; one more is refused, naming the quota.
    std::size_t max_sessions_per_application = 16;
    std::size_t max_reservations_per_application = 16;
    // Pixels per side of any window, the request's or a config's: beyond
    // any display and any GL implementation's limit, far larger sizes would
    // only exhaust the agents' memory. It also sizes the largest message a
    // render client accepts.
    std::uint32_t max_window_side = 16384;
    // Frames in flight a session may ask for; each holds buffers on every
    // render client.
    std::uint32_t max_latency = 8;
    // Threads that make final images files (PNG, JPEG) off the control
    // loop, and frames that may wait for one; beyond, a frame request is
    // refused as unavailable for a moment.
    int encoder_threads = 2;
    std::size_t max_encodings = 64;
};

class ControlServer {
public:
    // Binds the socket; throws std::runtime_error naming the endpoint.
    explicit ControlServer(ControlServerOptions options);
    ~ControlServer();
    ControlServer(const ControlServer&) = delete;
    ControlServer& operator=(const ControlServer&) = delete;

    // The bound endpoint, its port resolved: "tcp://127.0.0.1:45123".
    const std::string& endpoint() const;

    // The bearer tokens this server knows, for the HTTP side to judge a
    // request by before it reads the request's body. This server adds
    // every application's key as it is made.
    std::shared_ptr<const KeyTable> keys() const;

    // Where this process's HTTP side connects; nothing else can.
    ControlLink operator_link() const;

    // Serves while `keep_running` returns true; it is called at least every
    // 100 ms, which lets the caller do its own periodic work there.
    void run(const std::function<bool()>& keep_running);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The endpoint a process on this host connects to for a bound endpoint:
// a wildcard address ("*", "0.0.0.0") becomes loopback.
std::string connectable(const std::string& bound);

}  // namespace tessera::server
