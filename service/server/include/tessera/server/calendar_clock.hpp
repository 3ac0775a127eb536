// The calendar's time within one run of the server: the wall clock read
// once, when the run starts, advanced by the monotonic clock from then on.
// Reservations are wall times (a person's calendar), but a step of the wall
// clock while the server runs (a correction, `date -s`) must neither start
// a reservation early nor hold a hand-over back: deadlines within a run
// follow the monotonic clock, and the wall clock is read again at the next
// start.
#pragma once

#include <chrono>

#include "tessera/server/reservation_book.hpp"

namespace tessera::server {

class CalendarClock {
public:
    using Steady = std::chrono::steady_clock;

    explicit CalendarClock(WallTime wall = WallClock::now(),
                           Steady::time_point steady = Steady::now())
        : wall_(wall), steady_(steady) {}

    WallTime at(Steady::time_point steady) const {
        return wall_ + std::chrono::duration_cast<WallClock::duration>(steady - steady_);
    }
    WallTime now() const { return at(Steady::now()); }

private:
    WallTime wall_;
    Steady::time_point steady_;
};

}  // namespace tessera::server
