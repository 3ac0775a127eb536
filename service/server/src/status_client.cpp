#include "tessera/server/status_client.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "tessera/server/control_client.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {

tessera::v1::StatusReply query_status(const std::string& endpoint,
                                      std::chrono::milliseconds timeout) {
    auto message = envelope();
    message.mutable_status_request();
    const auto reply = request(endpoint, message, timeout, "status");
    if (!reply.message.has_status_reply()) {
        throw std::runtime_error(
            fmt::format("status: from '{}': expected a status reply, got body {}", endpoint,
                        static_cast<int>(reply.message.body_case())));
    }
    return reply.message.status_reply();
}

}  // namespace tessera::server
