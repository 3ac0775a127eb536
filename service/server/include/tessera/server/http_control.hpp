// How the HTTP side reaches the control loop: each call is one control
// message over the control endpoint, on a DEALER socket of its own, so that
// the sessions and the inventory stay the control loop's alone. Refusals and
// silence come back as ApiErrors.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "tessera/server/control_client.hpp"
#include "tessera/v1/agent.pb.h"

namespace tessera::server {

class ControlChannel {
public:
    explicit ControlChannel(std::string endpoint);
    ~ControlChannel();
    ControlChannel(const ControlChannel&) = delete;
    ControlChannel& operator=(const ControlChannel&) = delete;

    // Sends `message` (its protocol version set here) and waits up to
    // `timeout` for the reply. Safe to call from many threads at once.
    // Throws ApiError: the refusal's code, or unavailable when no reply
    // comes in time.
    ControlReply call(tessera::v1::AgentMessage message, std::chrono::milliseconds timeout) const;

    // Ends the calls waiting and every later one with unavailable: the
    // server is stopping.
    void shutdown();

    const std::string& endpoint() const { return endpoint_; }

private:
    ControlReply exchange(tessera::v1::AgentMessage message,
                          std::chrono::milliseconds timeout) const;

    struct Sockets;
    std::string endpoint_;
    std::unique_ptr<Sockets> sockets_;
};

}  // namespace tessera::server
