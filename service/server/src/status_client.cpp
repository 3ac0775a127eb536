#include "tessera/server/status_client.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <zmq.hpp>

#include "tessera/server/protocol.hpp"

namespace tessera::server {

tessera::v1::StatusReply query_status(const std::string& endpoint,
                                      std::chrono::milliseconds timeout) {
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::dealer};
    socket.set(zmq::sockopt::linger, 0);
    try {
        socket.connect(endpoint);
    } catch (const zmq::error_t& e) {
        throw std::runtime_error(
            fmt::format("status: cannot connect to '{}': {}", endpoint, e.what()));
    }
    auto request = envelope();
    request.mutable_status_request();
    socket.send(zmq::buffer(encode(request)), zmq::send_flags::none);

    const auto deadline = std::chrono::steady_clock::now() + timeout;
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0 || zmq::poll(items, 1, left) == 0) {
            throw std::runtime_error(
                fmt::format("status: no reply from '{}' within {} ms", endpoint, timeout.count()));
        }
        zmq::message_t part;
        if (!socket.recv(part, zmq::recv_flags::dontwait)) continue;
        const auto decoded = decode(part.to_string_view(), 64u << 20);
        if (const auto* error = std::get_if<std::string>(&decoded)) {
            throw std::runtime_error(fmt::format("status: from '{}': {}", endpoint, *error));
        }
        const auto& message = std::get<tessera::v1::AgentMessage>(decoded);
        if (message.has_refused()) {
            throw std::runtime_error(
                fmt::format("status: '{}' refused: {}", endpoint, message.refused().reason()));
        }
        if (!message.has_status_reply()) {
            throw std::runtime_error(
                fmt::format("status: from '{}': expected a status reply, got body {}", endpoint,
                            static_cast<int>(message.body_case())));
        }
        return message.status_reply();
    }
}

}  // namespace tessera::server
