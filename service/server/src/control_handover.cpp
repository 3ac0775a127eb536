// Reservations that hold: from the first second of its window a
// reservation's pipes are its application's. Sessions of other
// applications on them are handed over: placed again on pipes they may
// use (the lost agent's re-placement, admit_again), or, under
// --reservation-handover end or where no pipes are left, ended, saying
// which reservation took the pipes and from when.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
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

std::vector<Holding> ControlServer::Impl::holdings() const {
    std::vector<Holding> out;
    for (const auto& [id, session] : sessions) {
        if (!session.holds_pipes()) continue;
        Holding holding{
            id, session.request().application(), session.request().reservation(), {}, opened(id)};
        for (const auto& p : session.placement().pipes) {
            holding.pipes.insert(PipeName{p.agent_name, p.pipe_index});
        }
        out.push_back(std::move(holding));
    }
    return out;
}

std::set<PipeName> ControlServer::Impl::free_pipes() const {
    std::set<PipeName> out;
    for (const auto& agent : inventory.agents()) {
        if (agent.state != AgentState::alive) continue;
        for (const auto& pipe : agent.pipes) {
            if (pipe.holder.empty()) out.insert(PipeName{agent.name, pipe.capability.index});
        }
    }
    return out;
}

bool ControlServer::Impl::hand_over_next(WallTime now, std::set<std::string>& handed,
                                         const std::set<std::string>& only) {
    // Each hand-over changes what is held and free (a session placed
    // again takes free pipes): the rules are asked again for each.
    const auto due = reservations.hand_overs(holdings(), free_pipes(), now, reclaiming);
    const auto next = std::find_if(due.begin(), due.end(), [&](const HandOver& h) {
        return !handed.count(h.session) && (only.empty() || only.count(h.reservation));
    });
    if (next == due.end()) return false;
    handed.insert(next->session);
    hand_over(sessions.at(next->session), *reservations.find(next->reservation), now);
    return true;
}

void ControlServer::Impl::hand_over_reservations(WallTime now) {
    // Each session is handed over at most once per call, so the loop ends.
    std::set<std::string> handed;
    while (hand_over_next(now, handed, {})) {
    }
}

auto ControlServer::Impl::reclaim(const std::string& id, const v1::OpenSession& request,
                                  const core::Config& config, NotAdmitted refused)
    -> std::variant<Placement, NotAdmitted> {
    const WallTime now = calendar.now();
    std::set<std::string> lenders;
    for (const ReservationEntry* entry : reservations.entries()) {
        if (entry->application == request.application() && entry->active(now) &&
            entry->lend == Lend::until_needed &&
            (request.reservation().empty() || request.reservation() == entry->id)) {
            lenders.insert(entry->id);
        }
    }
    if (lenders.empty()) return refused;
    // Taken back for this admission alone, whatever way it leaves.
    reclaiming = lenders;
    struct Reclaiming {
        std::set<std::string>& kept;
        ~Reclaiming() { kept.clear(); }
    } scope{reclaiming};
    // Nobody is displaced for a session that all the borrowers gone would
    // not place either.
    std::set<std::string> borrowers;
    for (const HandOver& h : reservations.hand_overs(holdings(), free_pipes(), now, reclaiming)) {
        if (lenders.count(h.reservation)) borrowers.insert(h.session);
    }
    if (borrowers.empty() ||
        !std::holds_alternative<Placement>(fit(request, config, {}, borrowers))) {
        return refused;
    }
    std::variant<Placement, NotAdmitted> admitted = std::move(refused);
    std::set<std::string> handed;
    while (hand_over_next(now, handed, lenders)) {
        admitted = admit(id, request, config);
        if (std::holds_alternative<Placement>(admitted)) break;
    }
    return admitted;
}

void ControlServer::Impl::update_deadlines(WallTime now) {
    const auto held = holdings();
    const auto free = free_pipes();
    const auto due = reservations.deadlines(held, free, now);
    // Borrowers: whom the reservations that lend would displace, were they
    // to keep their pipes now.
    std::set<std::string> lending;
    for (const ReservationEntry* entry : reservations.entries()) {
        if (entry->active(now) && entry->lend != Lend::none) lending.insert(entry->id);
    }
    std::map<std::string, std::string> borrowers;
    if (!lending.empty()) {
        for (const HandOver& h : reservations.hand_overs(held, free, now, lending)) {
            if (lending.count(h.reservation)) borrowers.emplace(h.session, h.reservation);
        }
    }
    for (auto& [id, session] : sessions) {
        const auto found = due.find(id);
        session.set_until(found == due.end() ? std::nullopt : std::optional(found->second));
        if (found != due.end() && found->second - now <= options.handover_warning) {
            session.warn_of_handover(now);
        }
        const auto borrowing = borrowers.find(id);
        session.set_borrowed_from(borrowing == borrowers.end() ? std::string() : borrowing->second);
    }
}

void ControlServer::Impl::hand_over(Session& session, const ReservationEntry& reservation,
                                    WallTime now) {
    // A reservation that lends takes its pipes back when asked, not at
    // its start.
    const bool lent = reservation.lend != Lend::none;
    const WallTime at = std::chrono::floor<std::chrono::seconds>(lent ? now : reservation.start);
    const std::string why = fmt::format(
        "pipes {} by reservation {} of application '{}' {} {:%FT%TZ}", lent ? "lent" : "kept",
        reservation.id, reservation.application, lent ? "taken back at" : "from", at);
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
        // Handing named pipes over, the session may go on without the
        // nodes that ran there, unless it asked to fail rather than lose
        // part of its compound.
        std::set<std::string> nodes;
        std::set<std::string> agents;
        for (const auto& p : session.placement().pipes) {
            if (std::binary_search(reservation.named.begin(), reservation.named.end(),
                                   PipeName{p.agent_name, p.pipe_index})) {
                nodes.insert(p.node);
                agents.insert(p.agent_name);
            }
        }
        if (!nodes.empty() && session.request().on_lost_agent() != v1::LOST_AGENT_POLICY_FAIL &&
            degrade_session(session, nodes, fmt::format("{}", fmt::join(agents, ", ")),
                            fmt::format("node(s) {}", fmt::join(nodes, ", ")), why, refused,
                            "its pipes handed over to reservation " + reservation.id)) {
            return;
        }
    }
    fail_session(session, fmt::format("preempted by reservation {} at {:%FT%TZ}: {}{}",
                                      reservation.id, at, why, refused));
}

}  // namespace tessera::server
