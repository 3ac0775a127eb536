// The calendar clock: within a run, wall time advanced by the monotonic
// clock, so that a step of the wall clock moves no deadline.
#include "tessera/server/calendar_clock.hpp"

#include <gtest/gtest.h>

namespace tessera::server {
namespace {

using std::chrono::seconds;

TEST(CalendarClock, AdvancesByTheMonotonicClockFromTheWallTimeItStartedAt) {
    const WallTime wall = WallTime(seconds(1'800'000'000));
    const CalendarClock::Steady::time_point steady{seconds(500)};
    const CalendarClock clock(wall, steady);
    EXPECT_EQ(clock.at(steady), wall);
    EXPECT_EQ(clock.at(steady + seconds(90)), wall + seconds(90));
    EXPECT_EQ(clock.at(steady + std::chrono::milliseconds(1)), wall + std::chrono::milliseconds(1));
}

TEST(CalendarClock, ReadsTheWallClockOnceAtItsStart) {
    const CalendarClock clock;
    const auto before = WallClock::now();
    // Within a run its reading and the wall clock's agree but for a step
    // of the wall clock since: none in a test, so within a second.
    EXPECT_LT(std::chrono::abs(clock.now() - before), seconds(1));
}

}  // namespace
}  // namespace tessera::server
