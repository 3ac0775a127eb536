// Sessions through the control loop: checked, placed on pipes or queued
// for them, started on their agents, resumed after a restart, closed,
// failed and forgotten.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <variant>

#include "control_impl.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::server {

// What the store kept: applications, reservations not yet ended, and
// every session that had not ended, queued again to resume as soon as
// its pipes are there (the agents that ran it before the restart
// register again and stop their old render clients).
void ControlServer::Impl::restore() {
    for (auto& application : store.applications()) {
        keys->add(application.key_hash, application.id);
        const std::string id = application.id;
        applications.emplace(id, std::move(application));
    }
    for (auto& reservation : store.reservations()) reservations.restore(std::move(reservation));
    expire_reservations(calendar.now());
    for (const auto& stored : store.sessions()) {
        const auto state = stored.state();
        if (state != v1::SESSION_STATE_QUEUED && state != v1::SESSION_STATE_STARTING &&
            state != v1::SESSION_STATE_RUNNING) {
            store.remove_session(stored.id());
            continue;
        }
        try {
            SessionSetup setup =
                make_setup(stored.request(), options.max_window_side, options.max_latency);
            if (stored.has_camera()) setup.camera = to_camera(stored.camera());
            setup.first_frame = stored.frames_reserved();
            frames->queued(stored.id(), setup.request.application());
            queue.push_back({stored.id(), std::move(setup)});
            persist(queue.back());
        } catch (const std::exception& e) {
            spdlog::error("session {} cannot resume: {}", stored.id(), e.what());
            store.remove_session(stored.id());
        }
    }
    spdlog::info("state {}: {} application(s), {} reservation(s), {} session(s) to resume",
                 store.location(), applications.size(), reservations.entries().size(),
                 queue.size());
}

void ControlServer::Impl::persist(const Queued& queued) {
    v1::StoredSession record;
    record.set_id(queued.id);
    *record.mutable_request() = queued.setup.request;
    *record.mutable_camera() = to_spec(queued.setup.camera);
    record.set_state(v1::SESSION_STATE_QUEUED);
    store.put_session(record);
}

void ControlServer::Impl::persist(const Session& session) {
    v1::StoredSession record;
    record.set_id(session.id());
    *record.mutable_request() = session.request();
    *record.mutable_camera() = to_spec(session.camera());
    record.set_state(session.state());
    record.set_error(session.error());
    record.set_frames_done(session.frames_done());
    record.set_frames_reserved(session.frames_reserved());
    store.put_session(record);
}

// Holds pipes for `request`'s config that its application may use now,
// for session `id`, leaving out what `except`'s started sessions hold;
// or says why not. Throws std::out_of_range when it names a reservation
// its application does not have.
auto ControlServer::Impl::admit(const std::string& id, const v1::OpenSession& request,
                                const core::Config& config, const std::string& except)
    -> std::variant<Placement, NotAdmitted> {
    auto admitted = fit(request, config, except, {});
    if (auto* placement = std::get_if<Placement>(&admitted)) {
        const bool share = request.share_pipes();
        for (const auto& p : placement->pipes) {
            const auto held = inventory.hold(p.agent_id, p.pipe_index, id, share);
            if (!held.accepted()) {
                inventory.release(id);
                return NotAdmitted{v1::REFUSAL_CODE_PIPES_BUSY, held.message};
            }
        }
    }
    return admitted;
}

// Where `request`'s config would go now, the pipes of the sessions
// `vacating` counted free; holds nothing.
auto ControlServer::Impl::fit(const v1::OpenSession& request, const core::Config& config,
                              const std::string& except, const std::set<std::string>& vacating)
    -> std::variant<Placement, NotAdmitted> {
    Allowance allowance;
    try {
        allowance = reservations.allowance(request.application(), request.reservation(),
                                           pipes_in_use(except), calendar.now(), reclaiming);
    } catch (const ReservationConflict& e) {
        return NotAdmitted{v1::REFUSAL_CODE_CONFLICT, e.what()};
    }
    // Pipes withheld for other applications look held to the placement.
    const bool share = request.share_pipes();
    auto agents = inventory.agents();
    std::size_t free = 0;
    std::set<std::pair<std::string, int>> shared;  // agent id, pipe index: held, sharable
    for (auto& agent : agents) {
        if (agent.state != AgentState::alive) continue;
        for (auto& pipe : agent.pipes) {
            if (vacating.count(pipe.holder)) pipe.holder.clear();
            const PipeName name{agent.name, pipe.capability.index};
            const bool barred =
                allowance.withheld.count(name) || (allowance.only && !allowance.only->count(name));
            if (!pipe.holder.empty()) {
                if (share && pipe.shared && !barred) {
                    shared.emplace(agent.id, pipe.capability.index);
                }
            } else if (barred) {
                pipe.holder = "reserved";
            } else {
                ++free;
            }
        }
    }
    Placement placement;
    try {
        placement = place(config, agents);
    } catch (const PlacementError& e) {
        if (shared.empty()) return NotAdmitted{v1::REFUSAL_CODE_PIPES_BUSY, e.what()};
        // Free pipes first; where they are too few, also the pipes of
        // sessions that share theirs.
        for (auto& agent : agents) {
            for (auto& pipe : agent.pipes) {
                if (shared.count({agent.id, pipe.capability.index})) pipe.holder.clear();
            }
        }
        try {
            placement = place(config, agents);
        } catch (const PlacementError& again) {
            return NotAdmitted{v1::REFUSAL_CODE_PIPES_BUSY, again.what()};
        }
    }
    const auto taken_free = static_cast<std::size_t>(
        std::count_if(placement.pipes.begin(), placement.pipes.end(), [&](const auto& p) {
            return !shared.count({p.agent_id, p.pipe_index});
        }));
    if (free - taken_free < allowance.withheld_count) {
        return NotAdmitted{
            v1::REFUSAL_CODE_PIPES_BUSY,
            fmt::format("{} free pipe(s) needed and {} free, but {} of those are reserved for "
                        "other applications",
                        taken_free, free, allowance.withheld_count)};
    }
    return placement;
}

// Places `setup` on pipes its application may use now and starts the
// session `id`; or says why not. Throws std::out_of_range when it names
// a reservation its application does not have.
auto ControlServer::Impl::start(const std::string& id, SessionSetup& setup)
    -> std::optional<NotAdmitted> {
    auto admitted = admit(id, setup.request, setup.config.configs.front());
    if (auto* refused = std::get_if<NotAdmitted>(&admitted);
        refused && refused->code == v1::REFUSAL_CODE_PIPES_BUSY) {
        admitted = reclaim(id, setup.request, setup.config.configs.front(), std::move(*refused));
    }
    if (auto* refused = std::get_if<NotAdmitted>(&admitted)) return *refused;
    Placement& placement = std::get<Placement>(admitted);
    if (setup.request.reservation().empty()) {
        setup.request.set_reservation(reservations.binding(setup.request.application(),
                                                           pipe_names(placement), calendar.now()));
    }
    const std::string config = setup.request.config_name();
    const std::string reservation = setup.request.reservation();
    auto [it, inserted] = sessions.emplace(id, Session(id, std::move(setup), std::move(placement)));
    frames->started(id, it->second.request().application());
    Session& session = it->second;
    launch(session);
    spdlog::info("session {} opened: {} on {} agent(s), latency {}{}", id, config,
                 session.agents().size(), session.info().latency(),
                 reservation.empty() ? "" : ", reservation " + reservation);
    return std::nullopt;
}

std::set<PipeName> ControlServer::Impl::pipe_names(const Placement& placement) const {
    std::set<PipeName> names;
    for (const auto& p : placement.pipes) names.insert({p.agent_name, p.pipe_index});
    return names;
}

// Starts the render clients of `session` where it was placed.
void ControlServer::Impl::launch(Session& session) {
    const std::string& id = session.id();
    if (session.request().share_pipes()) turns.join(id, pipe_names(session.placement()));
    // Each render client gets keys of its own: its inbox lets in its
    // session's peers and this server's task sender alone, and this
    // server's report inbox knows which session each report is of.
    auto& clients = render_keys[id];
    std::map<std::string, std::string> local_passwords;
    for (const auto& agent_id : session.agents()) {
        const auto& pair = clients[agent_id] = transport::make_curve_keys();
        zap.allow(reports_domain, pair.public_key, id + "/" + agent_id);
        local_passwords[agent_id] = transport::local_password(pair.secret_key);
        if (!local_report_endpoint.empty()) {
            zap.allow_plain(local_reports_domain, pair.public_key, local_passwords[agent_id],
                            id + "/" + agent_id);
        }
    }
    for (const auto& agent_id : session.agents()) {
        auto start = envelope();
        auto* out = start.mutable_start_session();
        *out = session.start_message(agent_id, report_endpoint);
        out->set_client_public_key(clients[agent_id].public_key);
        out->set_client_secret_key(clients[agent_id].secret_key);
        out->set_server_public_key(join.server.public_key);
        out->set_task_public_key(task_keys.public_key);
        for (const auto& [peer, peer_keys] : clients) {
            if (peer == agent_id) continue;
            (*out->mutable_peer_keys())[peer] = peer_keys.public_key;
            (*out->mutable_peer_local_passwords())[peer] = local_passwords[peer];
        }
        out->set_local_report_endpoint(local_report_endpoint);
        out->set_server_host(local_host);
        send_to(inventory.find(agent_id)->connection, start);
    }
    persist(session);
}

void ControlServer::Impl::open_session(const zmq::message_t& peer, const Caller& caller,
                                       const v1::OpenSession& request) {
    // A session accepted now could not be kept across a restart.
    if (store.fault()) {
        refuse_unwritable(peer, "no session is opened");
        return;
    }
    const std::string id = "s" + std::to_string(store.current("session") + 1);
    SessionSetup setup;
    try {
        setup = make_setup(request, options.max_window_side, options.max_latency);
    } catch (const FieldError& e) {
        spdlog::warn("session refused: {}", e.what());
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what(), e.field());
        return;
    } catch (const std::exception& e) {
        spdlog::warn("session refused: {}", e.what());
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what());
        return;
    }
    if (!caller.admin) {
        const std::size_t open = sessions_of(caller.application);
        if (open >= options.max_sessions_per_application) {
            refuse(peer, v1::REFUSAL_CODE_RESOURCE_EXHAUSTED,
                   fmt::format("quota: application '{}' has {} session(s) queued or open, its "
                               "quota of sessions (--max-sessions-per-application {}); close "
                               "one first",
                               caller.application, open, options.max_sessions_per_application));
            return;
        }
    }
    setup.request.set_application(caller.application);
    // A reservation that started since the last tick has its pipes from
    // its first second, and one that ended leaves them: a session opened
    // on it does not wait for the tick.
    expire_reservations(calendar.now());
    hand_over_reservations(calendar.now());
    std::optional<NotAdmitted> refused;
    try {
        refused = start(id, setup);
    } catch (const std::out_of_range& e) {
        refuse(peer, v1::REFUSAL_CODE_NOT_FOUND, e.what(), "reservation");
        return;
    }
    if (refused && !request.wait()) {
        spdlog::warn("session refused: {}", refused->reason);
        refuse(peer, refused->code, refused->reason,
               refused->code == v1::REFUSAL_CODE_CONFLICT ? "reservation" : "");
        return;
    }
    if (refused && queue.size() >= options.max_queued) {
        refuse(peer, v1::REFUSAL_CODE_RESOURCE_EXHAUSTED,
               fmt::format("{} session(s) wait for pipes already, the most this server "
                           "queues; now: {}",
                           queue.size(), refused->reason));
        return;
    }
    (void)store.next("session");
    if (refused) {
        frames->queued(id, setup.request.application());
        queue.push_back({id, std::move(setup)});
        persist(queue.back());
        spdlog::info("session {} queued: {}", id, refused->reason);
    }
    // The answer's session says already when its pipes are due.
    update_deadlines(calendar.now());
    if (!refused && request.has_require_until_after()) {
        Session& opened = sessions.at(id);
        const WallTime required = to_wall(request.require_until_after());
        if (opened.until() && *opened.until() < required) {
            const std::string why = fmt::format(
                "require_until_after {:%FT%TZ}: its pipes would go to a reservation at {:%FT%TZ}",
                std::chrono::floor<std::chrono::seconds>(required),
                std::chrono::floor<std::chrono::seconds>(*opened.until()));
            fail_session(opened, "not opened: " + why);
            refuse(peer, v1::REFUSAL_CODE_CONFLICT, why, "require_until_after");
            return;
        }
    }
    auto answer = envelope();
    answer.mutable_session_opened()->set_session_id(id);
    reply(peer, answer);
}

// Starts the queued sessions whose pipes are there now, oldest first;
// a later one may start before an earlier one that needs more.
void ControlServer::Impl::admit_queued() {
    for (auto it = queue.begin(); it != queue.end();) {
        std::optional<NotAdmitted> refused;
        try {
            refused = start(it->id, it->setup);
        } catch (const std::out_of_range& e) {
            end_unstarted(*it, v1::SESSION_STATE_FAILED, e.what());
            it = queue.erase(it);
            continue;
        }
        if (refused) {
            ++it;
        } else {
            it = queue.erase(it);
        }
    }
}

v1::SessionInfo ControlServer::Impl::queued_info(const Queued& queued) const {
    v1::SessionInfo info = setup_info(queued.id, queued.setup);
    info.set_state(v1::SESSION_STATE_QUEUED);
    return info;
}

// A queued session closed or failed before it started.
void ControlServer::Impl::end_unstarted(const Queued& queued, v1::SessionState state,
                                        const std::string& error) {
    v1::SessionInfo info = queued_info(queued);
    info.set_state(state);
    info.set_error(error);
    never_started[queued.id] = info;
    store.remove_session(queued.id);
    if (state == v1::SESSION_STATE_FAILED) {
        spdlog::error("session {} failed before it started: {}", queued.id, error);
    } else {
        spdlog::info("session {} closed before it started", queued.id);
    }
    frames->ended(queued.id, "session " + queued.id + " ended before it started");
    forget_finished(queued.id);
}

void ControlServer::Impl::forget_finished(const std::string& id) {
    finished.push_back(id);
    while (finished.size() > finished_kept) {
        sessions.erase(finished.front());
        frames->forget(finished.front());
        never_started.erase(finished.front());
        finished.pop_front();
    }
}

void ControlServer::Impl::close_session(const zmq::message_t& peer, const Caller& caller,
                                        const std::string& id) {
    for (auto it = queue.begin(); it != queue.end(); ++it) {
        if (it->id != id || !caller.sees(it->setup.request.application())) continue;
        const Queued queued = std::move(*it);
        queue.erase(it);
        end_unstarted(queued, v1::SESSION_STATE_CLOSED, {});
        reply_sessions(peer, caller, id);
        return;
    }
    if (const auto ended = never_started.find(id);
        ended != never_started.end() && caller.sees(ended->second.application())) {
        reply_sessions(peer, caller, id);
        return;
    }
    Session* session = session_of(peer, caller, id);
    if (!session) return;
    if (session->holds_pipes()) {
        session->close();
        reply_sessions(peer, caller, id);
        finish_session(*session, "closed");
    } else {
        reply_sessions(peer, caller, id);
    }
}

// Reservations that ended, queued sessions whose time came.
void ControlServer::Impl::tick(TimePoint now) {
    if (now < next_admission) return;
    next_admission = now + admission_period;
    if (store.fault()) (void)store.flush();
    persist_moved_cameras();
    expire_reservations(calendar.now());
    hand_over_reservations(calendar.now());
    if (!queue.empty()) admit_queued();
    update_deadlines(calendar.now());
}

// A write the store could not make, refused so that the client may
// retry once the disk has room: nothing of the request was kept.
void ControlServer::Impl::refuse_unwritable(const zmq::message_t& peer, const std::string& what) {
    refuse(peer, v1::REFUSAL_CODE_UNAVAILABLE,
           fmt::format("the state store cannot be written ({}): {}; reads and frames are "
                       "served meanwhile, ask again later",
                       store.fault().value_or("unknown fault"), what));
}

void ControlServer::Impl::stop_session(Session& session, const std::string& reason) {
    for (const auto& agent_id : session.agents()) {
        if (const Agent* agent = inventory.find(agent_id)) {
            auto stop = envelope();
            stop.mutable_stop_session()->set_session_id(session.id());
            stop.mutable_stop_session()->set_reason(reason);
            send_to(agent->connection, stop);
        }
    }
    task_sockets.erase(session.id());
    if (const auto clients = render_keys.find(session.id()); clients != render_keys.end()) {
        for (const auto& [agent_id, pair] : clients->second) {
            zap.forget(reports_domain, pair.public_key);
            zap.forget(local_reports_domain, pair.public_key);
        }
        render_keys.erase(clients);
    }
    const int freed = inventory.release(session.id());
    spdlog::info("session {}: {}; {} pipe(s) freed", session.id(), reason, freed);
    if (turns.has(session.id())) {
        turns.leave(session.id());
        take_turns(Clock::now());
    }
}

void ControlServer::Impl::finish_session(Session& session, const std::string& reason) {
    const std::string id = session.id();
    frames->ended(id,
                  "session " + id +
                      (session.state() == v1::SESSION_STATE_FAILED ? " failed: " + session.error()
                                                                   : std::string(" is closed")));
    stop_session(session, reason);
    store.remove_session(id);
    forget_finished(id);
    admit_queued();
}

void ControlServer::Impl::fail_session(Session& session, const std::string& reason) {
    if (session.state() == v1::SESSION_STATE_FAILED ||
        session.state() == v1::SESSION_STATE_CLOSED) {
        return;
    }
    session.fail(reason);
    session_failed(session);
}

// A session that just failed: its render clients stop, its pipes are
// freed, and whoever waits for its frames hears why.
void ControlServer::Impl::session_failed(Session& session) {
    spdlog::error("session {} failed: {}", session.id(), session.error());
    finish_session(session, "failed: " + session.error());
}

void ControlServer::Impl::session_started(const std::string& connection,
                                          const v1::SessionStarted& started) {
    auto found = sessions.find(started.session_id());
    const Agent* agent = agent_by_connection(connection);
    if (found == sessions.end() || !agent) {
        spdlog::warn("session_started for unknown session '{}'; dropped", started.session_id());
        return;
    }
    Session& session = found->second;
    try {
        if (!session.started(agent->id, started)) return;
    } catch (const std::exception& e) {
        spdlog::warn("{}", e.what());
        return;
    }
    auto& sockets = task_sockets[session.id()];
    const auto& clients = render_keys.at(session.id());
    auto peers = session.peers();
    for (const auto& [channel, agent_id] : session.channel_agents()) {
        (*peers.mutable_channel_keys())[channel] = clients.at(agent_id).public_key;
    }
    for (const auto& [agent_id, client] : session.render_clients()) {
        zmq::socket_t push{context, zmq::socket_type::push};
        push.set(zmq::sockopt::linger, 0);
        push.set(zmq::sockopt::sndtimeo, task_send_timeout_ms);
        transport::make_curve_client(push, task_keys, clients.at(agent_id).public_key);
        push.connect(client.inbox_endpoint());
        transport::send(push, transport::Message<v1::SessionPeers>{peers, {}, {}});
        sockets.emplace(agent_id, std::move(push));
    }
    persist(session);
    spdlog::info("session {} running", session.id());
    pump(session, Clock::now());
}

}  // namespace tessera::server
