#include "tessera/server/control_client.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tessera/server/protocol.hpp"

namespace tessera::server {

ControlReply request(const std::string& endpoint, const tessera::v1::AgentMessage& message,
                     std::chrono::milliseconds timeout, const std::string& what) {
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::dealer};
    socket.set(zmq::sockopt::linger, 0);
    try {
        socket.connect(endpoint);
    } catch (const zmq::error_t& e) {
        throw std::runtime_error(
            fmt::format("{}: cannot connect to '{}': {}", what, endpoint, e.what()));
    }
    socket.send(zmq::buffer(encode(message)), zmq::send_flags::none);

    const auto deadline = std::chrono::steady_clock::now() + timeout;
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0 || zmq::poll(items, 1, left) == 0) {
            throw std::runtime_error(fmt::format("{}: no reply from '{}' within {} ms", what,
                                                 endpoint, timeout.count()));
        }
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(socket, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
            continue;
        }
        const auto decoded = decode(parts.front().to_string_view(), 64u << 20);
        if (const auto* error = std::get_if<std::string>(&decoded)) {
            throw std::runtime_error(fmt::format("{}: from '{}': {}", what, endpoint, *error));
        }
        ControlReply reply{std::get<tessera::v1::AgentMessage>(decoded), {}};
        if (reply.message.has_refused()) {
            throw std::runtime_error(fmt::format("{}: '{}' refused: {}", what, endpoint,
                                                 reply.message.refused().reason()));
        }
        for (std::size_t i = 1; i < parts.size(); ++i) reply.parts.push_back(parts[i].to_string());
        return reply;
    }
}

}  // namespace tessera::server
