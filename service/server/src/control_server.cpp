#include "tessera/server/control_server.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>
#include <spdlog/spdlog.h>

#include <deque>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <stdexcept>
#include <unordered_map>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "control_impl.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::server {

ControlServer::Impl::Impl(ControlServerOptions o)
    : options(std::move(o)),
      join(join_keys_of(options.join_token)),
      inventory(options.heartbeat_timeout),
      keys(std::make_shared<KeyTable>(options.admin_token_hash, options.metrics_token_hash)),
      store(options.state_file),
      frames(std::make_shared<FrameBroker>(
          FrameBroker::Options{options.encoder_threads, options.max_encodings})) {
    // Agents with the join token; the HTTP side comes over inproc.
    zap.allow(agents_domain, join.agent.public_key, agent_user);
    transport::make_curve_server(socket, join.server, agents_domain);
    transport::make_curve_server(reports, join.server, reports_domain);
    socket.set(zmq::sockopt::linger, 0);
    // Replies to a peer that went away are dropped, not an error.
    socket.set(zmq::sockopt::router_mandatory, false);
    // A hard ceiling above max_message_bytes: what lies between the two
    // is received, logged and dropped; beyond it ZeroMQ cuts the peer
    // off before the bytes fill memory. Only control messages come in
    // here: frames go out, never in.
    socket.set(zmq::sockopt::maxmsgsize,
               static_cast<int64_t>(options.max_message_bytes * 4 + (64 << 10)));
    // What waits for a peer that does not read is bounded too: beyond
    // it, ROUTER drops that peer's messages.
    socket.set(zmq::sockopt::sndhwm, 1000);
    socket.set(zmq::sockopt::rcvhwm, 10000);
    try {
        socket.bind(options.endpoint);
    } catch (const zmq::error_t& e) {
        throw std::runtime_error("control server: cannot bind '" + options.endpoint +
                                 "': " + e.what());
    }
    endpoint = socket.get(zmq::sockopt::last_endpoint);
    operator_socket.set(zmq::sockopt::linger, 0);
    operator_socket.set(zmq::sockopt::router_mandatory, false);
    operator_endpoint = fmt::format("inproc://tessera-control-{}", static_cast<void*>(this));
    operator_socket.bind(operator_endpoint);
    reports.set(zmq::sockopt::linger, 0);
    // Final images come here: the largest window's RGBA8, and its
    // header. A few frames of every session may wait; a sender beyond
    // that blocks, as a render client waits on its latency anyway.
    const std::uint64_t side = options.max_window_side;
    reports.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(side * side * 4 + (64 << 10)));
    reports.set(zmq::sockopt::rcvhwm, 4096);
    const std::string host = host_of(endpoint);
    try {
        reports.bind("tcp://" + host + ":*");
    } catch (const zmq::error_t& e) {
        throw std::runtime_error("control server: cannot bind the report inbox on '" + host +
                                 "': " + e.what());
    }
    const std::string bound = reports.get(zmq::sockopt::last_endpoint);
    const std::string advertised =
        !options.advertise_host.empty()
            ? options.advertise_host
            : (host == "0.0.0.0" || host == "*" ? std::string("127.0.0.1") : host);
    report_endpoint = "tcp://" + advertised + bound.substr(bound.rfind(':'));
    spdlog::info("render clients report to {}", report_endpoint);
    bind_local_reports();
    restore();
}

// Render clients of this host and user report through a private folder,
// without CURVE: final images are most of what comes in. Without the
// folder (no writable runtime folder) they report over TCP like the rest.
void ControlServer::Impl::bind_local_reports() {
    if (local_host.empty()) {
        spdlog::info("render clients report over TCP only: this host has no identity to share");
        return;
    }
    try {
        local_folder.emplace("server");
        local_reports.set(zmq::sockopt::linger, 0);
        local_reports.set(zmq::sockopt::maxmsgsize, reports.get(zmq::sockopt::maxmsgsize));
        local_reports.set(zmq::sockopt::rcvhwm, reports.get(zmq::sockopt::rcvhwm));
        transport::make_plain_server(local_reports, local_reports_domain);
        local_report_endpoint = local_folder->endpoint("reports");
        local_reports.bind(local_report_endpoint);
        spdlog::info("render clients on this host report to {}", local_report_endpoint);
    } catch (const std::exception& e) {
        local_report_endpoint.clear();
        spdlog::warn("render clients report over TCP only: no local report inbox: {}", e.what());
    }
}

// The caller of a message from the HTTP side (which forwards the bearer
// token) or the control network (no credential: the operator). Refuses
// and returns nothing for a credential nobody has.
std::optional<Caller> ControlServer::Impl::caller_of(const zmq::message_t& peer,
                                                     const v1::AgentMessage& message) {
    if (message.credential().empty()) return Caller{true, {}};
    if (auto judged = keys->judge(message.credential()).caller) return *judged;
    refuse(peer, v1::REFUSAL_CODE_UNAUTHENTICATED,
           "the bearer token is neither an application's API key nor the admin token");
    return std::nullopt;
}

bool ControlServer::Impl::admin_only(const zmq::message_t& peer, const Caller& caller,
                                     const char* what) {
    if (caller.admin) return true;
    refuse(
        peer, v1::REFUSAL_CODE_PERMISSION_DENIED,
        std::string(what) + ": only the admin may, not application '" + caller.application + "'");
    return false;
}

void ControlServer::Impl::send_to(const std::string& connection, const v1::AgentMessage& message) {
    const std::string bytes = encode(message);
    socket.send(zmq::buffer(connection), zmq::send_flags::sndmore);
    socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

const Agent* ControlServer::Impl::agent_by_connection(const std::string& connection) const {
    for (const auto& a : inventory.agents()) {
        if (a.connection == connection) return &a;
    }
    return nullptr;
}

const Agent* ControlServer::Impl::agent_by_name(const std::string& name) const {
    for (const auto& a : inventory.agents()) {
        if (a.name == name) return &a;
    }
    return nullptr;
}

void ControlServer::Impl::reply(const zmq::message_t& peer, const v1::AgentMessage& message) {
    const std::string bytes = encode(message);
    answering->send(zmq::buffer(peer.data(), peer.size()), zmq::send_flags::sndmore);
    answering->send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

void ControlServer::Impl::refuse(const zmq::message_t& peer, v1::RefusalCode code,
                                 const std::string& reason, const std::string& field) {
    auto message = envelope();
    message.mutable_refused()->set_code(code);
    message.mutable_refused()->set_reason(utf8(reason));
    message.mutable_refused()->set_field(field);
    reply(peer, message);
}

void ControlServer::Impl::handle(const zmq::message_t& peer, const std::string& sender,
                                 const v1::AgentMessage& message, TimePoint now) {
    const std::string connection(static_cast<const char*>(peer.data()), peer.size());
    const std::string who = preview(connection, 8);
    if (auto error = version_error(message); !error.empty()) {
        spdlog::warn("from peer {}: {}; refused", who, error);
        refuse(peer, v1::REFUSAL_CODE_PROTOCOL_VERSION, error);
        return;
    }
    // Agents speak as agents, the HTTP side as the operator: an agent
    // holds the join token, which makes it no admin.
    const bool from_agent = is_agent_message(message);
    if (sender != (from_agent ? agent_user : operator_user)) {
        spdlog::warn("from peer {} ({}): a message only {} may send; dropped", who,
                     sender.empty() ? "no user" : sender, from_agent ? "an agent" : "the operator");
        return;
    }
    switch (message.body_case()) {
        case v1::AgentMessage::kRegistration: {
            const auto outcome =
                inventory.register_agent(to_registration(message.registration()), connection, now);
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
            admit_queued();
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
        case v1::AgentMessage::kSessionStarted:
            session_started(connection, message.session_started());
            return;
        case v1::AgentMessage::kSessionFailed: {
            const auto& failed = message.session_failed();
            auto found = sessions.find(failed.session_id());
            if (found == sessions.end()) return;
            // Only an agent the session runs on may say it failed.
            const Agent* agent = agent_by_connection(connection);
            const auto& ids = found->second.agents();
            if (!agent || std::find(ids.begin(), ids.end(), agent->id) == ids.end()) {
                spdlog::warn(
                    "from peer {}: session_failed for session {}, which runs on "
                    "other agents; dropped",
                    who, failed.session_id());
                return;
            }
            if (failed.crashed()) {
                render_client_crashed(found->second, *agent, failed.reason());
            } else {
                fail_session(found->second, failed.reason());
            }
            return;
        }
        default:
            break;
    }
    const auto caller = caller_of(peer, message);
    if (!caller) return;
    switch (message.body_case()) {
        case v1::AgentMessage::kOpenSession:
            open_session(peer, *caller, message.open_session());
            return;
        case v1::AgentMessage::kCloseSession:
            close_session(peer, *caller, message.close_session().session_id());
            return;
        case v1::AgentMessage::kRenderFrames: {
            const auto& id = message.render_frames().session_id();
            if (queued_of(*caller, id)) {
                reply_sessions(peer, *caller, id);
                return;
            }
            Session* session = session_of(peer, *caller, id);
            if (!session) return;
            session->request_frames(message.render_frames().count());
            if (session->state() == v1::SESSION_STATE_RUNNING) pump(*session, now);
            reply_sessions(peer, *caller, id);
            return;
        }
        case v1::AgentMessage::kSetCamera:
            set_camera(peer, *caller, message.set_camera(), now);
            return;
        case v1::AgentMessage::kSessionsRequest:
            reply_sessions(peer, *caller, {}, message.sessions_request().history());
            return;
        case v1::AgentMessage::kCreateApplication:
            if (admin_only(peer, *caller, "create an application")) {
                create_application(peer, message.create_application());
            }
            return;
        case v1::AgentMessage::kListApplications:
            if (admin_only(peer, *caller, "list the applications")) list_applications(peer);
            return;
        case v1::AgentMessage::kCreateReservation:
            create_reservation(peer, *caller, message.create_reservation());
            return;
        case v1::AgentMessage::kListReservations:
            list_reservations(peer, *caller);
            return;
        case v1::AgentMessage::kDeleteReservation:
            delete_reservation(peer, *caller, message.delete_reservation().id());
            return;
        case v1::AgentMessage::kStatusRequest: {
            auto answer = envelope();
            *answer.mutable_status_reply() = to_status(inventory.agents(), now);
            if (!caller->admin) hide_others(*answer.mutable_status_reply(), *caller);
            reply(peer, answer);
            return;
        }
        default: {
            const auto* field = v1::AgentMessage::descriptor()->FindFieldByNumber(
                static_cast<int>(message.body_case()));
            spdlog::warn("from peer {}: a {} message, which only the server sends; dropped", who,
                         field ? field->name() : std::string("bodiless"));
            return;
        }
    }
}

// One message of `from`: the agents' socket, whose senders ZAP named,
// or the operator's, whose sender is this process's HTTP side.
void ControlServer::Impl::receive_one(zmq::socket_t& from, TimePoint now) {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(from, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
        return;
    }
    const Answering to_sender(*this, from);
    // The ROUTER puts the peer's identity first; a DEALER peer sends the
    // message as the one part after it.
    if (parts.size() != 2) {
        std::size_t bytes = 0;
        for (std::size_t i = 1; i < parts.size(); ++i) bytes += parts[i].size();
        spdlog::warn("from peer {}: malformed message: {} parts ({} bytes), expected 1; dropped",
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
    const std::string sender =
        &from == &operator_socket ? std::string(operator_user) : transport::sender_of(parts[1]);
    handle(parts[0], sender, std::get<v1::AgentMessage>(decoded), now);
}

ControlServer::ControlServer(ControlServerOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}

ControlServer::~ControlServer() = default;

const std::string& ControlServer::endpoint() const { return impl_->endpoint; }

std::shared_ptr<const KeyTable> ControlServer::keys() const { return impl_->keys; }

ControlLink ControlServer::operator_link() const {
    return {&impl_->context, impl_->operator_endpoint, impl_->frames};
}

void ControlServer::run(const std::function<bool()>& keep_running) {
    zmq::pollitem_t items[] = {{impl_->socket.handle(), 0, ZMQ_POLLIN, 0},
                               {impl_->reports.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, impl_->frames->watch_fd(), ZMQ_POLLIN, 0},
                               {impl_->operator_socket.handle(), 0, ZMQ_POLLIN, 0},
                               {impl_->local_reports.handle(), 0, ZMQ_POLLIN, 0}};
    const auto drain_control = [&] {
        while (impl_->socket.get(zmq::sockopt::events) & ZMQ_POLLIN) {
            impl_->receive_one(impl_->socket, Clock::now());
        }
    };
    const auto drain_operator = [&] {
        while (impl_->operator_socket.get(zmq::sockopt::events) & ZMQ_POLLIN) {
            impl_->receive_one(impl_->operator_socket, Clock::now());
        }
    };
    while (keep_running()) {
        try {
            zmq::poll(items, 5, impl_->wait_before(Clock::now()));
            // Drain what is there before looking at the clock again, so a
            // burst of heartbeats does not make their senders look late.
            drain_control();
            for (zmq::socket_t* inbox : {&impl_->reports, &impl_->local_reports}) {
                while (inbox->get(zmq::sockopt::events) & ZMQ_POLLIN) {
                    impl_->receive_report(*inbox);
                }
            }
            if (items[2].revents & ZMQ_POLLIN) impl_->watches_told(Clock::now());
            drain_operator();
            // Heartbeats that came meanwhile are heard before any agent
            // is judged silent.
            drain_control();
        } catch (const zmq::error_t& e) {
            if (e.num() != EINTR) throw;
        }
        const auto lost = impl_->inventory.expire(Clock::now());
        for (const auto& agent : lost) {
            spdlog::warn("'{}' ({}) on '{}' lost: no message for more than {} ms", agent.name,
                         agent.id, agent.host, impl_->options.heartbeat_timeout.count());
        }
        impl_->agents_lost(lost);
        impl_->frames_overdue(Clock::now());
        impl_->send_due_frames(Clock::now());
        impl_->tick(Clock::now());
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
