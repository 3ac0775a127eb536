#include "tessera/agent/agent.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <zmq.hpp>

#include "tessera/agent/render_client.hpp"
#include "tessera/agent/render_client_process.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/v1/agent.pb.h"

namespace tessera::agent {
namespace v1 = tessera::v1;

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds poll_period{100};
constexpr std::uint32_t protocol_version = v1::AgentProtocolVersion_MAX;
// Server messages are a status reply at most; this bounds what a peer that
// is no tessera-server can make the agent allocate.
constexpr std::int64_t max_message_bytes = 16 << 20;

v1::PipeBackend backend_value(const std::string& name) {
    if (name == "egl") return v1::PIPE_BACKEND_EGL;
    if (name == "osmesa") return v1::PIPE_BACKEND_OSMESA;
    if (name == "glfw") return v1::PIPE_BACKEND_GLFW;
    if (name == "synthetic") return v1::PIPE_BACKEND_SYNTHETIC;
    return v1::PIPE_BACKEND_UNSPECIFIED;
}

v1::AgentMessage envelope() {
    v1::AgentMessage message;
    message.set_protocol_version(protocol_version);
    return message;
}

class Session {
public:
    explicit Session(const AgentOptions& options) : options_(options) {
        socket_.set(zmq::sockopt::linger, 1000);
        // Queue nothing for a server that is not connected: a register or
        // heartbeat sent into the void is replaced by the next one anyway.
        socket_.set(zmq::sockopt::immediate, 1);
        socket_.set(zmq::sockopt::maxmsgsize, max_message_bytes);
        if (options.join_token.empty()) {
            throw std::invalid_argument("agent '" + options.name +
                                        "': no join token (--join-token or TESSERA_JOIN_TOKEN)");
        }
        const auto keys = transport::join_keys(options.join_token);
        transport::make_curve_client(socket_, keys.agent, keys.server.public_key);
        try {
            socket_.connect(options.server);
        } catch (const zmq::error_t& e) {
            throw std::runtime_error("agent '" + options.name + "': cannot connect to '" +
                                     options.server + "': " + e.what());
        }
        auto* registration = register_.mutable_registration();
        registration->set_name(options.name);
        registration->set_host(options.host);
        for (const auto& pipe : options.pipes) {
            auto* offer = registration->add_pipes();
            offer->set_index(static_cast<std::uint32_t>(pipe.index));
            offer->set_backend(backend_value(pipe.backend));
            offer->set_gl_version(pipe.gl_version);
            offer->set_gl_renderer(pipe.gl_renderer);
            offer->set_memory_bytes(pipe.memory_bytes);
        }
        top_up_spares();
    }

    void run(const std::function<bool()>& keep_running) {
        zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
        while (keep_running()) {
            const auto now = Clock::now();
            if (now >= next_send_) send_due(now);
            const auto until_send =
                std::chrono::duration_cast<std::chrono::milliseconds>(next_send_ - now);
            try {
                zmq::poll(items, 1,
                          std::clamp(until_send, std::chrono::milliseconds(1), poll_period));
            } catch (const zmq::error_t& e) {
                if (e.num() != EINTR) throw;
            }
            zmq::message_t part;
            while (socket_.recv(part, zmq::recv_flags::dontwait)) handle(part);
            watch_clients();
        }
        clients_.clear();
        stopping_.clear();
        spares_.clear();
        if (agent_id_) {
            auto leave = envelope();
            leave.mutable_leave()->set_agent_id(*agent_id_);
            send(leave);
            spdlog::info("agent '{}': left {} as {}", options_.name, options_.server, *agent_id_);
        }
    }

private:
    void send(const v1::AgentMessage& message) {
        const std::string bytes = message.SerializeAsString();
        // Not connected: dropped, the next register or heartbeat follows.
        (void)socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    }

    void send_due(Clock::time_point now) {
        if (agent_id_) {
            auto heartbeat = envelope();
            heartbeat.mutable_heartbeat()->set_agent_id(*agent_id_);
            send(heartbeat);
            next_send_ = now + interval_;
        } else {
            send(register_);
            next_send_ = now + options_.register_retry;
        }
    }

    void handle(const zmq::message_t& part) {
        v1::AgentMessage message;
        if (part.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
            !message.ParseFromArray(part.data(), static_cast<int>(part.size()))) {
            spdlog::warn("agent '{}': dropped {} bytes from {} that are no AgentMessage",
                         options_.name, part.size(), options_.server);
            return;
        }
        if (message.has_registered()) {
            const auto& registered = message.registered();
            if (agent_id_ != registered.agent_id()) {
                spdlog::info("agent '{}': registered with {} as {}, heartbeat every {} ms",
                             options_.name, options_.server, registered.agent_id(),
                             registered.heartbeat_interval_ms());
            }
            agent_id_ = registered.agent_id();
            interval_ = std::chrono::milliseconds(
                std::max<std::uint32_t>(registered.heartbeat_interval_ms(), 10));
            next_send_ = Clock::now() + interval_;
            return;
        }
        if (message.has_start_session()) {
            start(message.start_session());
            return;
        }
        if (message.has_stop_session()) {
            const auto& stop = message.stop_session();
            auto found = clients_.find(stop.session_id());
            if (found != clients_.end()) {
                found->second.render->stop();
                stopping_.push_back(std::move(found->second.render));
                clients_.erase(found);
                spdlog::info("agent '{}': session {} stopped: {}", options_.name, stop.session_id(),
                             stop.reason());
                top_up_spares();
            }
            return;
        }
        if (message.has_refused()) {
            const auto& refused = message.refused();
            switch (refused.code()) {
                case v1::REFUSAL_CODE_PROTOCOL_VERSION:
                case v1::REFUSAL_CODE_INVALID_REGISTRATION:
                    throw Refused("agent '" + options_.name + "': " + options_.server +
                                  " refused: " + refused.reason());
                case v1::REFUSAL_CODE_UNKNOWN_AGENT:
                    spdlog::info("agent '{}': {}; registering again", options_.name,
                                 refused.reason());
                    // A server that does not know this agent (it restarted)
                    // knows none of its sessions either: it starts them
                    // again where it resumes them.
                    stop_all("the server no longer knows this agent");
                    agent_id_.reset();
                    next_send_ = Clock::now();
                    return;
                default:
                    spdlog::warn("agent '{}': {}; retrying in {} ms", options_.name,
                                 refused.reason(), options_.register_retry.count());
                    agent_id_.reset();
                    next_send_ = Clock::now() + options_.register_retry;
                    return;
            }
        }
        spdlog::warn("agent '{}': dropped an unexpected message (body {}) from {}", options_.name,
                     static_cast<int>(message.body_case()), options_.server);
    }

    void stop_all(const std::string& reason) {
        for (auto& [id, client] : clients_) {
            client.render->stop();
            stopping_.push_back(std::move(client.render));
            spdlog::info("agent '{}': session {} stopped: {}", options_.name, id, reason);
        }
        clients_.clear();
    }

    void start(const v1::StartSession& start) {
        const std::string& id = start.session_id();
        if (clients_.count(id)) {
            spdlog::warn("agent '{}': session {} is already running here; start ignored",
                         options_.name, id);
            return;
        }
        RenderClientOptions client;
        client.agent_name = options_.name;
        client.backend = options_.pipes.empty() ? "egl" : options_.pipes.front().backend;
        client.advertise_host =
            options_.advertise_host.empty() ? options_.host : options_.advertise_host;
        client.shared_memory = options_.shared_memory;
        client.start = start;
        try {
            auto process = take_spare();
            process->launch(client);
            clients_.emplace(id, Client{std::move(process), false});
            spdlog::info("agent '{}': session {} starting ({} pipe(s))", options_.name, id,
                         start.pipes_size());
        } catch (const std::exception& e) {
            auto failed = envelope();
            failed.mutable_session_failed()->set_session_id(id);
            failed.mutable_session_failed()->set_reason(e.what());
            send(failed);
        }
    }

    // A render client process started ahead, waiting for its session, or
    // a new one where none is left.
    std::unique_ptr<RenderClientProcess> take_spare() {
        std::erase_if(spares_, [](const auto& spare) {
            return spare->state() != RenderClient::State::starting;
        });
        if (spares_.empty()) return std::make_unique<RenderClientProcess>(options_.render_client);
        // The oldest: the likeliest to have loaded already.
        auto spare = std::move(spares_.front());
        spares_.erase(spares_.begin());
        return spare;
    }

    // One spare a pipe: every session the agent serves (one pipe each at
    // least) may start again at once after a fault elsewhere, and none
    // waits for an executable to load. Started once no session's render
    // client loads its scene, not beside it.
    void top_up_spares() {
        if (options_.render_client.empty()) return;
        const bool loading = std::any_of(clients_.begin(), clients_.end(),
                                         [](const auto& entry) { return !entry.second.announced; });
        if (loading) return;
        const std::size_t wanted = std::max<std::size_t>(options_.pipes.size(), 1);
        while (spares_.size() < wanted) {
            try {
                spares_.push_back(std::make_unique<RenderClientProcess>(options_.render_client));
            } catch (const std::exception& e) {
                spdlog::warn("agent '{}': no spare render client: {}", options_.name, e.what());
                return;
            }
        }
    }

    // Tells the server when a render client is ready or gave up, and lets
    // go of the stopped ones once their threads ended.
    void watch_clients() {
        std::erase_if(stopping_, [](const auto& client) { return client->stopped(); });
        bool changed = false;
        for (auto it = clients_.begin(); it != clients_.end();) {
            auto& [id, client] = *it;
            const auto state = client.render->state();
            if (state == RenderClient::State::ready && !client.announced) {
                auto started = envelope();
                auto* said = started.mutable_session_started();
                said->set_session_id(id);
                said->set_inbox_endpoint(client.render->inbox());
                said->set_local_inbox_endpoint(client.render->local_inbox());
                said->set_host(client.render->host());
                send(started);
                client.announced = true;
                changed = true;
            }
            if (state == RenderClient::State::failed) {
                auto failed = envelope();
                failed.mutable_session_failed()->set_session_id(id);
                failed.mutable_session_failed()->set_reason("agent '" + options_.name +
                                                            "': " + client.render->failure());
                failed.mutable_session_failed()->set_crashed(client.render->crashed());
                if (client.render->crashed()) {
                    spdlog::warn("agent '{}': session {}: {}", options_.name, id,
                                 client.render->failure());
                }
                send(failed);
                it = clients_.erase(it);
                changed = true;
                continue;
            }
            ++it;
        }
        if (changed) top_up_spares();
    }

    struct Client {
        std::unique_ptr<RenderClientProcess> render;
        bool announced = false;
    };

    const AgentOptions& options_;
    std::map<std::string, Client> clients_;  // by session id
    std::vector<std::unique_ptr<RenderClientProcess>> stopping_;
    // Started ahead (their executable and libraries loaded), so that a
    // session's start, and its start again after a fault, does not wait
    // for them.
    std::vector<std::unique_ptr<RenderClientProcess>> spares_;
    zmq::context_t context_{1};
    zmq::socket_t socket_{context_, zmq::socket_type::dealer};
    v1::AgentMessage register_ = envelope();
    std::optional<std::string> agent_id_;
    std::chrono::milliseconds interval_{500};
    Clock::time_point next_send_{};
};

}  // namespace

void run_agent(const AgentOptions& options, const std::function<bool()>& keep_running) {
    Session session(options);
    session.run(keep_running);
}

std::vector<PipeOffer> host_pipes(int count, const std::string& backend) {
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long page_size = sysconf(_SC_PAGE_SIZE);
    const std::uint64_t memory =
        pages > 0 && page_size > 0
            ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size)
            : 0;
    std::vector<PipeOffer> pipes;
    for (int i = 0; i < count; ++i) {
        pipes.push_back(PipeOffer{
            i, backend, {}, {}, count > 0 ? memory / static_cast<std::uint64_t>(count) : 0});
    }
    return pipes;
}

std::string this_host() {
    char name[256] = {};
    if (gethostname(name, sizeof(name) - 1) != 0 || name[0] == '\0') return "localhost";
    return name;
}

}  // namespace tessera::agent
