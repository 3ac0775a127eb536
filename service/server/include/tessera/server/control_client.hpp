// One request to a server's control endpoint and its reply: what the
// `tessera` CLI's status, submit, frame, sessions and close do.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "tessera/v1/agent.pb.h"

namespace tessera::server {

struct ControlReply {
    tessera::v1::AgentMessage message;
    std::vector<std::string> parts;  // what follows the message (a frame's PNG)
};

// Sends `request` and waits for the reply. Throws std::runtime_error naming
// the endpoint and `what` when none comes within `timeout`, when the reply
// is no message, or when the server refuses (with its reason).
ControlReply request(const std::string& endpoint, const tessera::v1::AgentMessage& request,
                     std::chrono::milliseconds timeout, const std::string& what);

}  // namespace tessera::server
