// The compositing schedules (sort_last_schedule.cpp): IceT's factors for
// radix-k, rounds whose sends and receives pair up, bands that tile the
// viewport, and groups of consecutive children.
#include "tessera/core/sort_last_schedule.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace tessera::core {
namespace {

using ::testing::ElementsAre;

TEST(SortLastSchedule, NamesRoundTripThroughTheOneTable) {
    for (const Compositing c : compositings) EXPECT_EQ(compositing_named(compositing_name(c)), c);
    EXPECT_EQ(compositing_named("radix-k"), std::nullopt);
}

TEST(SortLastSchedule, PartsCountFromTheTopAndShareTheirEdges) {
    const Band band{.25, 1};
    EXPECT_EQ(band.part(0, 3).top, 1);
    EXPECT_EQ(band.part(2, 3).bottom, .25);
    for (std::size_t i = 0; i + 1 < 3; ++i)
        EXPECT_EQ(band.part(i, 3).bottom, band.part(i + 1, 3).top);
    EXPECT_EQ(Band{}.part(0, 2), (Band{.5, 1}));
}

// The values IceT 2.2's radixkGetK gives with ICET_MAGIC_K 8 (and 3, 2).
TEST(SortLastSchedule, RadixKFactorsFollowIceT) {
    EXPECT_THAT(radix_k_factors(1, 8), ElementsAre());
    EXPECT_THAT(radix_k_factors(4, 8), ElementsAre(4u));
    EXPECT_THAT(radix_k_factors(8, 8), ElementsAre(8u));
    EXPECT_THAT(radix_k_factors(12, 8), ElementsAre(6u, 2u));
    EXPECT_THAT(radix_k_factors(16, 8), ElementsAre(8u, 2u));
    EXPECT_THAT(radix_k_factors(64, 8), ElementsAre(8u, 8u));
    EXPECT_THAT(radix_k_factors(17, 8), ElementsAre(17u));
    EXPECT_THAT(radix_k_factors(34, 8), ElementsAre(2u, 17u));
    EXPECT_THAT(radix_k_factors(12, 3), ElementsAre(3u, 2u, 2u));
    EXPECT_THAT(radix_k_factors(6, 2), ElementsAre(2u, 3u));
    EXPECT_THROW(radix_k_factors(4, 1), std::invalid_argument);
}

TEST(SortLastSchedule, DirectSendIsOneRoundAndBinarySwapHalvesEachRound) {
    const SortLastSchedule direct = sort_last_schedule(Compositing::direct_send, 5);
    for (const Participant& p : direct.participants) EXPECT_EQ(p.rounds.size(), 1u);
    EXPECT_EQ(direct.participants[2].rounds[0].sends.size(), 4u);
    const SortLastSchedule swap = sort_last_schedule(Compositing::binary_swap, 8);
    for (const Participant& p : swap.participants) {
        ASSERT_EQ(p.rounds.size(), 3u);
        for (const Round& r : p.rounds) EXPECT_EQ(r.sends.size(), 1u);
    }
    // Radix-k with k = 2 on a power of two is binary swap.
    const SortLastSchedule radix = sort_last_schedule(Compositing::radix_k, 8, 2);
    for (std::size_t i = 0; i < 8; ++i) {
        EXPECT_EQ(radix.participants[i].rounds, swap.participants[i].rounds) << i;
    }
}

TEST(SortLastSchedule, BinarySwapFoldsTheChildrenBeyondAPowerOfTwo) {
    const SortLastSchedule s = sort_last_schedule(Compositing::binary_swap, 7);
    // 7 = 4 + 3: children 1, 3 and 5 fold into 0, 2 and 4.
    for (std::size_t i = 0; i < 7; ++i) {
        const Participant& p = s.participants[i];
        const bool folds = i < 6 && i % 2 == 1;
        EXPECT_EQ(p.fold_to, folds ? std::optional<std::size_t>(i - 1) : std::nullopt) << i;
        EXPECT_EQ(p.fold_from,
                  i < 6 && i % 2 == 0 ? std::optional<std::size_t>(i + 1) : std::nullopt)
            << i;
        EXPECT_EQ(p.rounds.size(), folds ? 0u : 2u) << i;
        EXPECT_EQ(p.tile.has_value(), !folds) << i;
    }
}

class EverySchedule
    : public ::testing::TestWithParam<std::tuple<Compositing, std::size_t, std::size_t>> {
protected:
    SortLastSchedule schedule() const {
        const auto [compositing, n, k] = GetParam();
        return sort_last_schedule(compositing, n, k);
    }
};

// What one participant sends in a round, its peer composites in that
// round: the part the peer keeps.
TEST_P(EverySchedule, SendsAndReceivesPairUp) {
    const SortLastSchedule s = schedule();
    for (std::size_t from = 0; from < s.participants.size(); ++from) {
        const Participant& p = s.participants[from];
        for (std::size_t r = 0; r < p.rounds.size(); ++r) {
            for (const Send& send : p.rounds[r].sends) {
                const Participant& peer = s.participants.at(send.to);
                ASSERT_LT(r, peer.rounds.size());
                const auto& receives = peer.rounds[r].receives;
                EXPECT_EQ(std::count(receives.begin(), receives.end(), from), 1);
                EXPECT_EQ(peer.rounds[r].kept, send.band) << from << " -> " << send.to;
            }
            EXPECT_EQ(p.rounds[r].sends.size(), p.rounds[r].receives.size());
        }
    }
}

TEST_P(EverySchedule, FinishedTilesTileTheViewportTopToBottom) {
    std::vector<Band> tiles;
    for (const Participant& p : schedule().participants) {
        if (p.tile) tiles.push_back(*p.tile);
    }
    std::sort(tiles.begin(), tiles.end(),
              [](const Band& a, const Band& b) { return a.top > b.top; });
    ASSERT_FALSE(tiles.empty());
    EXPECT_EQ(tiles.front().top, 1);
    EXPECT_EQ(tiles.back().bottom, 0);
    for (std::size_t i = 0; i + 1 < tiles.size(); ++i) {
        EXPECT_EQ(tiles[i].bottom, tiles[i + 1].top);
        EXPECT_LT(tiles[i].bottom, tiles[i].top);
    }
}

// Alpha composites in data order only when what a round brings together is
// a run of consecutive children: follow which children each one holds.
TEST_P(EverySchedule, EveryRoundMergesRunsOfConsecutiveChildren) {
    const SortLastSchedule s = schedule();
    const std::size_t n = s.participants.size();
    std::vector<std::vector<bool>> held(n, std::vector<bool>(n));
    std::size_t rounds = 0;
    for (std::size_t c = 0; c < n; ++c) {
        held[c][c] = true;
        if (s.participants[c].fold_from) held[c][*s.participants[c].fold_from] = true;
        rounds = std::max(rounds, s.participants[c].rounds.size());
    }
    auto consecutive = [](const std::vector<bool>& set) {
        const auto first = std::find(set.begin(), set.end(), true);
        const auto end = std::find(first, set.end(), false);
        return std::find(end, set.end(), true) == set.end();
    };
    for (std::size_t r = 0; r < rounds; ++r) {
        auto next = held;
        for (std::size_t c = 0; c < n; ++c) {
            const auto& rounds_of = s.participants[c].rounds;
            if (r >= rounds_of.size()) continue;
            for (const std::size_t from : rounds_of[r].receives) {
                for (std::size_t d = 0; d < n; ++d) {
                    EXPECT_FALSE(held[c][d] && held[from][d]) << "child " << d << " twice";
                    next[c][d] = next[c][d] || held[from][d];
                }
            }
            EXPECT_TRUE(consecutive(next[c])) << "participant " << c << " round " << r;
            // ...and the run the round says it holds.
            for (std::size_t d = 0; d < n; ++d) {
                const bool said = d >= rounds_of[r].first_held && d <= rounds_of[r].last_held;
                EXPECT_EQ(next[c][d], said)
                    << "participant " << c << " round " << r << " child " << d;
            }
        }
        held = std::move(next);
    }
    for (std::size_t c = 0; c < n; ++c) {
        if (!s.participants[c].tile) continue;
        EXPECT_EQ(std::count(held[c].begin(), held[c].end(), true), std::ptrdiff_t(n)) << c;
    }
}

std::vector<std::tuple<Compositing, std::size_t, std::size_t>> cases() {
    std::vector<std::tuple<Compositing, std::size_t, std::size_t>> out;
    for (std::size_t n = 1; n <= 17; ++n) {
        out.emplace_back(Compositing::direct_send, n, default_radix_k);
        out.emplace_back(Compositing::binary_swap, n, default_radix_k);
        for (const std::size_t k : {2, 3, 4, 8}) out.emplace_back(Compositing::radix_k, n, k);
    }
    return out;
}

INSTANTIATE_TEST_SUITE_P(
    Counts, EverySchedule, ::testing::ValuesIn(cases()),
    [](const ::testing::TestParamInfo<std::tuple<Compositing, std::size_t, std::size_t>>& tested) {
        std::string name = compositing_name(std::get<0>(tested.param));
        name.erase(std::remove(name.begin(), name.end(), '_'), name.end());
        return name + std::to_string(std::get<1>(tested.param)) + "k" +
               std::to_string(std::get<2>(tested.param));
    });

TEST(SortLastSchedule, RefusesNoParticipants) {
    EXPECT_THROW(sort_last_schedule(Compositing::direct_send, 0), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::core
