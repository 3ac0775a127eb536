#include "tessera/composite/depth_composite.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "tessera/composite/roi.hpp"
#include "test_images.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

constexpr float inf = std::numeric_limits<float>::infinity();

// A depth-only row of pixels and a color whose red channel names the input.
Image row_image(const std::vector<float>& depths, std::uint8_t tag) {
    Image image = make_image({0, 0, static_cast<int>(depths.size()), 1}, ColorFormat::rgba8, true);
    for (std::size_t i = 0; i < depths.size(); ++i) {
        image.depth[i] = depths[i];
        image.color[4 * i] = tag;
        image.color[4 * i + 3] = 255;
    }
    update_roi(image);
    return image;
}

std::vector<std::uint8_t> winners(const Image& image) {
    std::vector<std::uint8_t> tags;
    for (std::size_t i = 0; i < image.depth.size(); ++i) tags.push_back(image.color[4 * i]);
    return tags;
}

Image composite(const std::vector<CompositeInput>& inputs, int threads = 1) {
    const Image& first = *inputs[0].image;
    Image out = make_image(first.viewport, first.color_format, true, first.clear);
    composite_depth(inputs, out, threads);
    return out;
}

// The specification written out per pixel: the least (NaN?, depth, order).
Image reference(const std::vector<CompositeInput>& inputs) {
    const Image& first = *inputs[0].image;
    Image out = make_image(first.viewport, first.color_format, true, first.clear);
    const std::size_t bpp = bytes_per_pixel(first.color_format);
    for (std::size_t p = 0; p < out.depth.size(); ++p) {
        std::tuple<bool, float, int> best{true, 0.f, std::numeric_limits<int>::max()};
        const Image* winner = nullptr;
        for (const CompositeInput& input : inputs) {
            const float d = input.image->depth[p];
            const std::tuple<bool, float, int> key{std::isnan(d), std::isnan(d) ? 0.f : d,
                                                   input.order};
            if (key < best) {
                best = key;
                winner = input.image;
            }
        }
        out.depth[p] = winner->depth[p];
        std::copy_n(winner->color.begin() + static_cast<long>(p * bpp), bpp,
                    out.color.begin() + static_cast<long>(p * bpp));
    }
    return out;
}

TEST(DepthComposite, NearerDepthWins) {
    const Image a = row_image({0.2f, 0.7f, 1.f, 0.5f}, 1);
    const Image b = row_image({0.4f, 0.3f, 0.9f, 1.f}, 2);
    const Image out = composite({{&a, 0}, {&b, 1}});
    EXPECT_EQ(winners(out), (std::vector<std::uint8_t>{1, 2, 2, 1}));
    EXPECT_EQ(out.depth, (std::vector<float>{0.2f, 0.3f, 0.9f, 0.5f}));
}

TEST(DepthComposite, DepthTiesGoToTheLowerOrder) {
    const Image a = row_image({0.5f, 0.f, -0.f, 1.f}, 1);
    const Image b = row_image({0.5f, -0.f, 0.f, 1.f}, 2);
    EXPECT_EQ(winners(composite({{&a, 0}, {&b, 1}})), (std::vector<std::uint8_t>{1, 1, 1, 1}));
    EXPECT_EQ(winners(composite({{&a, 1}, {&b, 0}})), (std::vector<std::uint8_t>{2, 2, 2, 2}));
    // The winner's bits travel: -0 stays -0.
    EXPECT_TRUE(std::signbit(composite({{&a, 1}, {&b, 0}}).depth[1]));
}

TEST(DepthComposite, NaNDepthLosesToAnyNumber) {
    const float nan = std::nanf("");
    const Image a = row_image({nan, nan, nan, 0.5f, nan, -inf}, 1);
    const Image b = row_image({0.9f, inf, nan, nan, -inf, nan}, 2);
    // Either order of the two inputs: NaN loses, +inf included; NaN
    // against NaN is a tie.
    EXPECT_EQ(winners(composite({{&a, 0}, {&b, 1}})),
              (std::vector<std::uint8_t>{2, 2, 1, 1, 2, 1}));
    EXPECT_EQ(winners(composite({{&b, 0}, {&a, 1}})),
              (std::vector<std::uint8_t>{2, 2, 2, 1, 2, 1}));
}

TEST(DepthComposite, InfinitiesOrderLikeNumbers) {
    const Image a = row_image({inf, -inf, inf}, 1);
    const Image b = row_image({1.f, -1.f, inf}, 2);
    EXPECT_EQ(winners(composite({{&a, 0}, {&b, 1}})), (std::vector<std::uint8_t>{2, 1, 1}));
}

TEST(DepthComposite, ArrivalOrderDoesNotMatter) {
    // Five inputs with depth on 8 levels tie at many pixels.
    std::vector<Image> images;
    for (std::uint32_t i = 0; i < 5; ++i) {
        images.push_back(testing::blob_image({0, 0, 41, 23}, ColorFormat::rgba8, true, 100 + i, 8));
    }
    images[2].depth[17] = std::nanf("");
    images[3].depth[17] = std::nanf("");
    std::vector<int> arrival(images.size());
    std::iota(arrival.begin(), arrival.end(), 0);
    std::vector<CompositeInput> in_order;
    for (int i : arrival) in_order.push_back({&images[static_cast<std::size_t>(i)], i});
    const Image expected = reference(in_order);
    int permutations = 0;
    do {
        std::vector<CompositeInput> inputs;
        for (int i : arrival) inputs.push_back({&images[static_cast<std::size_t>(i)], i});
        const Image out = composite(inputs, 1 + permutations % 3);
        ASSERT_EQ(out.color, expected.color) << "permutation " << permutations;
        ASSERT_EQ(out.depth, expected.depth) << "permutation " << permutations;
        ++permutations;
    } while (std::next_permutation(arrival.begin(), arrival.end()));
    EXPECT_EQ(permutations, 120);
}

TEST(DepthComposite, OneByOneImages) {
    const Image a = row_image({0.5f}, 1);
    const Image b = row_image({0.25f}, 2);
    const Image c = row_image({0.75f}, 3);
    const Image out = composite({{&c, 2}, {&a, 0}, {&b, 1}}, 4);
    EXPECT_EQ(winners(out), (std::vector<std::uint8_t>{2}));
    EXPECT_EQ(out.roi, (PixelViewport{0, 0, 1, 1}));
}

TEST(DepthComposite, OddImageSizesMatchTheReferenceForEveryFormat) {
    for (ColorFormat format : {ColorFormat::none, ColorFormat::rgba8, ColorFormat::rgba32f}) {
        for (auto [w, h] : {std::pair{1, 31}, std::pair{31, 1}, std::pair{67, 45}}) {
            const Image a = testing::blob_image({0, 0, w, h}, format, true, 1, 16);
            const Image b = testing::blob_image({0, 0, w, h}, format, true, 2, 16);
            const Image c = testing::blob_image({0, 0, w, h}, format, true, 3, 16);
            const std::vector<CompositeInput> inputs{{&a, 0}, {&b, 1}, {&c, 2}};
            const Image expected = reference(inputs);
            for (int threads : {1, 2, 5}) {
                const Image out = composite(inputs, threads);
                EXPECT_EQ(out.color, expected.color) << to_string(format) << " " << w << "x" << h;
                EXPECT_EQ(out.depth, expected.depth) << to_string(format) << " " << w << "x" << h;
                EXPECT_EQ(out.roi, detect_roi(out));
            }
        }
    }
}

TEST(DepthComposite, Rgba16fColorTravelsWithItsDepth) {
    Image a = make_image({0, 0, 2, 1}, ColorFormat::rgba16f, true);
    Image b = a;
    a.color[0] = 0x11;
    a.depth = {0.1f, 0.9f};
    b.color[8] = 0x22;
    b.depth = {0.5f, 0.5f};
    update_roi(a);
    update_roi(b);
    const Image out = composite({{&a, 0}, {&b, 1}});
    EXPECT_EQ(out.color[0], 0x11);
    EXPECT_EQ(out.color[8], 0x22);
}

TEST(DepthComposite, BlankTilesGiveAClearImageWithAnEmptyRoi) {
    const Image a = make_image({0, 0, 33, 17}, ColorFormat::rgba8, true);
    const Image b = make_image({0, 0, 33, 17}, ColorFormat::rgba8, true);
    Image out = testing::blob_image({0, 0, 33, 17}, ColorFormat::rgba8, true, 4);
    composite_depth(std::vector<CompositeInput>{{&a, 0}, {&b, 1}}, out);
    EXPECT_TRUE(out.roi.empty());
    EXPECT_EQ(out.color, a.color);
    EXPECT_EQ(out.depth, a.depth);
}

TEST(DepthComposite, BlankTileAmongOthersChangesNothing) {
    const Image blank = make_image({0, 0, 50, 40}, ColorFormat::rgba8, true);
    const Image a = testing::blob_image({0, 0, 50, 40}, ColorFormat::rgba8, true, 5);
    const Image b = testing::blob_image({0, 0, 50, 40}, ColorFormat::rgba8, true, 6);
    const Image with = composite({{&a, 0}, {&blank, 1}, {&b, 2}});
    const Image without = composite({{&a, 0}, {&b, 2}});
    EXPECT_EQ(with.color, without.color);
    EXPECT_EQ(with.depth, without.depth);
}

TEST(DepthComposite, SkipsNothingThatDiffersOutsideOneInputsRoi) {
    // Each input's non-clear pixels sit in a different corner.
    Image a = make_image({0, 0, 64, 64}, ColorFormat::rgba8, true);
    Image b = a;
    a.depth[0] = 0.3f;
    a.color[0] = 1;
    b.depth[64 * 64 - 1] = 0.6f;
    b.color[4 * (64 * 64 - 1)] = 2;
    update_roi(a);
    update_roi(b);
    const std::vector<CompositeInput> inputs{{&a, 0}, {&b, 1}};
    const Image out = composite(inputs);
    const Image expected = reference(inputs);
    EXPECT_EQ(out.color, expected.color);
    EXPECT_EQ(out.depth, expected.depth);
    EXPECT_EQ(out.roi, (PixelViewport{0, 0, 64, 64}));
}

TEST(DepthComposite, RegionLeavesTheRestOfTheDestination) {
    const Image a = testing::blob_image({0, 0, 30, 30}, ColorFormat::rgba8, true, 7);
    const Image b = testing::blob_image({0, 10, 30, 10}, ColorFormat::rgba8, true, 8);
    Image out = testing::blob_image({0, 0, 30, 30}, ColorFormat::rgba8, true, 9);
    const Image before = out;
    composite_depth(std::vector<CompositeInput>{{&a, 0}, {&b, 1}}, out, {0, 10, 30, 10});
    EXPECT_TRUE(std::equal(out.depth.begin(), out.depth.begin() + 300, before.depth.begin()));
    EXPECT_TRUE(std::equal(out.depth.begin() + 600, out.depth.end(), before.depth.begin() + 600));
    for (std::size_t p = 300; p < 600; ++p) {
        const float da = a.depth[p];
        const float db = b.depth[p - 300];
        EXPECT_EQ(out.depth[p], std::min(da, db));
    }
}

TEST(DepthComposite, BorrowedInputsAreReadWhereTheyLie) {
    std::vector<Image> own;
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
        own.push_back(testing::blob_image({0, 0, 37, 23}, ColorFormat::rgba8, true, seed, 4));
    }
    std::vector<Image> borrowed;
    for (const Image& image : own) borrowed.push_back(testing::lent(image));
    std::vector<CompositeInput> own_inputs, borrowed_inputs;
    for (int i = 0; i < 3; ++i) {
        own_inputs.push_back({&own[std::size_t(i)], i});
        borrowed_inputs.push_back({&borrowed[std::size_t(i)], i});
    }
    const Image out = composite(borrowed_inputs, 2);
    const Image expected = composite(own_inputs, 2);
    EXPECT_EQ(out.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(out, expected));
    for (const Image& image : borrowed) EXPECT_TRUE(testing::still_lent(image));
}

TEST(DepthComposite, RefusesDuplicateOrders) {
    const Image a = row_image({0.5f}, 1);
    try {
        composite({{&a, 3}, {&a, 3}});
        FAIL() << "accepted two inputs of order 3";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("two inputs have order 3"));
    }
}

TEST(DepthComposite, RefusesInputsThatDoNotFit) {
    const Image a = row_image({0.5f, 0.5f}, 1);
    const Image narrow = row_image({0.5f}, 2);
    const Image no_depth = make_image({0, 0, 2, 1}, ColorFormat::rgba8, false);
    const Image other_format = make_image({0, 0, 2, 1}, ColorFormat::rgba32f, true);
    Image out = make_image({0, 0, 2, 1}, ColorFormat::rgba8, true);
    const auto run = [&](const Image& second) {
        composite_depth(std::vector<CompositeInput>{{&a, 0}, {&second, 1}}, out);
    };
    try {
        run(narrow);
        FAIL() << "accepted an input smaller than the region";
    } catch (const std::invalid_argument& e) {
        EXPECT_THAT(e.what(), HasSubstr("input of order 1: viewport [0 0 1 1] does not cover"));
    }
    EXPECT_THROW(run(no_depth), std::invalid_argument);
    EXPECT_THROW(run(other_format), std::invalid_argument);
    EXPECT_THROW(composite_depth(std::vector<CompositeInput>{{&out, 0}}, out),
                 std::invalid_argument);
    EXPECT_THROW(composite_depth(std::vector<CompositeInput>{}, out), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::composite
