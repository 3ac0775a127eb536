#include "tessera/composite/sparse_image.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tessera/composite/depth_composite.hpp"
#include "tessera/composite/roi.hpp"
#include "test_images.hpp"

namespace tessera::composite {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

void expect_same(const Image& a, const Image& b) {
    EXPECT_EQ(a.viewport, b.viewport);
    EXPECT_EQ(a.color_format, b.color_format);
    EXPECT_EQ(a.roi, b.roi);
    EXPECT_TRUE(a.color == b.color);
    EXPECT_TRUE(testing::same_depth_bits(a, b));
}

// A row of pixels: clear (0) or drawn with red = tag and depth 0.5.
Image marked_row(const std::vector<int>& tags) {
    Image image = make_image({0, 0, static_cast<int>(tags.size()), 1}, ColorFormat::rgba8, true);
    for (std::size_t i = 0; i < tags.size(); ++i) {
        if (tags[i] == 0) continue;
        image.color[4 * i] = static_cast<std::uint8_t>(tags[i]);
        image.color[4 * i + 3] = 255;
        image.depth[i] = .5f;
    }
    update_roi(image);
    return image;
}

TEST(SparseImage, KeepsRunsOfInactiveAndActivePixelsInsideTheRegionOfInterest) {
    const SparseImage sparse = to_sparse(marked_row({0, 7, 8, 0, 0, 9, 0}));
    // The region of interest is columns 1..5; the runs cover it alone.
    EXPECT_EQ(sparse.roi, (PixelViewport{1, 0, 5, 1}));
    EXPECT_THAT(sparse.runs, ElementsAre(0u, 2u, 2u, 1u));
    EXPECT_EQ(sparse.active_pixels(), 3u);
    ASSERT_EQ(sparse.color.size(), 12u);
    EXPECT_EQ(sparse.color[0], 7);
    EXPECT_EQ(sparse.color[4], 8);
    EXPECT_EQ(sparse.color[8], 9);
    EXPECT_THAT(std::vector<float>(sparse.depth_values.begin(), sparse.depth_values.end()),
                ElementsAre(.5f, .5f, .5f));
}

TEST(SparseImage, RunsCrossRows) {
    // 3x2: row 0 ends active, row 1 starts active: one active run of two.
    Image image = make_image({0, 0, 3, 2}, ColorFormat::rgba8, true);
    for (const std::size_t p : {2u, 3u}) image.depth[p] = .25f;
    update_roi(image);
    const SparseImage sparse = to_sparse(image);
    EXPECT_EQ(sparse.roi, (PixelViewport{0, 0, 3, 2}));
    EXPECT_THAT(sparse.runs, ElementsAre(2u, 2u, 2u, 0u));
}

TEST(SparseImage, NanAndNegativeZeroDepthAreActiveAsForTheRegionOfInterest) {
    Image image = make_image({0, 0, 4, 1}, ColorFormat::none, true, {{}, 0.f});
    image.depth[1] = -0.f;
    image.depth[2] = std::numeric_limits<float>::quiet_NaN();
    update_roi(image);
    const SparseImage sparse = to_sparse(image);
    EXPECT_THAT(sparse.runs, ElementsAre(0u, 2u));
    expect_same(to_dense(sparse), image);
}

TEST(SparseImage, AnImageOfOnlyClearPixelsHasNoRuns) {
    const SparseImage sparse = to_sparse(make_image({3, 4, 16, 8}, ColorFormat::rgba8, true));
    EXPECT_TRUE(sparse.roi.empty());
    EXPECT_TRUE(sparse.runs.empty());
    EXPECT_TRUE(sparse.color.empty());
    const Image dense = to_dense(sparse);
    expect_same(dense, make_image({3, 4, 16, 8}, ColorFormat::rgba8, true));
}

TEST(SparseImage, ExpandsToTheImageItCameFromInEveryFormat) {
    const PixelViewport viewport{5, 9, 61, 47};
    for (const ColorFormat format : {ColorFormat::rgba8, ColorFormat::rgba32f}) {
        for (const bool depth : {true, false}) {
            SCOPED_TRACE(std::string(to_string(format)) + (depth ? " with depth" : ""));
            const Image image = testing::blob_image(viewport, format, depth, 11);
            const SparseImage sparse = to_sparse(image);
            EXPECT_LT(sparse.active_pixels(), static_cast<std::size_t>(image.roi.area()));
            expect_same(to_dense(sparse), image);
        }
    }
    const Image depth_only = testing::blob_image(viewport, ColorFormat::none, true, 12);
    expect_same(to_dense(to_sparse(depth_only)), depth_only);
}

TEST(SparseImage, ExpandsIntoAReusedImageOverWhatItHeld) {
    const PixelViewport viewport{0, 0, 40, 30};
    Image reused = testing::blob_image(viewport, ColorFormat::rgba8, true, 3);
    const Image image = testing::blob_image(viewport, ColorFormat::rgba8, true, 4);
    to_dense(to_sparse(image), reused);
    expect_same(reused, image);
}

TEST(SparseImage, ExpandsIntoAnImageOfAnyPastShapeAsIntoNewBuffers) {
    // One image takes frame after frame, whose regions of interest move,
    // grow and shrink; between them it holds images of another clear value
    // and another format. Each comes out as it would into new buffers:
    // where the image held pixels outside the new region of interest (its
    // old region, or all of it for another clear value), they are cleared.
    const PixelViewport viewport{8, 4, 48, 36};
    Image reused;
    auto expect_expands = [&](const Image& image) {
        to_dense(to_sparse(image), reused);
        expect_same(reused, image);
        EXPECT_TRUE(reused.color == to_dense(to_sparse(image)).color);
    };
    for (std::uint32_t seed = 20; seed < 26; ++seed) {
        SCOPED_TRACE("seed " + std::to_string(seed));
        expect_expands(testing::blob_image(viewport, ColorFormat::rgba8, true, seed));
    }
    Image white = make_image(viewport, ColorFormat::rgba8, true, {{1.f, 1.f, 1.f, 1.f}, .3f});
    update_roi(white);
    expect_expands(white);
    expect_expands(testing::blob_image(viewport, ColorFormat::rgba8, true, 30));
    expect_expands(testing::blob_image(viewport, ColorFormat::rgba32f, true, 31));
    expect_expands(testing::blob_image(viewport, ColorFormat::rgba8, false, 32));
    expect_expands(testing::blob_image(viewport, ColorFormat::rgba8, true, 33));
}

TEST(SparseImage, IsRefusedWhereMostOfTheRegionIsActive) {
    const PixelViewport viewport{0, 0, 64, 64};
    Image full = make_image(viewport, ColorFormat::rgba8, true);
    std::fill(full.depth.begin(), full.depth.end(), .5f);
    update_roi(full);
    EXPECT_FALSE(to_sparse(full, {.max_share = .9}).has_value());
    // Every pixel and one run.
    EXPECT_FALSE(to_sparse(full, {.max_share = 1.}).has_value());
    EXPECT_TRUE(to_sparse(full, {.max_share = 1.1}).has_value());
    // A disc fills about pi/4 of its bounding box, and adds a run a row.
    Image disc = make_image(viewport, ColorFormat::rgba8, true);
    for (int y = 0; y < 64; ++y) {
        for (int x = 0; x < 64; ++x) {
            if ((x - 31.5) * (x - 31.5) + (y - 31.5) * (y - 31.5) < 32 * 32)
                disc.depth[std::size_t(y * 64 + x)] = .5f;
        }
    }
    update_roi(disc);
    EXPECT_TRUE(to_sparse(disc, {.max_share = .9}).has_value());
    EXPECT_FALSE(to_sparse(disc, {.max_share = .7}).has_value());
    EXPECT_THROW(to_sparse(disc, {.max_share = -.5}), std::invalid_argument);
    EXPECT_THROW(to_sparse(disc, {.max_share = std::numeric_limits<double>::infinity()}),
                 std::invalid_argument);
    EXPECT_THROW(to_sparse(disc, {.max_share = .9, .min_run = -1}), std::invalid_argument);
}

TEST(SparseImage, IsRefusedWhereActivePixelsAreScatteredInShortRuns) {
    // Every other 4-pixel run of every row: a quarter of the bytes, runs of 4.
    Image stripes = make_image({0, 0, 64, 64}, ColorFormat::rgba8, true);
    for (std::size_t p = 0; p < stripes.depth.size(); ++p) {
        if (p % 16 < 4) stripes.depth[p] = .5f;
    }
    update_roi(stripes);
    EXPECT_TRUE(to_sparse(stripes, {.max_share = .9, .min_run = 4}).has_value());
    EXPECT_FALSE(to_sparse(stripes, {.max_share = .9, .min_run = 5}).has_value());
}

TEST(SparseImage, ValidateNamesWhatDoesNotAddUp) {
    const SparseImage good = to_sparse(marked_row({0, 7, 8, 0, 0, 9, 0}));
    validate(good, "test");
    auto refused = [](SparseImage image, const char* what) {
        try {
            validate(image, "test");
            ADD_FAILURE() << "accepted, expected " << what;
        } catch (const std::invalid_argument& e) {
            EXPECT_THAT(e.what(), HasSubstr(what));
        }
    };
    SparseImage odd = good;
    odd.runs.push_back(1);
    refused(odd, "pairs");
    SparseImage short_runs = good;
    short_runs.runs[2] = 1;
    refused(short_runs, "runs cover 4 pixels, expected the 5");
    SparseImage long_runs = good;
    long_runs.runs = {0, 5, 0xffffffffu, 0};
    refused(long_runs, "runs cover");
    SparseImage missing = good;
    missing.color.resize(8);
    refused(missing, "color of 8 bytes, expected 12");
    SparseImage depthless = good;
    depthless.depth_values.clear();
    refused(depthless, "0 depth values, expected 3");
    SparseImage outside = good;
    outside.roi = {4, 0, 5, 1};
    refused(outside, "leaves the image");
}

// --- composite_depth over sparse inputs ------------------------------------

// The dense composite the sparse one must equal: the destination's own
// pixels as the input of lowest order, then the expanded inputs.
Image dense_reference(const Image& destination, const std::vector<Image>& inputs,
                      const PixelViewport& region) {
    std::vector<CompositeInput> all{{&destination, -1}};
    for (std::size_t i = 0; i < inputs.size(); ++i) all.push_back({&inputs[i], int(i)});
    Image out = destination;
    composite_depth(all, out, region);
    return out;
}

Image sparse_composite(const Image& destination, const std::vector<Image>& inputs,
                       const PixelViewport& region) {
    std::vector<SparseImage> sparse;
    for (const Image& input : inputs) sparse.push_back(to_sparse(input));
    std::vector<SparseInput> in;
    // Given in reverse: the order, not the sequence, decides.
    for (std::size_t i = sparse.size(); i-- > 0;) in.push_back({&sparse[i], int(i)});
    Image out = destination;
    composite_depth(in, out, region);
    return out;
}

TEST(SparseDepthComposite, EqualsTheDenseCompositeBitForBit) {
    const PixelViewport viewport{16, 8, 97, 61};
    for (const ColorFormat format : {ColorFormat::rgba8, ColorFormat::rgba32f, ColorFormat::none}) {
        for (int count = 1; count <= 8; ++count) {
            SCOPED_TRACE(std::string(to_string(format)) + ", " + std::to_string(count) + " inputs");
            // Depth quantized to 8 levels: inputs tie often, and ties go to
            // the lower order.
            const Image destination = testing::blob_image(viewport, format, true, 100, 8);
            std::vector<Image> inputs;
            for (int i = 0; i < count; ++i) {
                inputs.push_back(testing::blob_image(viewport, format, true, 200 + i, 8));
            }
            for (const PixelViewport region : {viewport, PixelViewport{40, 20, 33, 17}}) {
                const Image expected = dense_reference(destination, inputs, region);
                const Image got = sparse_composite(destination, inputs, region);
                EXPECT_TRUE(got.color == expected.color);
                EXPECT_TRUE(testing::same_depth_bits(got, expected));
                // The region of interest still holds every pixel that is
                // not clear.
                EXPECT_EQ(composite::intersect(detect_roi(got), got.roi), detect_roi(got));
            }
        }
    }
}

TEST(SparseDepthComposite, InputsLargerThanTheDestinationAddOnlyTheirPixelsInside) {
    const PixelViewport tile{20, 10, 30, 20};
    const Image destination = testing::blob_image(tile, ColorFormat::rgba8, true, 5);
    const std::vector<Image> inputs{
        testing::blob_image({0, 0, 80, 60}, ColorFormat::rgba8, true, 6),
        testing::blob_image({10, 5, 50, 40}, ColorFormat::rgba8, true, 7)};
    const Image expected = dense_reference(destination, inputs, tile);
    const Image got = sparse_composite(destination, inputs, tile);
    EXPECT_TRUE(got.color == expected.color);
    EXPECT_TRUE(testing::same_depth_bits(got, expected));
}

TEST(SparseDepthComposite, ClearPixelsStillWinOverPixelsBehindTheClearDepth) {
    // Depth 0.9 clears; the destination holds NaN, 0.95 (behind) and 0.5.
    const ClearValue clear{{0.f, 0.f, 0.f, 0.f}, .9f};
    Image destination = make_image({0, 0, 4, 1}, ColorFormat::rgba8, true, clear);
    destination.depth[0] = std::numeric_limits<float>::quiet_NaN();
    destination.depth[1] = .95f;
    destination.depth[2] = .5f;
    for (int p = 0; p < 3; ++p) destination.color[4 * p] = 9;
    update_roi(destination);
    Image input = make_image({0, 0, 4, 1}, ColorFormat::rgba8, true, clear);
    input.depth[3] = .2f;
    input.color[12] = 4;
    update_roi(input);
    const Image expected = dense_reference(destination, {input}, destination.viewport);
    const Image got = sparse_composite(destination, {input}, destination.viewport);
    EXPECT_TRUE(got.color == expected.color);
    EXPECT_TRUE(testing::same_depth_bits(got, expected));
    // The clear pixels of the input took the first two.
    EXPECT_EQ(got.depth[0], .9f);
    EXPECT_EQ(got.depth[1], .9f);
    EXPECT_EQ(got.color[8], 9);
    EXPECT_EQ(got.color[12], 4);
}

TEST(SparseDepthComposite, APixelBehindTheClearDepthCountsWhereverItLiesInTheRegionOfInterest) {
    // The destination lies off the channel's origin, and its one pixel
    // behind the clear depth at the far corner of its region of interest:
    // a scan that misplaces the region, or stops short of its last row or
    // column, would let the clear pixels of the input lose to it.
    const ClearValue clear{{0.f, 0.f, 0.f, 0.f}, .9f};
    const PixelViewport viewport{16, 8, 40, 30};
    Image destination = make_image(viewport, ColorFormat::rgba8, true, clear);
    auto set = [&](int x, int y, float depth) {
        const std::size_t at = std::size_t(y) * std::size_t(viewport.w) + std::size_t(x);
        destination.depth[at] = depth;
        destination.color[4 * at] = 9;
    };
    set(5, 4, .5f);
    set(37, 25, .95f);
    update_roi(destination);
    ASSERT_EQ(destination.roi, (PixelViewport{5, 4, 33, 22}));
    Image input = make_image(viewport, ColorFormat::rgba8, true, clear);
    input.depth[0] = .2f;
    input.color[0] = 4;
    update_roi(input);
    for (const PixelViewport region : {viewport, PixelViewport{40, 20, 16, 18}}) {
        const Image expected = dense_reference(destination, {input}, region);
        const Image got = sparse_composite(destination, {input}, region);
        EXPECT_TRUE(got.color == expected.color);
        EXPECT_TRUE(testing::same_depth_bits(got, expected));
        EXPECT_EQ(got.depth[25 * 40 + 37], .9f);
    }
}

TEST(SparseDepthComposite, RefusesInputsThatDoNotFit) {
    const PixelViewport viewport{0, 0, 8, 8};
    Image destination = make_image(viewport, ColorFormat::rgba8, true);
    auto refused = [&](const SparseImage& a, int order_b, const SparseImage& b,
                       const PixelViewport& region, const char* what) {
        const std::vector<SparseInput> inputs{{&a, 0}, {&b, order_b}};
        try {
            composite_depth(inputs, destination, region);
            ADD_FAILURE() << "accepted, expected " << what;
        } catch (const std::invalid_argument& e) {
            EXPECT_THAT(e.what(), HasSubstr(what));
        }
    };
    const SparseImage good = to_sparse(testing::blob_image(viewport, ColorFormat::rgba8, true, 1));
    refused(good, 0, good, viewport, "orders must be distinct");
    const SparseImage other_format =
        to_sparse(testing::blob_image(viewport, ColorFormat::rgba32f, true, 1));
    refused(good, 1, other_format, viewport, "rgba32f color");
    SparseImage other_clear = good;
    other_clear.clear.depth = .5f;
    refused(good, 1, other_clear, viewport, "clear value differs");
    const SparseImage small =
        to_sparse(testing::blob_image({0, 0, 4, 4}, ColorFormat::rgba8, true, 1));
    refused(good, 1, small, viewport, "does not cover the region");
    const SparseImage depthless =
        to_sparse(testing::blob_image(viewport, ColorFormat::rgba8, false, 1));
    refused(good, 1, depthless, viewport, "has no depth buffer");
    refused(good, 1, good, {4, 4, 8, 8}, "is not inside the destination");
}

}  // namespace
}  // namespace tessera::composite
