// The reservation book: what conflicts, and what a reservation withholds
// from the other applications while it is active.
#include "tessera/server/reservation_book.hpp"

#include <gtest/gtest.h>

namespace tessera::server {
namespace {

using std::chrono::hours;
using std::chrono::minutes;

// A fixed clock: the book is pure and takes time as an argument.
const WallTime now = WallTime(std::chrono::seconds(1'800'000'000));

ReservationEntry counted(std::string id, std::string application, std::uint32_t pipes,
                         WallTime start, WallTime end) {
    ReservationEntry entry;
    entry.id = std::move(id);
    entry.application = std::move(application);
    entry.pipes = pipes;
    entry.start = start;
    entry.end = end;
    return entry;
}

ReservationEntry named(std::string id, std::string application, std::vector<PipeName> pipes,
                       WallTime start, WallTime end) {
    ReservationEntry entry = counted(std::move(id), std::move(application), 0, start, end);
    entry.named = std::move(pipes);
    return entry;
}

TEST(PipeName, ParsesNodeAndIndex) {
    EXPECT_EQ(parse_pipe_name("render-3/1"), (PipeName{"render-3", 1}));
    EXPECT_EQ(parse_pipe_name("a/b/0"), (PipeName{"a/b", 0}));
    EXPECT_EQ(to_string(PipeName{"w", 2}), "w/2");
    for (const char* bad : {"", "w", "w/", "/0", "w/x", "w/-1", "w/1x"}) {
        EXPECT_THROW(parse_pipe_name(bad), std::invalid_argument) << bad;
    }
}

TEST(ReservationBook, AcceptsWhatFitsAndStartsNoEarlierThanNow) {
    ReservationBook book;
    const auto& kept = book.add(counted("r1", "a1", 2, now - hours(1), now + hours(1)), 4, now);
    EXPECT_EQ(kept.start, now);
    EXPECT_TRUE(kept.active(now));
    EXPECT_FALSE(kept.active(now + hours(1)));
    book.add(counted("r2", "a2", 2, now, now + hours(1)), 4, now);
    EXPECT_EQ(book.entries().size(), 2u);
}

TEST(ReservationBook, RefusesRequestsWrongInThemselves) {
    ReservationBook book;
    auto field_of = [&](ReservationEntry entry) {
        try {
            book.add(std::move(entry), 8, now);
        } catch (const ReservationInvalid& e) {
            return e.field();
        }
        return std::string("accepted");
    };
    EXPECT_EQ(field_of(counted("r", "a", 0, now, now + hours(1))), "pipes");
    EXPECT_EQ(field_of(counted("r", "a", 5000, now, now + hours(1))), "pipes");
    EXPECT_EQ(field_of(counted("r", "a", 1, now, now - minutes(1))), "end");
    EXPECT_EQ(field_of(counted("r", "a", 1, now + hours(2), now + hours(1))), "end");
    auto both = named("r", "a", {{"w", 0}}, now, now + hours(1));
    both.pipes = 1;
    EXPECT_EQ(field_of(both), "pipes");
    EXPECT_EQ(field_of(named("r", "a", {{"w", 0}, {"w", 0}}, now, now + hours(1))), "pipe_ids");
    EXPECT_TRUE(book.entries().empty());
}

TEST(ReservationBook, SamePipesOverlappingInTimeConflictNamingTheOther) {
    ReservationBook book;
    book.add(named("r1", "a1", {{"w1", 0}, {"w2", 0}}, now, now + hours(2)), 4, now);
    try {
        book.add(named("r2", "a2", {{"w2", 0}}, now + hours(1), now + hours(3)), 4, now);
        FAIL() << "accepted";
    } catch (const ReservationConflict& e) {
        EXPECT_EQ(e.conflicting(), "r1");
        EXPECT_NE(std::string(e.what()).find("w2/0"), std::string::npos) << e.what();
    }
    // Back to back is no overlap: [start, end).
    book.add(named("r3", "a2", {{"w2", 0}}, now + hours(2), now + hours(3)), 4, now);
    // Other pipes at the same time are fine.
    book.add(named("r4", "a2", {{"w3", 0}}, now, now + hours(2)), 4, now);
}

TEST(ReservationBook, CountsConflictWhenTogetherTheyExceedThePipes) {
    ReservationBook book;
    book.add(counted("r1", "a1", 2, now, now + hours(2)), 4, now);
    book.add(counted("r2", "a2", 1, now + hours(1), now + hours(3)), 4, now);
    // At now+1h, r1 and r2 hold 3 of 4: a second pipe then is one too many,
    // though at its own start (now+30min) only r1 is active.
    try {
        book.add(counted("r3", "a3", 2, now + minutes(30), now + hours(4)), 4, now);
        FAIL() << "accepted";
    } catch (const ReservationConflict& e) {
        EXPECT_EQ(e.conflicting(), "r2") << e.what();
    }
    book.add(counted("r3", "a3", 1, now + minutes(30), now + hours(4)), 4, now);
    // More than there is at all.
    try {
        book.add(counted("r5", "a3", 5, now + hours(10), now + hours(11)), 4, now);
        FAIL() << "accepted";
    } catch (const ReservationConflict& e) {
        EXPECT_EQ(e.conflicting(), "");
    }
}

TEST(ReservationBook, WithholdsOtherApplicationsPipesWhileActive) {
    ReservationBook book;
    book.add(named("r1", "a1", {{"w1", 0}}, now, now + hours(1)), 4, now);
    book.add(counted("r2", "a2", 2, now, now + hours(1)), 4, now);
    book.add(counted("r3", "a3", 1, now + hours(2), now + hours(3)), 4, now);

    const auto for_a3 = book.allowance("a3", "", {}, now);
    EXPECT_EQ(for_a3.withheld, (std::set<PipeName>{{"w1", 0}}));
    EXPECT_EQ(for_a3.withheld_count, 2u);
    // What r2's sessions hold already is no longer kept free for them.
    EXPECT_EQ(book.allowance("a3", "", {{"r2", 1}}, now).withheld_count, 1u);
    EXPECT_EQ(book.allowance("a3", "", {{"r2", 3}}, now).withheld_count, 0u);
    // Its own reservations withhold nothing from an application.
    const auto for_a1 = book.allowance("a1", "", {}, now);
    EXPECT_TRUE(for_a1.withheld.empty());
    EXPECT_EQ(for_a1.withheld_count, 2u);
    // Once ended, nothing is withheld.
    EXPECT_EQ(book.allowance("a3", "", {}, now + hours(1)).withheld_count, 0u);
}

TEST(ReservationBook, AdmitsOnANamedReservationItsPipesOnly) {
    ReservationBook book;
    book.add(named("r1", "a1", {{"w1", 0}, {"w1", 1}}, now, now + hours(1)), 4, now);
    book.add(counted("r2", "a1", 1, now + hours(2), now + hours(3)), 4, now);
    const auto on_r1 = book.allowance("a1", "r1", {}, now);
    ASSERT_TRUE(on_r1.only);
    EXPECT_EQ(*on_r1.only, (std::set<PipeName>{{"w1", 0}, {"w1", 1}}));
    // Another application's reservation does not exist for it.
    EXPECT_THROW(book.allowance("a2", "r1", {}, now), std::out_of_range);
    EXPECT_THROW(book.allowance("a1", "r9", {}, now), std::out_of_range);
    // Not yet begun: a conflict naming it.
    try {
        book.allowance("a1", "r2", {}, now);
        FAIL() << "admitted";
    } catch (const ReservationConflict& e) {
        EXPECT_EQ(e.conflicting(), "r2");
    }
}

TEST(ReservationBook, BindsASessionToTheReservationWhosePipesItUses) {
    ReservationBook book;
    book.add(named("r1", "a1", {{"w1", 0}}, now, now + hours(1)), 4, now);
    book.add(counted("r2", "a1", 1, now, now + hours(2)), 4, now);
    book.add(counted("r3", "a1", 1, now, now + minutes(30)), 4, now);
    EXPECT_EQ(book.binding("a1", {{"w1", 0}}, now), "r1");
    // Not on r1's pipes: the count reservation that ends first.
    EXPECT_EQ(book.binding("a1", {{"w2", 0}}, now), "r3");
    EXPECT_EQ(book.binding("a2", {{"w1", 0}}, now), "");
}

TEST(ReservationBook, ExpiresEndedReservations) {
    ReservationBook book;
    book.add(counted("r1", "a1", 1, now, now + hours(1)), 4, now);
    book.add(counted("r2", "a1", 1, now, now + hours(2)), 4, now);
    const auto ended = book.expire(now + hours(1));
    ASSERT_EQ(ended.size(), 1u);
    EXPECT_EQ(ended[0].id, "r1");
    EXPECT_EQ(book.find("r1"), nullptr);
    EXPECT_NE(book.find("r2"), nullptr);
    EXPECT_TRUE(book.remove("r2"));
    EXPECT_FALSE(book.remove("r2"));
}

// Deadlines: when a session must hand its pipes over, by the hand-over's
// rules, known from the moment it is admitted.

Holding holding(std::string id, std::string application, std::set<PipeName> pipes,
                unsigned long opened, std::string reservation = {}) {
    return Holding{std::move(id), std::move(application), std::move(reservation), std::move(pipes),
                   opened};
}

TEST(ReservationDeadlines, ASessionOnANamedPipeOfAFutureReservationHasItsStart) {
    ReservationBook book;
    book.add(named("r1", "a", {{"w1", 0}}, now + hours(1), now + hours(2)), 2, now);
    const auto due = book.deadlines(
        {holding("s1", "b", {{"w1", 0}}, 1), holding("s2", "b", {{"w2", 0}}, 2)}, {}, now);
    ASSERT_EQ(due.size(), 1u);
    EXPECT_EQ(due.at("s1"), now + hours(1));
}

TEST(ReservationDeadlines, TheOwnersSessionsKeepTheirPipes) {
    ReservationBook book;
    book.add(named("r1", "a", {{"w1", 0}}, now + hours(1), now + hours(2)), 2, now);
    EXPECT_TRUE(book.deadlines({holding("s1", "a", {{"w1", 0}}, 1)}, {}, now).empty());
}

TEST(ReservationDeadlines, ACountShortOfFreePipesTakesTheYoungestFirst) {
    ReservationBook book;
    // Three pipes, one free; a reservation of two from in an hour needs
    // one more: the youngest session's.
    book.add(counted("r1", "a", 2, now + hours(1), now + hours(2)), 3, now);
    const auto due = book.deadlines(
        {holding("s1", "b", {{"w1", 0}}, 1), holding("s2", "c", {{"w2", 0}}, 2)}, {{"w3", 0}}, now);
    ASSERT_EQ(due.size(), 1u);
    EXPECT_EQ(due.at("s2"), now + hours(1));
}

TEST(ReservationDeadlines, EnoughFreePipesMeansNoDeadline) {
    ReservationBook book;
    book.add(counted("r1", "a", 1, now + hours(1), now + hours(2)), 2, now);
    EXPECT_TRUE(book.deadlines({holding("s1", "b", {{"w1", 0}}, 1)}, {{"w2", 0}}, now).empty());
}

TEST(ReservationDeadlines, TheFirstReservationThatNeedsThePipesSetsTheDeadline) {
    ReservationBook book;
    book.add(counted("r1", "a", 1, now + hours(1), now + hours(2)), 2, now);
    book.add(counted("r2", "c", 2, now + hours(3), now + hours(4)), 2, now);
    // One free pipe meets the first; the second needs both.
    const auto due = book.deadlines({holding("s1", "b", {{"w1", 0}}, 1)}, {{"w2", 0}}, now);
    ASSERT_EQ(due.size(), 1u);
    EXPECT_EQ(due.at("s1"), now + hours(3));
}

TEST(ReservationDeadlines, ActiveReservationsAreTheHandOversBusinessNotADeadline) {
    ReservationBook book;
    book.add(named("r1", "a", {{"w1", 0}}, now, now + hours(1)), 1, now);
    EXPECT_TRUE(book.deadlines({holding("s1", "b", {{"w1", 0}}, 1)}, {}, now).empty());
}

TEST(ReservationDeadlines, TouchingWindowsHandOverAtTheSecondsStart) {
    ReservationBook book;
    // r1 ends as r2 begins, on the same pipe: they do not conflict, and
    // r1's owner hands the pipe to r2's at that moment.
    book.add(named("r1", "a", {{"w1", 0}}, now + hours(1), now + hours(2)), 1, now);
    book.add(named("r2", "b", {{"w1", 0}}, now + hours(2), now + hours(3)), 1, now);
    const auto due = book.deadlines({holding("s1", "a", {{"w1", 0}}, 1, "r1")}, {}, now);
    ASSERT_EQ(due.size(), 1u);
    EXPECT_EQ(due.at("s1"), now + hours(2));
}

// Lending: what a reservation leaves idle, other applications borrow.

ReservationEntry lending(ReservationEntry entry, Lend lend) {
    entry.lend = lend;
    return entry;
}

TEST(ReservationLending, AReservationThatLendsWithholdsNothingUntilTakenBack) {
    ReservationBook book;
    book.add(lending(named("r1", "a", {{"w1", 0}}, now, now + hours(1)), Lend::until_needed), 3,
             now);
    book.add(lending(counted("r2", "a", 1, now, now + hours(1)), Lend::never_mind), 3, now);
    const auto idle = book.allowance("b", "", {}, now);
    EXPECT_TRUE(idle.withheld.empty());
    EXPECT_EQ(idle.withheld_count, 0u);
    const auto taken_back = book.allowance("b", "", {}, now, {"r1"});
    EXPECT_EQ(taken_back.withheld, (std::set<PipeName>{{"w1", 0}}));
    EXPECT_EQ(taken_back.withheld_count, 0u);
    EXPECT_EQ(book.allowance("b", "", {}, now, {"r1", "r2"}).withheld_count, 1u);
}

TEST(ReservationLending, TakenBackTheBorrowersHandOverNamedFirstThenTheYoungest) {
    ReservationBook book;
    book.add(lending(named("r1", "a", {{"w1", 0}}, now, now + hours(1)), Lend::until_needed), 4,
             now);
    book.add(lending(counted("r2", "a", 1, now, now + hours(1)), Lend::until_needed), 4, now);
    const std::vector<Holding> held{holding("s1", "b", {{"w2", 0}}, 1),
                                    holding("s2", "c", {{"w3", 0}}, 2),
                                    holding("s3", "b", {{"w1", 0}}, 3)};
    // Lending, nobody hands over.
    EXPECT_TRUE(book.hand_overs(held, {}, now).empty());
    // Taken back: s3 leaves r1's named pipe; r2's count of one is then
    // short of free pipes (w1 is r1's), and s2 is the youngest left.
    EXPECT_EQ(book.hand_overs(held, {}, now, {"r1", "r2"}),
              (std::vector<HandOver>{{"s3", "r1"}, {"s2", "r2"}}));
    // A free pipe meets r2's count.
    EXPECT_EQ(book.hand_overs(held, {{"w4", 0}}, now, {"r1", "r2"}),
              (std::vector<HandOver>{{"s3", "r1"}}));
}

TEST(ReservationLending, AReservationToComeThatLendsSetsNoDeadline) {
    ReservationBook book;
    book.add(
        lending(named("r1", "a", {{"w1", 0}}, now + hours(1), now + hours(2)), Lend::until_needed),
        2, now);
    EXPECT_TRUE(book.deadlines({holding("s1", "b", {{"w1", 0}}, 1)}, {}, now).empty());
}

// Guarantees: what a reservation lacks as the alive pipes stand.

TEST(ReservationShortfall, NamesTheMissingPipeOrThePeak) {
    ReservationBook book;
    const auto& r1 =
        book.add(named("r1", "a", {{"w1", 0}, {"w9", 0}}, now + hours(1), now + hours(2)), 3, now);
    EXPECT_EQ(book.shortfall(r1, {{"w1", 0}, {"w2", 0}, {"w3", 0}}),
              "pipe w9/0 is on no alive node");
    const auto& r2 = book.add(counted("r2", "b", 1, now, now + hours(3)), 3, now);
    EXPECT_EQ(book.shortfall(r2, {{"w1", 0}, {"w9", 0}, {"w3", 0}}), "");
    // One node lost since: three reserved at r1's start, two alive.
    EXPECT_EQ(book.shortfall(r2, {{"w1", 0}, {"w9", 0}}),
              "3 pipes reserved at 2027-01-15T09:00:00Z with r1; the alive nodes have 2");
}

}  // namespace
}  // namespace tessera::server
