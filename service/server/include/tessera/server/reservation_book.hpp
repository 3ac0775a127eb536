// Reservations of pipes over time, per application, and what they leave a
// new session. Pure: the caller passes the clock's time and the inventory's
// size, the book keeps nothing else.
//
// A reservation holds either a count of pipes (whichever are free when a
// session needs them) or named pipes ("NODE_NAME/INDEX", by node name so
// that they survive a server restart, where node ids are reissued), over
// [start, end). Two reservations conflict when they overlap in time and
// name a pipe in common, or when, at some moment of their overlap, the
// reservations active then would hold more pipes than the alive nodes have.
//
// While a reservation is active, its pipes are withheld from every other
// application: its named pipes, and as many free pipes as its count minus
// what its own sessions already hold. A session of its application may use
// them. Past its end it is gone, and its pipes free.
//
// A reservation that lends (Lend) withholds nothing its application leaves
// idle: other applications' sessions borrow those pipes. The caller names
// the reservations it takes back as `reclaimed`, which then keep their
// pipes as if they lent none: the server takes back what is lent until
// needed when its application's session asks for it, and asks the same
// of what is lent never mind only to see who borrows it.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tessera/server/field_error.hpp"

namespace tessera::server {

using WallClock = std::chrono::system_clock;
using WallTime = WallClock::time_point;

// A node's pipe by the node's name: "render-3/1".
struct PipeName {
    std::string node;
    int index = 0;
    friend auto operator<=>(const PipeName&, const PipeName&) = default;
};

// Throws std::invalid_argument naming `text` when it is not "NAME/INDEX".
PipeName parse_pipe_name(const std::string& text);
std::string to_string(const PipeName& pipe);

// What a reservation does with the pipes its application leaves idle.
enum class Lend {
    none,          // keeps them for its application alone
    until_needed,  // lends them until its application asks for them
    never_mind,    // lends them for the rest of its window
};

struct ReservationEntry {
    std::string id;
    std::string application;
    std::uint32_t pipes = 0;      // a count; 0 when `named` is set
    std::vector<PipeName> named;  // sorted, unique
    WallTime start;
    WallTime end;
    Lend lend = Lend::none;

    bool active(WallTime now) const { return start <= now && now < end; }
    std::size_t size() const { return pipes > 0 ? pipes : named.size(); }
    // Whether it keeps its idle pipes at `now`: active, and lending
    // nothing or taken back (`reclaimed`).
    bool keeps(WallTime now, const std::set<std::string>& reclaimed) const {
        return active(now) && (lend == Lend::none || reclaimed.count(id) > 0);
    }
};

// The reservation `conflicting` names ("r3"); empty when the request
// collides with the inventory's size alone.
class ReservationConflict : public std::runtime_error {
public:
    ReservationConflict(const std::string& message, std::string conflicting)
        : std::runtime_error(message), conflicting_(std::move(conflicting)) {}
    const std::string& conflicting() const { return conflicting_; }

private:
    std::string conflicting_;
};

// A request that is wrong in itself: the field at fault and why.
class ReservationInvalid : public FieldError {
public:
    using FieldError::FieldError;
};

// What pipes a new session of an application may take now.
struct Allowance {
    std::set<PipeName> withheld;     // named pipes other applications hold
    std::size_t withheld_count = 0;  // free pipes counted reservations keep for others
    // Set for a session admitted on a reservation of named pipes: those
    // pipes and no others.
    std::optional<std::set<PipeName>> only;
};

// A session as the calendar sees it: the pipes it holds, by name.
struct Holding {
    std::string id;
    std::string application;
    std::string reservation;  // the one it was admitted on; empty: none
    std::set<PipeName> pipes;
    unsigned long opened = 0;  // the order sessions were opened in
};

// A session that gives its pipes up to a reservation.
struct HandOver {
    std::string session;
    std::string reservation;
    friend bool operator==(const HandOver&, const HandOver&) = default;
};

class ReservationBook {
public:
    // Adds `entry` (its id and application set by the caller), starting it
    // no earlier than `now`. Throws ReservationInvalid (an end not after the
    // start or in the past, no pipes, both a count and names, a count above
    // the limit) or ReservationConflict naming the reservation it collides
    // with. Returns the entry as kept.
    const ReservationEntry& add(ReservationEntry entry, std::size_t alive_pipes, WallTime now);

    // Adds a reservation that was accepted before (a restart): no checks
    // but the id's uniqueness.
    void restore(ReservationEntry entry);

    std::optional<ReservationEntry> remove(const std::string& id);
    const ReservationEntry* find(const std::string& id) const;

    // Removes and returns the reservations that ended by `now`.
    std::vector<ReservationEntry> expire(WallTime now);

    // By start, then id.
    std::vector<const ReservationEntry*> entries() const;

    // What a session of `application` may use now. `reservation` names the
    // one to admit it on; empty: free pipes, the application's reserved
    // ones among them. `in_use` is, per reservation id, how many pipes the
    // sessions admitted on it hold. Throws std::out_of_range when
    // `reservation` is no reservation of `application` (to the caller it
    // does not exist), ReservationConflict when it is not active now.
    // Reservations that lend withhold nothing, but those `reclaimed`.
    Allowance allowance(const std::string& application, const std::string& reservation,
                        const std::map<std::string, std::size_t>& in_use, WallTime now,
                        const std::set<std::string>& reclaimed = {}) const;

    // The reservation a session of `application` placed on `pipes` is
    // admitted on, when it named none: the active one of `application`
    // whose named pipes it uses, else its active count reservation that
    // ends first; empty: none.
    std::string binding(const std::string& application, const std::set<PipeName>& pipes,
                        WallTime now) const;

    // The hand-over rules: who gives pipes up at `at` so that the
    // reservations that keep their pipes then (ReservationEntry::keeps)
    // have them. First every holding of another application on one of
    // their named pipes; then, while the pipes free (`free`, and those of
    // the holdings handed over) are fewer than their counts still lack,
    // the youngest holding on no reservation, of an application with none
    // active then. In that order, each holding once.
    std::vector<HandOver> hand_overs(const std::vector<Holding>& holdings,
                                     const std::set<PipeName>& free, WallTime at,
                                     const std::set<std::string>& reclaimed = {}) const;

    // When each of `holdings` must hand its pipes over, if nothing else
    // changes: the start of the first reservation after `now` at which
    // hand_overs names it, those handed over at earlier starts leaving
    // their pipes free. A reservation that lends takes nothing at its
    // start: its application has no session on it yet. Holdings absent
    // from the result keep their pipes.
    std::map<std::string, WallTime> deadlines(const std::vector<Holding>& holdings,
                                              const std::set<PipeName>& free, WallTime now) const;

    // Whether `entry` will have its pipes at its start as the alive pipes
    // stand now (`alive`, by name): empty when it will, else what it
    // lacks, a named pipe no alive node has or a peak of the reservations
    // overlapping it above their number.
    std::string shortfall(const ReservationEntry& entry, const std::set<PipeName>& alive) const;

private:
    // Adds to `out` what the reservations that keep their pipes at `now`
    // withhold from `application` (nothing: from everyone).
    void withhold(Allowance& out, const std::optional<std::string>& application,
                  const std::map<std::string, std::size_t>& in_use, WallTime now,
                  const std::set<std::string>& reclaimed) const;

    std::map<std::string, ReservationEntry> entries_;
};

}  // namespace tessera::server
