#include "tessera/render/mesh_partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace tessera::render {
namespace {

// Spreads the low 21 bits of v so that two zero bits follow each.
std::uint64_t spread_bits(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}

}  // namespace

std::vector<std::uint32_t> morton_order(std::span<const std::array<float, 3>> centroids) {
    if (centroids.size() > std::numeric_limits<std::uint32_t>::max()) {
        throw std::invalid_argument("morton_order: " + std::to_string(centroids.size()) +
                                    " triangles, expected at most 2^32 - 1");
    }
    std::array<float, 3> lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::max()};
    std::array<float, 3> hi{-lo[0], -lo[1], -lo[2]};
    for (const auto& c : centroids) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], c[a]);
            hi[a] = std::max(hi[a], c[a]);
        }
    }
    constexpr double cells = (1 << 21) - 1;
    std::vector<std::uint64_t> codes(centroids.size());
    for (std::size_t i = 0; i < centroids.size(); ++i) {
        std::uint64_t code = 0;
        for (int a = 0; a < 3; ++a) {
            const double extent = double(hi[a]) - lo[a];
            const double t = extent > 0 ? (double(centroids[i][a]) - lo[a]) / extent : 0;
            code |= spread_bits(static_cast<std::uint64_t>(std::lround(t * cells))) << a;
        }
        codes[i] = code;
    }
    std::vector<std::uint32_t> order(centroids.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return codes[a] < codes[b]; });
    return order;
}

TriangleRun range_run(core::Range range, std::size_t triangles) {
    if (!(range.start >= 0 && range.start <= range.end && range.end <= 1)) {
        throw std::invalid_argument("range [" + std::to_string(range.start) + " " +
                                    std::to_string(range.end) +
                                    "]: expected 0 <= start <= end <= 1");
    }
    // Rounding both ends the same way makes neighbours meet exactly.
    auto at = [&](double t) {
        return static_cast<std::size_t>(std::llround(t * static_cast<double>(triangles)));
    };
    return {at(range.start), at(range.end)};
}

std::vector<TriangleRun> range_pieces(core::Range range, std::size_t triangles, std::size_t chunk) {
    if (chunk == 0) throw std::invalid_argument("range_pieces: chunk must be positive");
    const TriangleRun run = range_run(range, triangles);
    std::vector<TriangleRun> pieces;
    for (std::size_t begin = run.begin; begin < run.end;) {
        const std::size_t end = std::min(run.end, (begin / chunk + 1) * chunk);
        pieces.push_back({begin, end});
        begin = end;
    }
    return pieces;
}

}  // namespace tessera::render
