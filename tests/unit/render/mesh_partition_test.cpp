#include "tessera/render/mesh_partition.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace tessera::render {
namespace {

TEST(MeshPartitionTest, MortonOrderIsAPermutation) {
    std::mt19937 random(7);
    std::uniform_real_distribution<float> unit(-1, 1);
    std::vector<std::array<float, 3>> centroids(1000);
    for (auto& c : centroids) c = {unit(random), unit(random), unit(random)};
    auto order = morton_order(centroids);
    std::sort(order.begin(), order.end());
    for (std::uint32_t i = 0; i < order.size(); ++i) ASSERT_EQ(order[i], i);
}

// A run of the sorted triangles must be spatially compact: the first half
// of a grid's cells in Morton order is one half of the grid's box.
TEST(MeshPartitionTest, HalfTheRangeIsHalfTheSpace) {
    std::vector<std::array<float, 3>> centroids;
    for (int z = 0; z < 8; ++z) {
        for (int y = 0; y < 8; ++y) {
            for (int x = 0; x < 8; ++x) centroids.push_back({float(x), float(y), float(z)});
        }
    }
    std::shuffle(centroids.begin(), centroids.end(), std::mt19937(3));
    const auto order = morton_order(centroids);
    const TriangleRun half = range_run({0, .5}, centroids.size());
    float lo[3] = {99, 99, 99}, hi[3] = {-1, -1, -1};
    for (std::size_t i = half.begin; i < half.end; ++i) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], centroids[order[i]][a]);
            hi[a] = std::max(hi[a], centroids[order[i]][a]);
        }
    }
    // Half of an 8^3 grid by the top Morton bit: 4 cells thick along one
    // axis, the whole grid along the other two.
    const float volume = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
    EXPECT_EQ(volume, 256.f);
}

TEST(MeshPartitionTest, NeighbouringRangesMeetExactly) {
    const std::size_t n = 871414;
    const double splits[] = {0, 0.1, 1.0 / 3, 0.5, 2.0 / 3, 0.999, 1};
    std::size_t covered = 0;
    for (std::size_t i = 0; i + 1 < std::size(splits); ++i) {
        const auto a = range_run({splits[i], splits[i + 1]}, n);
        if (i > 0) {
            EXPECT_EQ(a.begin, range_run({splits[i - 1], splits[i]}, n).end);
        }
        covered += a.size();
    }
    EXPECT_EQ(covered, n);
}

TEST(MeshPartitionTest, PiecesCutAtChunkBoundaries) {
    const auto pieces = range_pieces({0.25, 0.75}, 100, 16);
    ASSERT_FALSE(pieces.empty());
    EXPECT_EQ(pieces.front(), (TriangleRun{25, 32}));
    EXPECT_EQ(pieces[1], (TriangleRun{32, 48}));
    EXPECT_EQ(pieces.back(), (TriangleRun{64, 75}));
    EXPECT_TRUE(range_pieces({0.5, 0.5}, 100, 16).empty());
}

TEST(MeshPartitionTest, RefusesARangeOutsideTheUnitInterval) {
    try {
        range_run({0.5, 1.5}, 10);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("expected 0 <= start <= end <= 1"), std::string::npos);
    }
    EXPECT_THROW(range_pieces({0, 1}, 10, 0), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::render
