// How the HTTP side reaches the control loop: each call is one control
// message over the server's inproc link, on a DEALER socket of its own, so
// that the sessions and the inventory stay the control loop's alone. No
// pixels pass this way: frames come from the frame broker (ControlLink).
// Refusals and silence come back as ApiErrors.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "tessera/server/control_server.hpp"
#include "tessera/v1/agent.pb.h"

namespace tessera::server {

class ControlChannel {
public:
    // `link`: ControlServer::operator_link(), of a server that outlives this.
    explicit ControlChannel(ControlLink link);
    ~ControlChannel();
    ControlChannel(const ControlChannel&) = delete;
    ControlChannel& operator=(const ControlChannel&) = delete;

    // Sends `message` (its protocol version set here) and waits up to
    // `timeout` for the reply. Safe to call from many threads at once.
    // Throws ApiError: the refusal's code, or unavailable when no reply
    // comes in time.
    tessera::v1::AgentMessage call(tessera::v1::AgentMessage message,
                                   std::chrono::milliseconds timeout) const;

    // Ends the calls waiting and every later one with unavailable: the
    // server is stopping.
    void shutdown();

    const std::string& endpoint() const { return link_.endpoint; }

private:
    tessera::v1::AgentMessage exchange(tessera::v1::AgentMessage message,
                                       std::chrono::milliseconds timeout) const;

    ControlLink link_;
    std::atomic<bool> stopping_{false};
};

}  // namespace tessera::server
