// Asking a running server for its inventory: the `tessera status` query.
#pragma once

#include <chrono>
#include <string>

#include "tessera/v1/agent.pb.h"

namespace tessera::server {

// Sends a StatusRequest to the server's control endpoint and waits for the
// reply; throws std::runtime_error naming the endpoint when none comes
// within `timeout`, or when the server refuses.
tessera::v1::StatusReply query_status(const std::string& endpoint,
                                      std::chrono::milliseconds timeout);

}  // namespace tessera::server
