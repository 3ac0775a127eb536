#include "tessera/server/control_server.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tessera/server/inventory.hpp"
#include "tessera/server/protocol.hpp"

namespace tessera::server {
namespace v1 = tessera::v1;

namespace {

constexpr std::chrono::milliseconds poll_period{100};

v1::RefusalCode refusal_code(Refusal refusal) {
    switch (refusal) {
        case Refusal::invalid_registration:
            return v1::REFUSAL_CODE_INVALID_REGISTRATION;
        case Refusal::name_taken:
            return v1::REFUSAL_CODE_NAME_TAKEN;
        case Refusal::unknown_agent:
            return v1::REFUSAL_CODE_UNKNOWN_AGENT;
        case Refusal::pipe_taken:
            return v1::REFUSAL_CODE_UNSPECIFIED;
    }
    return v1::REFUSAL_CODE_UNSPECIFIED;
}

}  // namespace

struct ControlServer::Impl {
    ControlServerOptions options;
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::router};
    std::string endpoint;
    Inventory inventory;

    explicit Impl(ControlServerOptions o)
        : options(std::move(o)), inventory(options.heartbeat_timeout) {
        socket.set(zmq::sockopt::linger, 0);
        // Replies to a peer that went away are dropped, not an error.
        socket.set(zmq::sockopt::router_mandatory, false);
        // A hard ceiling far above max_message_bytes: what lies between the
        // two is received, logged and dropped; beyond it ZeroMQ cuts the peer
        // off before the bytes fill memory.
        socket.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(std::max<std::size_t>(
                                                 options.max_message_bytes * 256, 16u << 20)));
        try {
            socket.bind(options.endpoint);
        } catch (const zmq::error_t& e) {
            throw std::runtime_error("control server: cannot bind '" + options.endpoint +
                                     "': " + e.what());
        }
        endpoint = socket.get(zmq::sockopt::last_endpoint);
    }

    void reply(const zmq::message_t& peer, const v1::AgentMessage& message) {
        const std::string bytes = encode(message);
        socket.send(zmq::buffer(peer.data(), peer.size()), zmq::send_flags::sndmore);
        socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    }

    void refuse(const zmq::message_t& peer, v1::RefusalCode code, const std::string& reason) {
        auto message = envelope();
        message.mutable_refused()->set_code(code);
        message.mutable_refused()->set_reason(reason);
        reply(peer, message);
    }

    void handle(const zmq::message_t& peer, const v1::AgentMessage& message, TimePoint now) {
        const std::string connection(static_cast<const char*>(peer.data()), peer.size());
        const std::string who = preview(connection, 8);
        if (auto error = version_error(message); !error.empty()) {
            spdlog::warn("from peer {}: {}; refused", who, error);
            refuse(peer, v1::REFUSAL_CODE_PROTOCOL_VERSION, error);
            return;
        }
        switch (message.body_case()) {
            case v1::AgentMessage::kRegistration: {
                const auto outcome = inventory.register_agent(
                    to_registration(message.registration()), connection, now);
                if (!outcome.accepted()) {
                    spdlog::warn("from peer {}: register refused: {}", who, outcome.message);
                    refuse(peer, refusal_code(*outcome.refusal), outcome.message);
                    return;
                }
                spdlog::info("{}", outcome.message);
                auto answer = envelope();
                answer.mutable_registered()->set_agent_id(outcome.agent_id);
                answer.mutable_registered()->set_heartbeat_interval_ms(
                    static_cast<std::uint32_t>(options.heartbeat_interval.count()));
                reply(peer, answer);
                return;
            }
            case v1::AgentMessage::kHeartbeat: {
                const auto outcome =
                    inventory.heartbeat(message.heartbeat().agent_id(), connection, now);
                if (!outcome.accepted()) {
                    spdlog::warn("from peer {}: {}", who, outcome.message);
                    refuse(peer, refusal_code(*outcome.refusal), outcome.message);
                }
                return;
            }
            case v1::AgentMessage::kLeave: {
                const auto outcome = inventory.leave(message.leave().agent_id(), connection);
                if (outcome.accepted()) {
                    spdlog::info("{}", outcome.message);
                } else {
                    spdlog::warn("from peer {}: {}", who, outcome.message);
                }
                return;
            }
            case v1::AgentMessage::kStatusRequest: {
                auto answer = envelope();
                *answer.mutable_status_reply() = to_status(inventory.agents(), now);
                reply(peer, answer);
                return;
            }
            default:
                spdlog::warn("from peer {}: a {} message, which only the server sends; dropped",
                             who,
                             v1::AgentMessage::descriptor()
                                 ->FindFieldByNumber(static_cast<int>(message.body_case()))
                                 ->name());
                return;
        }
    }

    void receive_one(TimePoint now) {
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(socket, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
            return;
        }
        // The ROUTER puts the peer's identity first; a DEALER peer sends the
        // message as the one part after it.
        if (parts.size() != 2) {
            std::size_t bytes = 0;
            for (std::size_t i = 1; i < parts.size(); ++i) bytes += parts[i].size();
            spdlog::warn(
                "from peer {}: malformed message: {} parts ({} bytes), expected 1; dropped",
                preview(parts.empty() ? std::string_view{} : parts[0].to_string_view(), 8),
                parts.size() - 1, bytes);
            return;
        }
        const auto decoded = decode(parts[1].to_string_view(), options.max_message_bytes);
        if (const auto* error = std::get_if<std::string>(&decoded)) {
            spdlog::warn("from peer {}: {}, starting {}; dropped",
                         preview(parts[0].to_string_view(), 8), *error,
                         preview(parts[1].to_string_view()));
            return;
        }
        handle(parts[0], std::get<v1::AgentMessage>(decoded), now);
    }
};

ControlServer::ControlServer(ControlServerOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}

ControlServer::~ControlServer() = default;

const std::string& ControlServer::endpoint() const { return impl_->endpoint; }

void ControlServer::run(const std::function<bool()>& keep_running) {
    zmq::pollitem_t items[] = {{impl_->socket.handle(), 0, ZMQ_POLLIN, 0}};
    while (keep_running()) {
        try {
            zmq::poll(items, 1, poll_period);
            // Drain what is there before looking at the clock again, so a
            // burst of heartbeats does not make their senders look late.
            while (impl_->socket.get(zmq::sockopt::events) & ZMQ_POLLIN) {
                impl_->receive_one(Clock::now());
            }
        } catch (const zmq::error_t& e) {
            if (e.num() != EINTR) throw;
        }
        for (const auto& agent : impl_->inventory.expire(Clock::now())) {
            spdlog::warn("'{}' ({}) on '{}' lost: no message for more than {} ms", agent.name,
                         agent.id, agent.host, impl_->options.heartbeat_timeout.count());
        }
    }
}

std::string connectable(const std::string& bound) {
    for (const std::string wildcard : {"tcp://0.0.0.0:", "tcp://*:"}) {
        if (bound.rfind(wildcard, 0) == 0) {
            return "tcp://127.0.0.1:" + bound.substr(wildcard.size());
        }
    }
    return bound;
}

}  // namespace tessera::server
