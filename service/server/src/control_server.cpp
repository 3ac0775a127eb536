#include "tessera/server/control_server.hpp"

#include <spdlog/spdlog.h>

#include <deque>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/validate.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/server/frame_encoding.hpp"
#include "tessera/server/inventory.hpp"
#include "tessera/server/placement.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/server/session.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/message.hpp"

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

// Equalizer's default config latency: one frame may be under way while
// the next is planned.
constexpr std::uint32_t default_latency = 1;
// A frame request waits at most this long for a newer frame.
constexpr std::chrono::milliseconds max_frame_wait{60000};
// Render clients that do not accept a task within this are gone.
constexpr int task_send_timeout_ms = 5000;

std::string host_of(const std::string& endpoint) {
    const auto scheme = endpoint.find("://");
    const auto colon = endpoint.rfind(':');
    if (scheme == std::string::npos || colon == std::string::npos || colon <= scheme + 3) {
        return {};
    }
    return endpoint.substr(scheme + 3, colon - scheme - 3);
}

// Everything a session needs checked before any pipe is held: the config
// parses, validates and plans; the scene parses and has the camera asked
// for. Throws with the place of the fault.
SessionSetup make_setup(const v1::OpenSession& request) {
    SessionSetup setup;
    setup.request = request;
    const std::string config_name =
        request.config_name().empty() ? "config" : request.config_name();
    setup.config = core::parse_config(request.config_text(), config_name);
    core::validate(setup.config);
    if (setup.config.configs.empty()) throw std::invalid_argument(config_name + ": no config");
    const std::string scene_name = request.scene_name().empty() ? "scene" : request.scene_name();
    const render::Scene scene =
        render::parse_scene(request.scene_json(), scene_name, request.scene_directory());
    setup.camera = request.camera_preset().empty() ? scene.cameras.front().camera
                                                   : scene.camera(request.camera_preset());
    for (const auto& codec : {request.color_codec(), request.depth_codec()}) {
        if (!codec.empty()) (void)composite::parse_codec_spec(codec);
    }
    if ((request.width() == 0) != (request.height() == 0)) {
        throw std::invalid_argument("width " + std::to_string(request.width()) + " and height " +
                                    std::to_string(request.height()) +
                                    ": expected both set or neither");
    }
    const auto& config = setup.config.configs.front();
    setup.latency = request.has_latency()
                        ? request.latency()
                        : static_cast<std::uint32_t>(config.latency.value_or(default_latency));
    // Planned once here so that a config the planner refuses is refused now.
    core::PlanRequest plan;
    plan.camera = setup.camera;
    if (request.width() > 0) {
        plan.window = core::PixelViewport{0, 0, int(request.width()), int(request.height())};
    }
    (void)core::plan_frame(setup.config, plan);
    return setup;
}

// A published final image as the file a request asks for: decoded and
// encoded once per format, however many viewers ask.
std::shared_ptr<const std::vector<std::uint8_t>> file_of(const Published& published,
                                                         const v1::FrameRequest& request) {
    const bool jpeg = request.format() == "jpeg";
    if (!jpeg && !request.format().empty() && request.format() != "png") {
        throw std::invalid_argument("format \"" + request.format() + "\", expected png or jpeg");
    }
    const int quality = request.quality() == 0 ? 90 : int(request.quality());
    auto& file = published.files[jpeg ? "jpeg:" + std::to_string(quality) : "png"];
    if (!file) {
        const auto& encoded = *published.image;
        transport::FrameExpectations expected;
        const auto& v = encoded.header.viewport();
        expected.destination = {0, 0, v.w(), v.h()};
        expected.color_formats = {composite::ColorFormat::rgba8};
        const composite::Image image = transport::decode_frame(encoded, expected);
        file = std::make_shared<const std::vector<std::uint8_t>>(jpeg ? encode_jpeg(image, quality)
                                                                      : encode_png(image));
    }
    return file;
}

}  // namespace

struct ControlServer::Impl {
    ControlServerOptions options;
    zmq::context_t context{1};
    zmq::socket_t socket{context, zmq::socket_type::router};
    std::string endpoint;
    Inventory inventory;

    // Output of the render clients: final images and frame reports.
    zmq::socket_t reports{context, zmq::socket_type::pull};
    std::string report_endpoint;

    std::map<std::string, Session> sessions;
    // Per session, per agent id: the socket to its render client's inbox.
    std::map<std::string, std::map<std::string, zmq::socket_t>> task_sockets;
    std::uint64_t next_session = 1;

    struct WaitingRequest {
        std::string peer;
        v1::FrameRequest request;
        TimePoint deadline;
    };
    std::vector<WaitingRequest> waiting;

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
        reports.set(zmq::sockopt::linger, 0);
        reports.set(zmq::sockopt::rcvhwm, 0);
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
    }

    void send_to(const std::string& connection, const v1::AgentMessage& message) {
        const std::string bytes = encode(message);
        socket.send(zmq::buffer(connection), zmq::send_flags::sndmore);
        socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    }

    const Agent* agent_by_connection(const std::string& connection) const {
        for (const auto& a : inventory.agents()) {
            if (a.connection == connection) return &a;
        }
        return nullptr;
    }
    const Agent* agent_by_name(const std::string& name) const {
        for (const auto& a : inventory.agents()) {
            if (a.name == name) return &a;
        }
        return nullptr;
    }

    // ---- sessions ----------------------------------------------------------

    void open_session(const zmq::message_t& peer, const v1::OpenSession& request, TimePoint now) {
        const std::string id = "s" + std::to_string(next_session);
        try {
            SessionSetup setup = make_setup(request);
            Placement placement;
            try {
                placement = place(setup.config.configs.front(), inventory.agents());
                for (const auto& p : placement.pipes) {
                    const auto held = inventory.hold(p.agent_id, p.pipe_index, id);
                    if (!held.accepted()) throw PlacementError(held.message);
                }
            } catch (const PlacementError& e) {
                inventory.release(id);
                spdlog::warn("session refused: {}", e.what());
                refuse(peer, v1::REFUSAL_CODE_PIPES_BUSY, e.what());
                return;
            }
            ++next_session;
            auto [it, inserted] =
                sessions.emplace(id, Session(id, std::move(setup), std::move(placement)));
            for (const auto& agent_id : it->second.agents()) {
                auto start = envelope();
                *start.mutable_start_session() =
                    it->second.start_message(agent_id, report_endpoint);
                send_to(inventory.find(agent_id)->connection, start);
            }
            spdlog::info("session {} opened: {} on {} agent(s), latency {}", id,
                         request.config_name(), it->second.agents().size(),
                         request.has_latency() ? std::to_string(request.latency()) : "config's");
            auto answer = envelope();
            answer.mutable_session_opened()->set_session_id(id);
            reply(peer, answer);
        } catch (const std::exception& e) {
            inventory.release(id);
            spdlog::warn("session refused: {}", e.what());
            refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what());
        }
        (void)now;
    }

    // Closed and failed sessions stay listed, with their statistics and
    // error, until this many newer ones ended after them.
    static constexpr std::size_t finished_kept = 32;
    std::deque<std::string> finished;  // ids, oldest first

    void forget_finished(const std::string& id) {
        finished.push_back(id);
        while (finished.size() > finished_kept) {
            sessions.erase(finished.front());
            finished.pop_front();
        }
    }

    void set_camera(const zmq::message_t& peer, const v1::SetCamera& request, TimePoint now) {
        Session* session = session_of(peer, request.session_id());
        if (!session) return;
        if (session->state() == v1::SESSION_STATE_FAILED ||
            session->state() == v1::SESSION_STATE_CLOSED) {
            refuse(peer, v1::REFUSAL_CODE_SESSION_ENDED,
                   "session " + session->id() + " is " +
                       (session->state() == v1::SESSION_STATE_FAILED ? "failed" : "closed"));
            return;
        }
        core::Camera camera;
        try {
            camera = moved_camera(session->camera(), request);
        } catch (const std::invalid_argument& e) {
            refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what());
            return;
        }
        const std::uint64_t frame = session->set_camera(camera);
        if (session->state() == v1::SESSION_STATE_RUNNING) pump(*session, now);
        auto answer = envelope();
        auto* set = answer.mutable_camera_set();
        set->set_session_id(session->id());
        set->set_frame(frame);
        auto* spec = set->mutable_camera();
        for (auto [to, from] : {std::pair{spec->mutable_position(), &camera.position},
                                std::pair{spec->mutable_focal_point(), &camera.focal_point},
                                std::pair{spec->mutable_view_up(), &camera.view_up}}) {
            to->set_x(from->x);
            to->set_y(from->y);
            to->set_z(from->z);
        }
        reply(peer, answer);
    }

    void stop_session(Session& session, const std::string& reason) {
        for (const auto& agent_id : session.agents()) {
            if (const Agent* agent = inventory.find(agent_id)) {
                auto stop = envelope();
                stop.mutable_stop_session()->set_session_id(session.id());
                stop.mutable_stop_session()->set_reason(reason);
                send_to(agent->connection, stop);
            }
        }
        task_sockets.erase(session.id());
        const int freed = inventory.release(session.id());
        spdlog::info("session {}: {}; {} pipe(s) freed", session.id(), reason, freed);
    }

    void finish_session(Session& session, const std::string& reason) {
        const std::string id = session.id();
        stop_session(session, reason);
        forget_finished(id);
    }

    void fail_session(Session& session, const std::string& reason) {
        if (session.state() == v1::SESSION_STATE_FAILED ||
            session.state() == v1::SESSION_STATE_CLOSED) {
            return;
        }
        session.fail(reason);
        session_failed(session);
    }

    // A session that just failed: its render clients stop, its pipes are
    // freed, and whoever waits for its frames hears why.
    void session_failed(Session& session) {
        spdlog::error("session {} failed: {}", session.id(), session.error());
        finish_session(session, "failed: " + session.error());
        answer_waiting(Clock::now());
    }

    void session_started(const std::string& connection, const v1::SessionStarted& started) {
        auto found = sessions.find(started.session_id());
        const Agent* agent = agent_by_connection(connection);
        if (found == sessions.end() || !agent) {
            spdlog::warn("session_started for unknown session '{}'; dropped", started.session_id());
            return;
        }
        Session& session = found->second;
        try {
            if (!session.started(agent->id, started.inbox_endpoint())) return;
        } catch (const std::exception& e) {
            spdlog::warn("{}", e.what());
            return;
        }
        auto& sockets = task_sockets[session.id()];
        const auto peers = session.peers();
        for (const auto& [agent_id, inbox] : session.inboxes()) {
            zmq::socket_t push{context, zmq::socket_type::push};
            push.set(zmq::sockopt::linger, 0);
            push.set(zmq::sockopt::sndtimeo, task_send_timeout_ms);
            push.connect(inbox);
            transport::send(push, transport::Message<v1::SessionPeers>{peers, {}});
            sockets.emplace(agent_id, std::move(push));
        }
        spdlog::info("session {} running", session.id());
        pump(session, Clock::now());
    }

    // Sends frames while the session's latency window allows.
    void pump(Session& session, TimePoint now) {
        try {
            while (session.wants_frame()) {
                auto tasks = session.issue(now);
                auto& sockets = task_sockets.at(session.id());
                for (auto& [agent_id, message] : tasks) {
                    transport::send(sockets.at(agent_id),
                                    transport::Message<v1::FrameTasks>{std::move(message), {}});
                }
            }
        } catch (const std::exception& e) {
            fail_session(session, std::string("cannot send the next frame: ") + e.what());
        }
    }

    Session* session_of(const zmq::message_t& peer, const std::string& id) {
        auto found = sessions.find(id);
        if (found == sessions.end()) {
            refuse(peer, v1::REFUSAL_CODE_NOT_FOUND, "no session '" + id + "'");
            return nullptr;
        }
        return &found->second;
    }

    void reply_sessions(const zmq::message_t& peer, const Session* only,
                        bool with_history = false) {
        auto answer = envelope();
        auto* list = answer.mutable_sessions_reply();
        for (const auto& [id, session] : sessions) {
            if (!only || &session == only) *list->add_sessions() = session.info(with_history);
        }
        reply(peer, answer);
    }

    // Answers the waiting frame requests that can be answered: a newer
    // frame came, the session failed, or the wait is over.
    void answer_waiting(TimePoint now) {
        for (auto it = waiting.begin(); it != waiting.end();) {
            zmq::message_t peer(it->peer.data(), it->peer.size());
            if (answer_frame(peer, it->request, now >= it->deadline)) {
                it = waiting.erase(it);
            } else {
                ++it;
            }
        }
    }

    // True when the request got its answer (a frame or a refusal).
    bool answer_frame(const zmq::message_t& peer, const v1::FrameRequest& request,
                      bool last_chance) {
        auto found = sessions.find(request.session_id());
        if (found == sessions.end()) {
            refuse(peer, v1::REFUSAL_CODE_NOT_FOUND, "no session '" + request.session_id() + "'");
            return true;
        }
        const Session& session = found->second;
        const auto& published = session.published();
        const auto latest = published.find(request.destination());
        const bool fresh = latest != published.end() &&
                           (!request.has_after() || latest->second.frame > request.after());
        if (fresh) {
            std::shared_ptr<const std::vector<std::uint8_t>> file;
            try {
                file = file_of(latest->second, request);
            } catch (const std::exception& e) {
                refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what());
                return true;
            }
            const auto& v = latest->second.image->header.viewport();
            auto answer = envelope();
            auto* frame = answer.mutable_frame_reply();
            frame->set_session_id(session.id());
            frame->set_frame(latest->second.frame);
            frame->set_width(std::uint32_t(v.w()));
            frame->set_height(std::uint32_t(v.h()));
            const std::string bytes = encode(answer);
            socket.send(zmq::buffer(peer.data(), peer.size()), zmq::send_flags::sndmore);
            socket.send(zmq::buffer(bytes), zmq::send_flags::sndmore);
            socket.send(zmq::buffer(*file), zmq::send_flags::dontwait);
            return true;
        }
        if (session.state() == v1::SESSION_STATE_FAILED ||
            session.state() == v1::SESSION_STATE_CLOSED) {
            refuse(peer, v1::REFUSAL_CODE_SESSION_ENDED,
                   "session " + session.id() +
                       (session.state() == v1::SESSION_STATE_FAILED ? " failed: " + session.error()
                                                                    : std::string(" is closed")));
            return true;
        }
        if (last_chance) {
            refuse(peer, v1::REFUSAL_CODE_NO_FRAME_YET,
                   "session " + session.id() + ": no frame" +
                       (request.has_after() ? " newer than " + std::to_string(request.after())
                                            : std::string()) +
                       " within " + std::to_string(request.timeout_ms()) + " ms");
            return true;
        }
        return false;
    }

    void receive_report() {
        transport::ReceiveLimits limits;
        limits.max_payloads = 2;
        transport::AnyMessage message;
        try {
            message = transport::receive_any(reports, limits);
        } catch (const std::exception& e) {
            spdlog::warn("report inbox dropped a message: {}", e.what());
            return;
        }
        try {
            if (message.is<v1::FinalImage>()) {
                auto final_image = transport::unpack<v1::FinalImage>(std::move(message));
                const auto& header = final_image.header;
                auto found = sessions.find(header.frame().session_id());
                if (found == sessions.end()) return;  // a session closed meanwhile
                transport::FrameMessage part;
                part.header = header.frame();
                part.payloads = std::move(final_image.payloads);
                if (part.header.color_format() != v1::COLOR_FORMAT_RGBA8 || part.header.depth()) {
                    throw std::invalid_argument("a final image must be RGBA8 color only");
                }
                found->second.final_image(header, std::move(part));
                answer_waiting(Clock::now());
            } else if (message.is<v1::FrameReport>()) {
                const auto report = transport::unpack<v1::FrameReport>(std::move(message)).header;
                auto found = sessions.find(report.session_id());
                if (found == sessions.end()) return;
                Session& session = found->second;
                if (session.state() != v1::SESSION_STATE_RUNNING) return;
                const Agent* agent = agent_by_name(report.client());
                if (!agent)
                    throw std::invalid_argument("report from unknown '" + report.client() + "'");
                session.report(agent->id, report, Clock::now());
                if (session.state() == v1::SESSION_STATE_FAILED) {
                    session_failed(session);
                    return;
                }
                answer_waiting(Clock::now());
                pump(session, Clock::now());
            } else {
                spdlog::warn("report inbox dropped a {}", transport::type_name(message));
            }
        } catch (const std::exception& e) {
            spdlog::warn("report inbox dropped a message: {}", e.what());
        }
    }

    void agents_lost(const std::vector<Agent>& lost) {
        for (const auto& agent : lost) {
            for (auto& [id, session] : sessions) {
                const auto ids = session.agents();
                if (std::find(ids.begin(), ids.end(), agent.id) == ids.end()) continue;
                if (session.state() != v1::SESSION_STATE_STARTING &&
                    session.state() != v1::SESSION_STATE_RUNNING) {
                    continue;
                }
                fail_session(session, "agent '" + agent.name + "' (" + agent.id +
                                          ") lost: no message for more than " +
                                          std::to_string(options.heartbeat_timeout.count()) +
                                          " ms");
            }
        }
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
            case v1::AgentMessage::kSessionStarted:
                session_started(connection, message.session_started());
                return;
            case v1::AgentMessage::kSessionFailed: {
                const auto& failed = message.session_failed();
                if (auto found = sessions.find(failed.session_id()); found != sessions.end()) {
                    fail_session(found->second, failed.reason());
                }
                return;
            }
            case v1::AgentMessage::kOpenSession:
                open_session(peer, message.open_session(), now);
                return;
            case v1::AgentMessage::kCloseSession: {
                Session* session = session_of(peer, message.close_session().session_id());
                if (!session) return;
                if (session->state() == v1::SESSION_STATE_STARTING ||
                    session->state() == v1::SESSION_STATE_RUNNING) {
                    session->close();
                    reply_sessions(peer, session);
                    finish_session(*session, "closed");
                } else {
                    reply_sessions(peer, session);
                }
                answer_waiting(now);
                return;
            }
            case v1::AgentMessage::kRenderFrames: {
                Session* session = session_of(peer, message.render_frames().session_id());
                if (!session) return;
                session->request_frames(message.render_frames().count());
                if (session->state() == v1::SESSION_STATE_RUNNING) pump(*session, now);
                reply_sessions(peer, session);
                return;
            }
            case v1::AgentMessage::kSetCamera:
                set_camera(peer, message.set_camera(), now);
                return;
            case v1::AgentMessage::kFrameRequest: {
                const auto& request = message.frame_request();
                const auto wait =
                    std::min(std::chrono::milliseconds(request.timeout_ms()), max_frame_wait);
                if (!answer_frame(peer, request, request.timeout_ms() == 0)) {
                    waiting.push_back({connection, request, now + wait});
                }
                return;
            }
            case v1::AgentMessage::kSessionsRequest:
                reply_sessions(peer, nullptr, message.sessions_request().history());
                return;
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
    zmq::pollitem_t items[] = {{impl_->socket.handle(), 0, ZMQ_POLLIN, 0},
                               {impl_->reports.handle(), 0, ZMQ_POLLIN, 0}};
    while (keep_running()) {
        try {
            zmq::poll(items, 2, poll_period);
            // Drain what is there before looking at the clock again, so a
            // burst of heartbeats does not make their senders look late.
            while (impl_->socket.get(zmq::sockopt::events) & ZMQ_POLLIN) {
                impl_->receive_one(Clock::now());
            }
            while (impl_->reports.get(zmq::sockopt::events) & ZMQ_POLLIN) {
                impl_->receive_report();
            }
        } catch (const zmq::error_t& e) {
            if (e.num() != EINTR) throw;
        }
        const auto lost = impl_->inventory.expire(Clock::now());
        for (const auto& agent : lost) {
            spdlog::warn("'{}' ({}) on '{}' lost: no message for more than {} ms", agent.name,
                         agent.id, agent.host, impl_->options.heartbeat_timeout.count());
        }
        impl_->agents_lost(lost);
        impl_->answer_waiting(Clock::now());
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
