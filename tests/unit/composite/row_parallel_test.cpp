#include "tessera/composite/row_parallel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <utility>
#include <vector>

namespace tessera::composite {
namespace {

TEST(SplitEdge, EdgesAreRoundedFractionsOfTheTotal) {
    // round(i * 1024 / 3): 341.33, 682.67
    EXPECT_EQ(split_edge(0, 3, 1024), 0);
    EXPECT_EQ(split_edge(1, 3, 1024), 341);
    EXPECT_EQ(split_edge(2, 3, 1024), 683);
    EXPECT_EQ(split_edge(3, 3, 1024), 1024);
    // Halves round up: 5 / 2 = 2.5.
    EXPECT_EQ(split_edge(1, 2, 5), 3);
}

TEST(SplitEdge, BandsTileTheRowsAndDifferByAtMostOne) {
    for (int total : {0, 1, 7, 1024, 1080}) {
        for (int parts = 1; parts <= 9; ++parts) {
            int smallest = total, largest = 0;
            for (int i = 0; i < parts; ++i) {
                const int height = split_edge(i + 1, parts, total) - split_edge(i, parts, total);
                smallest = std::min(smallest, height);
                largest = std::max(largest, height);
            }
            EXPECT_EQ(split_edge(parts, parts, total), total);
            EXPECT_LE(largest - smallest, 1) << total << " rows in " << parts;
        }
    }
}

TEST(ForRowBands, OneThreadRunsInlineOverAllRows) {
    std::vector<std::pair<int, int>> bands;
    std::thread::id where;
    for_row_bands(10, 1, [&](int a, int b) {
        bands.emplace_back(a, b);
        where = std::this_thread::get_id();
    });
    ASSERT_EQ(bands.size(), 1u);
    EXPECT_EQ(bands[0], std::make_pair(0, 10));
    EXPECT_EQ(where, std::this_thread::get_id());
}

TEST(ForRowBands, BandsCoverEveryRowOnce) {
    std::mutex mutex;
    std::vector<int> hits(37, 0);
    for_row_bands(37, 4, [&](int a, int b) {
        const std::scoped_lock lock(mutex);
        for (int y = a; y < b; ++y) ++hits[static_cast<std::size_t>(y)];
    });
    for (int h : hits) EXPECT_EQ(h, 1);
}

TEST(ForRowBands, MoreThreadsThanRowsGiveOneRowEach) {
    std::atomic<int> calls = 0;
    for_row_bands(3, 16, [&](int a, int b) {
        EXPECT_EQ(b - a, 1);
        ++calls;
    });
    EXPECT_EQ(calls.load(), 3);
}

}  // namespace
}  // namespace tessera::composite
