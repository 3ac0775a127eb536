// Seeded property tests over random recursive viewport splits: the pixel
// viewports of a split tile their parent exactly, and so do the frusta.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include "tessera/core/frustum.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {
namespace {

struct Split {
    bool along_x = true;
    std::vector<Viewport> children;
};

// Children written as a config writes them: each with its own x and w (or
// y and h), so x + w of one need not equal the next one's x bit for bit.
// Three kinds of cut: decimals of 2..5 digits, equal parts i/n, random reals.
Split random_split(std::mt19937_64& rng, int parts) {
    Split split;
    split.along_x = std::bernoulli_distribution(0.5)(rng);
    std::vector<double> starts;
    std::vector<double> sizes;
    switch (std::uniform_int_distribution<int>(0, 2)(rng)) {
        case 0: {
            const int digits = std::uniform_int_distribution<int>(2, 5)(rng);
            const std::int64_t scale = static_cast<std::int64_t>(std::pow(10, digits));
            std::set<std::int64_t> cuts{0, scale};
            std::uniform_int_distribution<std::int64_t> cut(1, scale - 1);
            while (static_cast<int>(cuts.size()) < parts + 1) cuts.insert(cut(rng));
            const std::vector<std::int64_t> edges(cuts.begin(), cuts.end());
            for (int i = 0; i < parts; ++i) {
                // A correctly rounded division is what strtod gives for ".33".
                starts.push_back(static_cast<double>(edges[i]) / static_cast<double>(scale));
                sizes.push_back(static_cast<double>(edges[i + 1] - edges[i]) /
                                static_cast<double>(scale));
            }
            break;
        }
        case 1:
            for (int i = 0; i < parts; ++i) {
                starts.push_back(static_cast<double>(i) / parts);
                sizes.push_back(1.0 / parts);
            }
            break;
        default: {
            std::vector<double> edges{0, 1};
            std::uniform_real_distribution<double> unit(0, 1);
            while (static_cast<int>(edges.size()) < parts + 1) edges.push_back(unit(rng));
            std::sort(edges.begin(), edges.end());
            for (int i = 0; i < parts; ++i) {
                starts.push_back(edges[i]);
                sizes.push_back(edges[i + 1] - edges[i]);
            }
        }
    }
    for (int i = 0; i < parts; ++i) {
        split.children.push_back(split.along_x ? Viewport{starts[i], 0, sizes[i], 1}
                                               : Viewport{0, starts[i], 1, sizes[i]});
    }
    return split;
}

int random_parts(std::mt19937_64& rng) {
    // 7 is drawn as often as all of 1..6 and 8 together, for the 7-way case.
    if (std::bernoulli_distribution(0.5)(rng)) return 7;
    return std::uniform_int_distribution<int>(1, 8)(rng);
}

// Checks that `tiles` tile `parent` along the split's axis: each starts where
// the previous one ends, the first at the parent's start, the last at its end,
// and each spans the parent across the axis.
::testing::AssertionResult tiles_exactly(const PixelViewport& parent, bool along_x,
                                         const std::vector<PixelViewport>& tiles) {
    int position = along_x ? parent.x : parent.y;
    long long area = 0;
    for (const PixelViewport& tile : tiles) {
        const int start = along_x ? tile.x : tile.y;
        const int size = along_x ? tile.w : tile.h;
        const bool spans = along_x ? (tile.y == parent.y && tile.h == parent.h)
                                   : (tile.x == parent.x && tile.w == parent.w);
        if (start != position || size < 0 || !spans) {
            return ::testing::AssertionFailure()
                   << "tile [" << tile.x << " " << tile.y << " " << tile.w << " " << tile.h
                   << "] of [" << parent.x << " " << parent.y << " " << parent.w << " "
                   << parent.h << "] expected to start at " << position;
        }
        position += size;
        area += tile.area();
    }
    const int end = along_x ? parent.x + parent.w : parent.y + parent.h;
    if (position != end || area != parent.area()) {
        return ::testing::AssertionFailure() << "tiles end at " << position << " with area "
                                             << area << ", parent ends at " << end
                                             << " with area " << parent.area();
    }
    return ::testing::AssertionSuccess();
}

// Splits `pixels` recursively (depth levels at most), checking every split,
// and collects the leaves.
void split_and_check(std::mt19937_64& rng, const PixelViewport& pixels, int depth,
                     std::vector<PixelViewport>& leaves, int& splits) {
    if (depth == 0 || pixels.empty()) {
        leaves.push_back(pixels);
        return;
    }
    const Split split = random_split(rng, random_parts(rng));
    std::vector<PixelViewport> tiles;
    for (const Viewport& child : split.children) tiles.push_back(apply_viewport(pixels, child));
    ++splits;
    ASSERT_TRUE(tiles_exactly(pixels, split.along_x, tiles));
    for (const PixelViewport& tile : tiles) {
        const bool deeper = std::bernoulli_distribution(0.4)(rng);
        split_and_check(rng, tile, deeper ? depth - 1 : 0, leaves, splits);
    }
}

TEST(TilingProperty, RandomRecursiveSplitsTileTheParentExactly) {
    std::mt19937_64 rng(1277);
    std::uniform_int_distribution<int> size(1, 8192);
    int splits = 0;
    for (int i = 0; i < 3000; ++i) {
        const PixelViewport root{0, 0, size(rng), size(rng)};
        std::vector<PixelViewport> leaves;
        split_and_check(rng, root, 3, leaves, splits);
        if (HasFatalFailure()) return;
        long long area = 0;
        for (const PixelViewport& leaf : leaves) area += leaf.area();
        ASSERT_EQ(area, root.area()) << "case " << i;
    }
    // Thousands of splits, not a handful that happened to be easy.
    EXPECT_GT(splits, 5000);
}

// The same splits, with each compound's fraction composed down from the root
// and applied to the root's pixels, as a planner that keeps fractions does.
void split_composed_and_check(std::mt19937_64& rng, const PixelViewport& root,
                              const Viewport& fraction, int depth, int& splits) {
    const PixelViewport pixels = apply_viewport(root, fraction);
    if (depth == 0 || pixels.empty()) return;
    const Split split = random_split(rng, random_parts(rng));
    std::vector<Viewport> fractions;
    std::vector<PixelViewport> tiles;
    for (const Viewport& child : split.children) {
        fractions.push_back(compose(fraction, child));
        tiles.push_back(apply_viewport(root, fractions.back()));
    }
    ++splits;
    ASSERT_TRUE(tiles_exactly(pixels, split.along_x, tiles));
    for (const Viewport& child : fractions) {
        const bool deeper = std::bernoulli_distribution(0.4)(rng);
        split_composed_and_check(rng, root, child, deeper ? depth - 1 : 0, splits);
    }
}

TEST(TilingProperty, ComposedFractionsOfRandomSplitsTileTheParentExactly) {
    std::mt19937_64 rng(719);
    std::uniform_int_distribution<int> size(1, 8192);
    int splits = 0;
    for (int i = 0; i < 3000; ++i) {
        const PixelViewport root{0, 0, size(rng), size(rng)};
        split_composed_and_check(rng, root, Viewport{}, 3, splits);
        if (HasFatalFailure()) return;
    }
    EXPECT_GT(splits, 5000);
}

TEST(TilingProperty, LeavesCoverEveryPixelExactlyOnce) {
    std::mt19937_64 rng(4096);
    std::uniform_int_distribution<int> size(1, 97);
    for (int i = 0; i < 1000; ++i) {
        const PixelViewport root{0, 0, size(rng), size(rng)};
        std::vector<PixelViewport> leaves;
        int splits = 0;
        split_and_check(rng, root, 3, leaves, splits);
        if (HasFatalFailure()) return;
        std::vector<int> cover(static_cast<std::size_t>(root.area()), 0);
        for (const PixelViewport& leaf : leaves) {
            for (int y = leaf.y; y < leaf.y + leaf.h; ++y) {
                for (int x = leaf.x; x < leaf.x + leaf.w; ++x) ++cover[y * root.w + x];
            }
        }
        ASSERT_TRUE(std::all_of(cover.begin(), cover.end(), [](int n) { return n == 1; }))
            << "case " << i << ": a pixel of " << root.w << "x" << root.h
            << " is covered twice or never";
    }
}

TEST(TilingProperty, SevenWaySplitsTileEverySizeUpTo8K) {
    for (int size = 1; size <= 8192; ++size) {
        const PixelViewport parent{0, 0, size, 1};
        std::vector<PixelViewport> equal;
        std::vector<PixelViewport> decimal;
        for (int i = 0; i < 7; ++i) {
            equal.push_back(apply_viewport(parent, {i / 7.0, 0, 1 / 7.0, 1}));
            // As a config writes a 7-way split: .142857 each, the rest last.
            decimal.push_back(
                apply_viewport(parent, {i * 0.142857, 0, i == 6 ? 0.142858 : 0.142857, 1}));
        }
        ASSERT_TRUE(tiles_exactly(parent, true, equal)) << "size " << size;
        ASSERT_TRUE(tiles_exactly(parent, true, decimal)) << "size " << size;
        // Equal parts differ by at most one pixel.
        const auto [narrowest, widest] = std::minmax_element(
            equal.begin(), equal.end(),
            [](const PixelViewport& a, const PixelViewport& b) { return a.w < b.w; });
        ASSERT_LE(widest->w - narrowest->w, 1) << "size " << size;
    }
    const PixelViewport window{0, 0, 1277, 720};
    EXPECT_EQ(apply_viewport(window, {3 / 7.0, 0, 1 / 7.0, 1}), (PixelViewport{547, 0, 183, 720}));
}

TEST(TilingProperty, EdgesWithinOneBillionthOfADecimalRoundTogether) {
    std::mt19937_64 rng(8);
    std::uniform_int_distribution<int> size(1, 8192);
    std::uniform_int_distribution<int> digits(1, 8);
    std::uniform_real_distribution<double> noise(-1e-9, 1e-9);
    for (int i = 0; i < 200000; ++i) {
        const std::int64_t scale = static_cast<std::int64_t>(std::pow(10, digits(rng)));
        const std::int64_t n = std::uniform_int_distribution<std::int64_t>(1, scale - 1)(rng);
        const double edge = static_cast<double>(n) / static_cast<double>(scale);
        const PixelViewport parent{0, 0, size(rng), 1};
        const double nearby = edge + noise(rng);
        ASSERT_EQ(apply_viewport(parent, {nearby, 0, 0, 1}).x,
                  apply_viewport(parent, {edge, 0, 0, 1}).x)
            << "edge " << edge << " and " << nearby << " of " << parent.w << " pixels";
    }
}

TEST(TilingProperty, RelativeViewportInvertsApplyForRandomTiles) {
    std::mt19937_64 rng(99);
    std::uniform_int_distribution<int> size(1, 8192);
    for (int i = 0; i < 20000; ++i) {
        const PixelViewport outer{size(rng) - 4096, size(rng) - 4096, size(rng), size(rng)};
        const int x0 = std::uniform_int_distribution<int>(0, outer.w)(rng);
        const int x1 = std::uniform_int_distribution<int>(x0, outer.w)(rng);
        const int y0 = std::uniform_int_distribution<int>(0, outer.h)(rng);
        const int y1 = std::uniform_int_distribution<int>(y0, outer.h)(rng);
        const PixelViewport inner{outer.x + x0, outer.y + y0, x1 - x0, y1 - y0};
        ASSERT_EQ(apply_viewport(outer, relative_viewport(outer, inner)), inner) << "case " << i;
    }
}

// ---- frusta of the same splits ------------------------------------------

// The largest edge difference relative to the root frustum's extent.
double relative_error(const PlanFrustum& a, const PlanFrustum& b, const PlanFrustum& root) {
    const double scale = std::max({std::abs(root.left), std::abs(root.right),
                                   std::abs(root.bottom), std::abs(root.top)});
    return std::max({std::abs(a.left - b.left), std::abs(a.right - b.right),
                     std::abs(a.bottom - b.bottom), std::abs(a.top - b.top)}) /
           scale;
}

struct Tile {
    PixelViewport pixels;
    PlanFrustum frustum;
};

void split_frusta(std::mt19937_64& rng, const Tile& tile, int depth, std::vector<Tile>& leaves) {
    if (depth == 0 || tile.pixels.empty()) {
        leaves.push_back(tile);
        return;
    }
    const Split split = random_split(rng, random_parts(rng));
    std::vector<Tile> children;
    for (const Viewport& child : split.children) {
        const PixelViewport pixels = apply_viewport(tile.pixels, child);
        children.push_back({pixels, sub_frustum(tile.frustum, tile.pixels, pixels)});
    }
    // Neighbours share their edge bit for bit, the outer ones end on the
    // parent's edges, and across the split nothing changes.
    const PlanFrustum& f = tile.frustum;
    for (std::size_t i = 0; i < children.size(); ++i) {
        const PlanFrustum& c = children[i].frustum;
        const double start = split.along_x ? c.left : c.bottom;
        const double previous_end = i == 0 ? (split.along_x ? f.left : f.bottom)
                                           : (split.along_x ? children[i - 1].frustum.right
                                                            : children[i - 1].frustum.top);
        ASSERT_EQ(start, previous_end) << "child " << i;
        if (split.along_x) {
            ASSERT_EQ(c.bottom, f.bottom);
            ASSERT_EQ(c.top, f.top);
        } else {
            ASSERT_EQ(c.left, f.left);
            ASSERT_EQ(c.right, f.right);
        }
        ASSERT_EQ(c.near, f.near);
        ASSERT_EQ(c.far, f.far);
    }
    const PlanFrustum& last = children.back().frustum;
    ASSERT_EQ(split.along_x ? last.right : last.top, split.along_x ? f.right : f.top);
    for (const Tile& child : children) {
        split_frusta(rng, child, std::bernoulli_distribution(0.4)(rng) ? depth - 1 : 0, leaves);
    }
}

TEST(TilingProperty, FrustaOfRandomRecursiveSplitsReassembleTheParent) {
    std::mt19937_64 rng(2026);
    std::uniform_int_distribution<int> size(1, 8192);
    std::uniform_real_distribution<double> offset(-50, 50);
    std::uniform_real_distribution<double> extent(1e-3, 10);
    for (int i = 0; i < 2000; ++i) {
        // Off-axis parents too: a frustum 50 units to the side of its axis.
        const double left = offset(rng);
        const double bottom = offset(rng);
        const Tile root{{0, 0, size(rng), size(rng)},
                        {left, left + extent(rng), bottom, bottom + extent(rng), 0.1, 1000}};
        std::vector<Tile> leaves;
        split_frusta(rng, root, 3, leaves);
        if (HasFatalFailure()) return;
        for (const Tile& leaf : leaves) {
            // Nested lerps agree with one lerp from the root to a few ulps of
            // the root's extent; 1e-12 is the planner's contract.
            ASSERT_LE(relative_error(leaf.frustum,
                                     sub_frustum(root.frustum, root.pixels, leaf.pixels),
                                     root.frustum),
                      1e-12)
                << "case " << i;
        }
    }
}

}  // namespace
}  // namespace tessera::core
