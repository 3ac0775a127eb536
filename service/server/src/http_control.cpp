#include "tessera/server/http_control.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tessera/server/api_error.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {

// The largest reply: a listing of every session with its frames' history.
constexpr std::size_t max_reply_bytes = 64u << 20;

// How often a waiting call looks up to see whether the server stops.
constexpr std::chrono::milliseconds stop_check{100};

ControlChannel::ControlChannel(ControlLink link) : link_(std::move(link)) {
    if (!link_.context)
        throw std::invalid_argument("control channel: no control server to speak to");
}

ControlChannel::~ControlChannel() = default;

void ControlChannel::shutdown() { stopping_.store(true); }

tessera::v1::AgentMessage ControlChannel::call(tessera::v1::AgentMessage message,
                                  std::chrono::milliseconds timeout) const {
    try {
        return exchange(std::move(message), timeout);
    } catch (const zmq::error_t& e) {
        throw ApiError(ApiCode::unavailable,
                       fmt::format("control server '{}': {}", link_.endpoint, e.what()));
    }
}

tessera::v1::AgentMessage ControlChannel::exchange(tessera::v1::AgentMessage message,
                                      std::chrono::milliseconds timeout) const {
    message.set_protocol_version(envelope().protocol_version());
    if (stopping_.load()) {
        throw ApiError(ApiCode::unavailable, "control server: stopping");
    }
    zmq::socket_t socket{*link_.context, zmq::socket_type::dealer};
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(link_.endpoint);
    socket.send(zmq::buffer(encode(message)), zmq::send_flags::none);
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (zmq::poll(items, 1, std::min(stop_check, timeout)) == 0) {
        if (stopping_.load()) throw ApiError(ApiCode::unavailable, "control server: stopping");
        if (std::chrono::steady_clock::now() >= deadline) {
            throw ApiError(ApiCode::unavailable,
                           fmt::format("control server '{}': no reply within {} ms", link_.endpoint,
                                       timeout.count()));
        }
    }
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(socket, std::back_inserter(parts), zmq::recv_flags::dontwait) ||
        parts.size() != 1) {
        throw ApiError(ApiCode::internal,
                       fmt::format("control server '{}': a reply of {} parts, expected 1",
                                   link_.endpoint, parts.size()));
    }
    auto decoded = decode(parts.front().to_string_view(), max_reply_bytes);
    if (const auto* error = std::get_if<std::string>(&decoded)) {
        throw ApiError(ApiCode::internal,
                       fmt::format("control server '{}': {}", link_.endpoint, *error));
    }
    auto reply = std::move(std::get<tessera::v1::AgentMessage>(decoded));
    if (reply.has_refused()) throw from_refusal(reply.refused());
    return reply;
}

}  // namespace tessera::server
