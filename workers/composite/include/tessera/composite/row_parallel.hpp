// Splitting work by rows: the integer split rule the planner uses for
// sort-first and sort-last regions, and a fork-join over row bands.
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace tessera::composite {

// Edge i of `parts` bands over `total` rows: round(i * total / parts),
// halves rounding up. Bands tile [0, total) exactly and differ in height
// by at most one row.
constexpr int split_edge(int i, int parts, int total) {
    const long long numerator = 2LL * i * total + parts;
    return static_cast<int>(numerator / (2LL * parts));
}

// Calls band(first_row, end_row) for `threads` bands of [0, rows); one
// band runs on the calling thread, so threads = 1 starts no thread. The
// bands are disjoint, so kernels that write only their band's rows need
// no synchronization.
template <typename Band>
void for_row_bands(int rows, int threads, Band&& band) {
    const int parts = std::clamp(threads, 1, std::max(rows, 1));
    if (parts == 1) {
        band(0, rows);
        return;
    }
    std::vector<std::jthread> workers;
    workers.reserve(static_cast<std::size_t>(parts - 1));
    for (int i = 1; i < parts; ++i) {
        workers.emplace_back([&band, i, parts, rows] {
            band(split_edge(i, parts, rows), split_edge(i + 1, parts, rows));
        });
    }
    band(0, split_edge(1, parts, rows));
}

}  // namespace tessera::composite
