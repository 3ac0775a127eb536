// Single-thread CPU time, best of a number of runs: the figure a quiet core
// would give, and stable on a loaded machine where wall time is not.
#pragma once

#include <time.h>

#include <algorithm>
#include <functional>
#include <limits>

namespace tessera::bench {

inline double thread_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

inline double best_ms(int repeats, const std::function<void()>& run) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < repeats; ++i) {
        const double start = thread_cpu_ms();
        run();
        best = std::min(best, thread_cpu_ms() - start);
    }
    return best;
}

}  // namespace tessera::bench
