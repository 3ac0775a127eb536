// The spatial partition of a mesh for sort-last data ranges. Triangles are
// sorted once along a Morton (Z-order) curve of their centroids, so every
// contiguous run of them is spatially compact, as eqPly's octree makes its
// ranges: a range [a b) of the data is the run of triangles [a·n, b·n), and
// its bounds are small enough for 2D tiles to cull what lies outside them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/config.hpp"

namespace tessera::render {

// The permutation that sorts `centroids` by their 3×21-bit Morton code
// within their bounding box; ties keep their input order.
std::vector<std::uint32_t> morton_order(std::span<const std::array<float, 3>> centroids);

// A run [begin, end) of sorted triangles.
struct TriangleRun {
    std::size_t begin = 0, end = 0;
    std::size_t size() const { return end - begin; }
    friend bool operator==(const TriangleRun&, const TriangleRun&) = default;
};

// The triangles of `range` out of `triangles`; neighbouring ranges share no
// triangle and together cover all. Throws std::invalid_argument unless
// 0 <= start <= end <= 1.
TriangleRun range_run(core::Range range, std::size_t triangles);

// range_run cut at multiples of `chunk`: the pieces are drawn as separate
// props so that the renderer culls each against a tile's frustum, and the
// pieces wholly inside a range are the same for every range around them.
std::vector<TriangleRun> range_pieces(core::Range range, std::size_t triangles, std::size_t chunk);

}  // namespace tessera::render
