// Reservations that hold: from the first second of its window a
// reservation's pipes are its application's. Sessions of other
// applications on them are handed over: placed again on pipes they may
// use (the lost agent's re-placement, admit_again), or, under
// --reservation-handover end or where no pipes are left, ended, saying
// which reservation took the pipes and from when.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "control_impl.hpp"

namespace tessera::server {

namespace {

// The order sessions were opened in: this server numbers them s1, s2, ...
unsigned long opened(const std::string& id) { return id.size() > 1 ? std::stoul(id.substr(1)) : 0; }

}  // namespace

void ControlServer::Impl::hand_over_reservations(WallTime now) {
    // Named pipes: whoever else holds one gives it up.
    for (const ReservationEntry* reservation : reservations.entries()) {
        if (!reservation->active(now) || reservation->named.empty()) continue;
        const std::set<PipeName> kept(reservation->named.begin(), reservation->named.end());
        std::vector<std::string> holding;
        for (const auto& [id, session] : sessions) {
            if (!session.holds_pipes() ||
                session.request().application() == reservation->application) {
                continue;
            }
            const auto& pipes = session.placement().pipes;
            if (std::any_of(pipes.begin(), pipes.end(), [&](const PipePlacement& p) {
                    return kept.count(PipeName{p.agent_name, p.pipe_index}) > 0;
                })) {
                holding.push_back(id);
            }
        }
        for (const auto& id : holding) {
            if (auto found = sessions.find(id); found != sessions.end()) {
                hand_over(found->second, *reservation, now);
            }
        }
    }
    // Counted pipes: while fewer pipes are free than the active
    // reservations still keep for their applications, the youngest session
    // on no reservation, of an application that has none active, gives its
    // pipes up. Each round either ends one or places it where the count
    // allows, so the loop ends.
    std::set<std::string> handed;
    for (;;) {
        const Allowance kept = reservations.allowance("", "", pipes_in_use(), now);
        std::size_t free = 0;
        for (const auto& agent : inventory.agents()) {
            if (agent.state != AgentState::alive) continue;
            for (const auto& pipe : agent.pipes) {
                free += pipe.holder.empty() &&
                        !kept.withheld.count(PipeName{agent.name, pipe.capability.index});
            }
        }
        if (free >= kept.withheld_count) return;
        const ReservationEntry* short_of = nullptr;
        std::set<std::string> owners;
        const auto in_use = pipes_in_use();
        for (const ReservationEntry* reservation : reservations.entries()) {
            if (!reservation->active(now)) continue;
            owners.insert(reservation->application);
            const auto used = in_use.find(reservation->id);
            const std::size_t held = used == in_use.end() ? 0 : used->second;
            if (!short_of && reservation->pipes > held) short_of = reservation;
        }
        Session* youngest = nullptr;
        for (auto& [id, session] : sessions) {
            if (!session.holds_pipes() || !session.request().reservation().empty() ||
                owners.count(session.request().application()) || handed.count(id)) {
                continue;
            }
            if (!youngest || opened(id) > opened(youngest->id())) youngest = &session;
        }
        if (!youngest || !short_of) return;
        handed.insert(youngest->id());
        hand_over(*youngest, *short_of, now);
    }
}

void ControlServer::Impl::update_deadlines(WallTime now) {
    std::vector<Holding> holdings;
    for (const auto& [id, session] : sessions) {
        if (!session.holds_pipes()) continue;
        Holding holding{
            id, session.request().application(), session.request().reservation(), {}, opened(id)};
        for (const auto& p : session.placement().pipes) {
            holding.pipes.insert(PipeName{p.agent_name, p.pipe_index});
        }
        holdings.push_back(std::move(holding));
    }
    std::set<PipeName> free;
    for (const auto& agent : inventory.agents()) {
        if (agent.state != AgentState::alive) continue;
        for (const auto& pipe : agent.pipes) {
            if (pipe.holder.empty()) free.insert(PipeName{agent.name, pipe.capability.index});
        }
    }
    const auto due = reservations.deadlines(holdings, free, now);
    for (auto& [id, session] : sessions) {
        const auto found = due.find(id);
        session.set_until(found == due.end() ? std::nullopt : std::optional(found->second));
        if (found != due.end() && found->second - now <= options.handover_warning) {
            session.warn_of_handover(now);
        }
    }
}

void ControlServer::Impl::hand_over(Session& session, const ReservationEntry& reservation,
                                    WallTime now) {
    const std::string why = fmt::format(
        "pipes kept by reservation {} of application '{}' from {:%FT%TZ}", reservation.id,
        reservation.application, std::chrono::floor<std::chrono::seconds>(reservation.start));
    stop_session(session, why);
    std::string refused = "; --reservation-handover end";
    if (options.reservation_handover == ControlServerOptions::Handover::migrate) {
        auto admitted = admit_again(session, session.request(), session.config());
        if (auto* placement = std::get_if<Placement>(&admitted)) {
            session.hand_over(reservation.id, std::move(*placement), now);
            launch(session);
            spdlog::warn("session {}: {}; placed again on {} agent(s)", session.id(), why,
                         session.agents().size());
            return;
        }
        refused =
            "; no other pipes to place it on (" + std::get<NotAdmitted>(admitted).reason + ")";
    }
    fail_session(
        session,
        fmt::format("preempted by reservation {} at {:%FT%TZ}: {}{}", reservation.id,
                    std::chrono::floor<std::chrono::seconds>(reservation.start), why, refused));
}

}  // namespace tessera::server
