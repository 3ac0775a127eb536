// The control loop's applications (their API keys made and kept as hashes)
// and reservations of pipes over time, per application and bounded by its
// quota.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "control_impl.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::server {

void ControlServer::Impl::create_application(const zmq::message_t& peer,
                                             const v1::CreateApplicationRequest& r) {
    if (!plain_name(r.name())) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST,
               "name \"" + r.name() +
                   "\": expected 1 to 64 of A-Z a-z 0-9 _ . -, "
                   "starting with a letter or digit",
               "name");
        return;
    }
    for (const auto& [id, application] : applications) {
        if (application.name == r.name()) {
            refuse(peer, v1::REFUSAL_CODE_ALREADY_EXISTS,
                   "application '" + r.name() + "' exists: " + id, "name");
            return;
        }
    }
    const std::string key = make_api_key();
    StoredApplication application{"a" + std::to_string(store.next("application")), r.name(),
                                  key_hash(key), WallClock::now()};
    if (!store.put_application(application)) {
        refuse_unwritable(peer, "application '" + r.name() + "' was not created");
        return;
    }
    keys->add(application.key_hash, application.id);
    applications.emplace(application.id, application);
    spdlog::info("application {} '{}' created", application.id, application.name);
    auto answer = envelope();
    auto* out = answer.mutable_application();
    out->set_id(application.id);
    out->set_name(application.name);
    out->set_api_key(key);
    *out->mutable_created() = to_timestamp(application.created);
    reply(peer, answer);
}

void ControlServer::Impl::list_applications(const zmq::message_t& peer) {
    auto answer = envelope();
    auto* list = answer.mutable_applications();
    for (const auto& [id, application] : applications) {
        auto* out = list->add_applications();
        out->set_id(application.id);
        out->set_name(application.name);
        *out->mutable_created() = to_timestamp(application.created);
    }
    reply(peer, answer);
}

std::set<PipeName> ControlServer::Impl::alive_pipes() const {
    std::set<PipeName> out;
    for (const auto& agent : inventory.agents()) {
        if (agent.state != AgentState::alive) continue;
        for (const auto& pipe : agent.pipes) out.insert({agent.name, pipe.capability.index});
    }
    return out;
}

// Per reservation, the pipes its started sessions hold.
std::map<std::string, std::size_t> ControlServer::Impl::pipes_in_use(
    const std::string& except) const {
    std::map<std::string, std::size_t> out;
    for (const auto& [id, session] : sessions) {
        if (id == except || session.request().reservation().empty() || !session.holds_pipes()) {
            continue;
        }
        out[session.request().reservation()] += session.placement().pipes.size();
    }
    return out;
}

v1::Reservation ControlServer::Impl::to_api(const ReservationEntry& entry, WallTime now) const {
    v1::Reservation out;
    out.set_id(entry.id);
    out.set_application(entry.application);
    out.set_pipes(entry.pipes);
    for (const auto& pipe : entry.named) out.add_pipe_ids(to_string(pipe));
    *out.mutable_start() = to_timestamp(entry.start);
    *out.mutable_end() = to_timestamp(entry.end);
    out.set_state(entry.active(now) ? "active" : "pending");
    out.set_lend(to_wire(entry.lend));
    out.set_shortfall(reservations.shortfall(entry, alive_pipes()));
    out.set_guaranteed(out.shortfall().empty());
    for (const auto& [id, session] : sessions) {
        out.set_displaces(out.displaces() + (session.until() == entry.start &&
                                             session.request().application() != entry.application));
        out.set_lent(out.lent() + (session.borrowed_from() == entry.id));
    }
    for (const auto& [id, session] : sessions) {
        if (session.request().reservation() == entry.id && session.holds_pipes()) {
            out.add_sessions(id);
        }
    }
    for (const auto& queued : queue) {
        if (queued.setup.request.reservation() == entry.id) out.add_sessions(queued.id);
    }
    return out;
}

void ControlServer::Impl::create_reservation(const zmq::message_t& peer, const Caller& caller,
                                             const v1::CreateReservationRequest& r) {
    const WallTime now = calendar.now();
    ReservationEntry entry;
    entry.id = "r" + std::to_string(store.current("reservation") + 1);
    entry.application = caller.application;
    entry.pipes = r.pipes();
    try {
        for (const auto& name : r.pipe_ids()) entry.named.push_back(parse_pipe_name(name));
    } catch (const std::invalid_argument& e) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, std::string("pipe_ids: ") + e.what(),
               "pipe_ids");
        return;
    }
    if (!r.has_end()) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, "end: expected a time", "end");
        return;
    }
    entry.start = r.has_start() ? to_wall(r.start()) : now;
    entry.end = to_wall(r.end());
    try {
        entry.lend = to_lend(r.lend());
    } catch (const FieldError& e) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what(), e.field());
        return;
    }
    if (!caller.admin) {
        std::size_t held = 0;
        for (const auto* kept : reservations.entries()) {
            held += kept->application == caller.application ? 1 : 0;
        }
        if (held >= options.max_reservations_per_application) {
            refuse(peer, v1::REFUSAL_CODE_RESOURCE_EXHAUSTED,
                   fmt::format("quota: application '{}' holds {} reservation(s), its quota of "
                               "reservations (--max-reservations-per-application {}); delete "
                               "one first",
                               caller.application, held, options.max_reservations_per_application));
            return;
        }
    }
    try {
        const ReservationEntry& kept =
            reservations.add(std::move(entry), alive_pipes().size(), now);
        (void)store.next("reservation");
        if (!store.put_reservation(kept)) {
            const std::string id = kept.id;
            reservations.remove(id);
            refuse_unwritable(peer, "the reservation was not made");
            return;
        }
        spdlog::info("reservation {} of '{}': {} pipe(s)", kept.id,
                     kept.application.empty() ? "the operator" : kept.application, kept.size());
        update_deadlines(now);
        auto answer = envelope();
        *answer.mutable_reservation() = to_api(kept, now);
        reply(peer, answer);
    } catch (const ReservationInvalid& e) {
        refuse(peer, v1::REFUSAL_CODE_INVALID_REQUEST, e.what(), e.field());
    } catch (const ReservationConflict& e) {
        refuse(peer, v1::REFUSAL_CODE_CONFLICT, e.what(), "start");
    }
}

void ControlServer::Impl::list_reservations(const zmq::message_t& peer, const Caller& caller) {
    const WallTime now = calendar.now();
    auto answer = envelope();
    auto* list = answer.mutable_reservations();
    for (const auto* entry : reservations.entries()) {
        if (caller.sees(entry->application)) *list->add_reservations() = to_api(*entry, now);
    }
    reply(peer, answer);
}

void ControlServer::Impl::delete_reservation(const zmq::message_t& peer, const Caller& caller,
                                             const std::string& id) {
    const ReservationEntry* entry = reservations.find(id);
    if (!entry || !caller.sees(entry->application)) {
        refuse(peer, v1::REFUSAL_CODE_NOT_FOUND, "no reservation '" + id + "'", "id");
        return;
    }
    if (!store.remove_reservation(id)) {
        refuse_unwritable(peer, "reservation " + id + " stays");
        return;
    }
    auto answer = envelope();
    *answer.mutable_reservation() = to_api(*entry, calendar.now());
    reservations.remove(id);
    spdlog::info("reservation {} deleted", id);
    reply(peer, answer);
    admit_queued();
    update_deadlines(calendar.now());
}

void ControlServer::Impl::expire_reservations(WallTime now) {
    for (const auto& ended : reservations.expire(now)) {
        // Not written: it ends again at the next start, as it ended.
        (void)store.remove_reservation(ended.id);
        spdlog::info("reservation {} ended", ended.id);
        // Placed again after this (a lost agent, a hand-over), a session
        // of it must not ask for a reservation that is gone.
        for (auto& [id, session] : sessions) {
            if (session.request().reservation() != ended.id) continue;
            session.outlive_reservation();
            persist(session);
        }
    }
}

}  // namespace tessera::server
