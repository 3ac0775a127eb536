#include "tessera/server/reservation_book.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <algorithm>
#include <charconv>

namespace tessera::server {

namespace {

// More than any inventory has: a typo, not a request.
constexpr std::uint32_t max_reserved_pipes = 4096;

std::string when(WallTime time) {
    return fmt::format("{:%FT%TZ}", std::chrono::time_point_cast<std::chrono::seconds>(time));
}

bool overlap(const ReservationEntry& a, const ReservationEntry& b) {
    return a.start < b.end && b.start < a.end;
}

// The most pipes `entry` and the reservations overlapping it hold at once:
// how many, from when, and the last of those that starts by then.
struct Peak {
    std::size_t held = 0;
    WallTime at;
    const ReservationEntry* with = nullptr;
};

Peak peak_of(const ReservationEntry& entry,
             const std::vector<const ReservationEntry*>& overlapping) {
    // The sum of active reservations only grows at a start: checking each
    // start inside the window finds its peak.
    std::vector<WallTime> moments{entry.start};
    for (const auto* other : overlapping) {
        if (other->start > entry.start) moments.push_back(other->start);
    }
    Peak out;
    for (const WallTime moment : moments) {
        Peak here{entry.size(), moment, nullptr};
        for (const auto* other : overlapping) {
            if (other->active(moment)) {
                here.held += other->size();
                here.with = other;
            }
        }
        if (here.held > out.held) out = here;
    }
    return out;
}

}  // namespace

PipeName parse_pipe_name(const std::string& text) {
    const auto slash = text.rfind('/');
    PipeName out;
    if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) {
        throw std::invalid_argument("pipe \"" + text + "\": expected NODE_NAME/INDEX");
    }
    out.node = text.substr(0, slash);
    const char* first = text.data() + slash + 1;
    const char* last = text.data() + text.size();
    const auto [end, error] = std::from_chars(first, last, out.index);
    if (error != std::errc{} || end != last || out.index < 0) {
        throw std::invalid_argument("pipe \"" + text +
                                    "\": expected NODE_NAME/INDEX, INDEX a number from 0");
    }
    return out;
}

std::string to_string(const PipeName& pipe) { return pipe.node + "/" + std::to_string(pipe.index); }

const ReservationEntry& ReservationBook::add(ReservationEntry entry, std::size_t alive_pipes,
                                             WallTime now) {
    if (entry.pipes > 0 && !entry.named.empty()) {
        throw ReservationInvalid("pipes and pipe_ids: expected one of the two", "pipes");
    }
    if (entry.pipes == 0 && entry.named.empty()) {
        throw ReservationInvalid("pipes: expected a count from 1, or pipe_ids", "pipes");
    }
    if (entry.pipes > max_reserved_pipes) {
        throw ReservationInvalid(
            fmt::format("pipes {}: expected at most {}", entry.pipes, max_reserved_pipes), "pipes");
    }
    std::sort(entry.named.begin(), entry.named.end());
    if (std::adjacent_find(entry.named.begin(), entry.named.end()) != entry.named.end()) {
        throw ReservationInvalid("pipe_ids: a pipe named twice", "pipe_ids");
    }
    entry.start = std::max(entry.start, now);
    if (entry.end <= now) {
        throw ReservationInvalid(fmt::format("end {}: in the past", when(entry.end)), "end");
    }
    if (entry.end <= entry.start) {
        throw ReservationInvalid(
            fmt::format("end {}: expected after the start {}", when(entry.end), when(entry.start)),
            "end");
    }
    if (entries_.count(entry.id)) {
        throw std::logic_error("reservation " + entry.id + ": the id is taken");
    }
    std::vector<const ReservationEntry*> overlapping;
    for (const auto& [id, other] : entries_) {
        if (!overlap(entry, other)) continue;
        overlapping.push_back(&other);
        for (const auto& pipe : entry.named) {
            if (std::binary_search(other.named.begin(), other.named.end(), pipe)) {
                throw ReservationConflict(
                    fmt::format("pipe {} is reserved by {} from {} to {}", to_string(pipe), id,
                                when(other.start), when(other.end)),
                    id);
            }
        }
    }
    if (entry.size() > alive_pipes) {
        throw ReservationConflict(
            fmt::format("{} pipes asked; the alive nodes have {}", entry.size(), alive_pipes), "");
    }
    if (const Peak peak = peak_of(entry, overlapping); peak.held > alive_pipes) {
        throw ReservationConflict(
            fmt::format("with {} (and the reservations active at {}) {} pipes would be "
                        "reserved; the alive nodes have {}",
                        peak.with->id, when(peak.at), peak.held, alive_pipes),
            peak.with->id);
    }
    const std::string id = entry.id;
    return entries_.emplace(id, std::move(entry)).first->second;
}

void ReservationBook::restore(ReservationEntry entry) {
    std::sort(entry.named.begin(), entry.named.end());
    const std::string id = entry.id;
    if (!entries_.emplace(id, std::move(entry)).second) {
        throw std::logic_error("reservation " + id + ": restored twice");
    }
}

std::optional<ReservationEntry> ReservationBook::remove(const std::string& id) {
    const auto found = entries_.find(id);
    if (found == entries_.end()) return std::nullopt;
    ReservationEntry out = std::move(found->second);
    entries_.erase(found);
    return out;
}

const ReservationEntry* ReservationBook::find(const std::string& id) const {
    const auto found = entries_.find(id);
    return found == entries_.end() ? nullptr : &found->second;
}

std::vector<ReservationEntry> ReservationBook::expire(WallTime now) {
    std::vector<ReservationEntry> out;
    for (auto it = entries_.begin(); it != entries_.end();) {
        if (it->second.end <= now) {
            out.push_back(std::move(it->second));
            it = entries_.erase(it);
        } else {
            ++it;
        }
    }
    return out;
}

std::vector<const ReservationEntry*> ReservationBook::entries() const {
    std::vector<const ReservationEntry*> out;
    for (const auto& [id, entry] : entries_) out.push_back(&entry);
    std::sort(out.begin(), out.end(), [](const auto* a, const auto* b) {
        return std::tie(a->start, a->id) < std::tie(b->start, b->id);
    });
    return out;
}

Allowance ReservationBook::allowance(const std::string& application, const std::string& reservation,
                                     const std::map<std::string, std::size_t>& in_use, WallTime now,
                                     const std::set<std::string>& reclaimed) const {
    Allowance out;
    if (!reservation.empty()) {
        const ReservationEntry* own = find(reservation);
        if (!own || own->application != application) {
            throw std::out_of_range("no reservation '" + reservation + "'");
        }
        if (!own->active(now)) {
            throw ReservationConflict(fmt::format("reservation {} is not active: it runs from {} "
                                                  "to {}",
                                                  reservation, when(own->start), when(own->end)),
                                      reservation);
        }
        if (!own->named.empty()) out.only.emplace(own->named.begin(), own->named.end());
    }
    withhold(out, application, in_use, now, reclaimed);
    return out;
}

void ReservationBook::withhold(Allowance& out, const std::optional<std::string>& application,
                               const std::map<std::string, std::size_t>& in_use, WallTime now,
                               const std::set<std::string>& reclaimed) const {
    for (const auto& [id, entry] : entries_) {
        if (entry.application == application || !entry.keeps(now, reclaimed)) continue;
        out.withheld.insert(entry.named.begin(), entry.named.end());
        if (entry.pipes > 0) {
            const auto used = in_use.find(id);
            const std::size_t held = used == in_use.end() ? 0 : used->second;
            out.withheld_count += entry.pipes > held ? entry.pipes - held : 0;
        }
    }
}

std::string ReservationBook::binding(const std::string& application,
                                     const std::set<PipeName>& pipes, WallTime now) const {
    const ReservationEntry* counted = nullptr;
    for (const auto& [id, entry] : entries_) {
        if (entry.application != application || !entry.active(now)) continue;
        for (const auto& pipe : entry.named) {
            if (pipes.count(pipe)) return id;
        }
        if (entry.pipes > 0 && (!counted || entry.end < counted->end)) counted = &entry;
    }
    return counted ? counted->id : std::string();
}

std::vector<HandOver> ReservationBook::hand_overs(const std::vector<Holding>& holdings,
                                                  const std::set<PipeName>& free, WallTime at,
                                                  const std::set<std::string>& reclaimed) const {
    std::vector<HandOver> out;
    std::set<std::string> handed;
    std::set<std::string> owners;
    for (const auto& [id, entry] : entries_) {
        if (entry.active(at)) owners.insert(entry.application);
    }
    for (const auto& [id, entry] : entries_) {
        if (!entry.keeps(at, reclaimed) || entry.named.empty()) continue;
        for (const Holding& holding : holdings) {
            if (handed.count(holding.id) || holding.application == entry.application) continue;
            if (std::any_of(entry.named.begin(), entry.named.end(),
                            [&](const PipeName& p) { return holding.pipes.count(p) > 0; })) {
                handed.insert(holding.id);
                out.push_back({holding.id, id});
            }
        }
    }
    for (;;) {
        std::map<std::string, std::size_t> in_use;
        std::set<PipeName> open = free;
        for (const Holding& holding : holdings) {
            if (handed.count(holding.id)) {
                open.insert(holding.pipes.begin(), holding.pipes.end());
            } else if (!holding.reservation.empty()) {
                in_use[holding.reservation] += holding.pipes.size();
            }
        }
        Allowance kept;
        withhold(kept, std::nullopt, in_use, at, reclaimed);
        const auto available = static_cast<std::size_t>(std::count_if(
            open.begin(), open.end(), [&](const PipeName& p) { return !kept.withheld.count(p); }));
        if (available >= kept.withheld_count) break;
        const ReservationEntry* short_of = nullptr;
        for (const ReservationEntry* entry : entries()) {
            const auto used = in_use.find(entry->id);
            const std::size_t held = used == in_use.end() ? 0 : used->second;
            if (entry->keeps(at, reclaimed) && entry->pipes > held) {
                short_of = entry;
                break;
            }
        }
        const Holding* youngest = nullptr;
        for (const Holding& holding : holdings) {
            if (handed.count(holding.id) || !holding.reservation.empty() ||
                owners.count(holding.application)) {
                continue;
            }
            if (!youngest || holding.opened > youngest->opened) youngest = &holding;
        }
        if (!youngest || !short_of) break;
        handed.insert(youngest->id);
        out.push_back({youngest->id, short_of->id});
    }
    return out;
}

std::map<std::string, WallTime> ReservationBook::deadlines(const std::vector<Holding>& holdings,
                                                           const std::set<PipeName>& free,
                                                           WallTime now) const {
    std::set<WallTime> starts;
    for (const auto& [id, entry] : entries_) {
        if (entry.start > now) starts.insert(entry.start);
    }
    std::map<std::string, WallTime> out;
    for (const WallTime at : starts) {
        std::vector<Holding> staying;
        std::set<PipeName> open = free;
        for (const Holding& holding : holdings) {
            if (out.count(holding.id)) {
                open.insert(holding.pipes.begin(), holding.pipes.end());
            } else {
                staying.push_back(holding);
            }
        }
        for (const HandOver& due : hand_overs(staying, open, at)) out.emplace(due.session, at);
    }
    return out;
}

std::string ReservationBook::shortfall(const ReservationEntry& entry,
                                       const std::set<PipeName>& alive) const {
    for (const auto& pipe : entry.named) {
        if (!alive.count(pipe)) return fmt::format("pipe {} is on no alive node", to_string(pipe));
    }
    std::vector<const ReservationEntry*> overlapping;
    for (const auto& [id, other] : entries_) {
        if (id != entry.id && overlap(entry, other)) overlapping.push_back(&other);
    }
    if (const Peak peak = peak_of(entry, overlapping); peak.held > alive.size()) {
        return fmt::format("{} pipes reserved at {}{}; the alive nodes have {}", peak.held,
                           when(peak.at), peak.with ? " with " + peak.with->id : std::string(),
                           alive.size());
    }
    return {};
}

}  // namespace tessera::server
