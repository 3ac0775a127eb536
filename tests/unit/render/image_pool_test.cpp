#include "tessera/render/image_pool.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace tessera::render {
namespace {

composite::Image image_of(int w, int h) {
    return composite::make_image({0, 0, w, h}, composite::ColorFormat::rgba8, true);
}

TEST(ImagePool, AnEmptyPoolGivesAnEmptyImage) {
    ImagePool pool;
    const composite::Image image = pool.take(64, 16);
    EXPECT_TRUE(image.color.empty());
    EXPECT_TRUE(image.depth.empty());
}

TEST(ImagePool, ASharedImageComesBackWithItsBuffersOnceTheLastReferenceGoes) {
    ImagePool pool;
    auto shared = pool.share(image_of(8, 4));
    const auto* color = shared->color.data();
    const auto* depth = shared->depth.data();
    auto second = shared;
    shared.reset();
    EXPECT_EQ(pool.size(), 0u);
    second.reset();
    ASSERT_EQ(pool.size(), 1u);
    const composite::Image again = pool.take(8 * 4 * 4, 8 * 4);
    EXPECT_EQ(again.color.data(), color);
    EXPECT_EQ(again.depth.data(), depth);
    EXPECT_EQ(pool.size(), 0u);
}

TEST(ImagePool, BorrowedBuffersGoBackToTheirLenderNotIntoThePool) {
    ImagePool pool;
    auto lent = std::make_shared<std::vector<float>>(32, 0.25f);
    const std::weak_ptr<std::vector<float>> watch = lent;
    composite::Image image = image_of(8, 4);
    image.depth = composite::ImageBuffer<float>::borrow(lent->data(), lent->size(), lent);
    lent.reset();
    auto shared = pool.share(std::move(image));
    EXPECT_FALSE(watch.expired());
    shared.reset();
    EXPECT_TRUE(watch.expired());
    ASSERT_EQ(pool.size(), 1u);
    const composite::Image again = pool.take(8 * 4 * 4, 0);
    EXPECT_EQ(again.color.size(), 8u * 4u * 4u);
    EXPECT_TRUE(again.depth.empty());

    // All its buffers borrowed: nothing comes back, and nothing takes the
    // place of an image with buffers of its own.
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(2 * 2 * 4, std::uint8_t{1});
    composite::Image all_borrowed =
        composite::make_image({0, 0, 2, 2}, composite::ColorFormat::rgba8, false);
    all_borrowed.color =
        composite::ImageBuffer<std::uint8_t>::borrow(bytes->data(), bytes->size(), bytes);
    pool.share(std::move(all_borrowed)).reset();
    EXPECT_EQ(pool.size(), 0u);
}

TEST(ImagePool, TakeGivesBuffersOfTheAskedSizeOnly) {
    ImagePool pool;
    pool.give(image_of(8, 4));
    pool.give(image_of(16, 4));
    pool.give(image_of(2, 2));
    const composite::Image image = pool.take(16 * 4 * 4, 16 * 4);
    EXPECT_EQ(image.color.size(), 16u * 4 * 4);
    EXPECT_EQ(image.depth.size(), 16u * 4);
    // None of that size: an empty one, since growing another one's
    // buffers would move their old pixels along.
    const composite::Image other = pool.take(1, 1);
    EXPECT_TRUE(other.color.empty());
    EXPECT_TRUE(other.depth.empty());
    EXPECT_EQ(pool.size(), 2u);
}

TEST(ImagePool, TakeOfAShapeHandsUsedBuffersOutAsTheyWereWithTheShapeSet) {
    ImagePool pool;
    composite::Image used = image_of(8, 4);
    std::fill(used.color.begin(), used.color.end(), std::uint8_t{7});
    used.roi = {1, 1, 2, 2};
    const auto* color = used.color.data();
    pool.give(std::move(used));
    const composite::ClearValue clear{{0, 0, 0.5f, 1}, 0.75f};
    const composite::Image image =
        pool.take(ImageShape{{16, 32, 8, 4}, composite::ColorFormat::rgba8, true, clear});
    EXPECT_EQ(image.color.data(), color) << "buffers of the shape's size are reused";
    EXPECT_EQ(image.color[0], 7) << "and not written: the reader writes every pixel";
    EXPECT_EQ(image.viewport, (composite::PixelViewport{16, 32, 8, 4}));
    EXPECT_EQ(image.color_format, composite::ColorFormat::rgba8);
    EXPECT_EQ(image.clear, clear);
    EXPECT_EQ(image.roi, (composite::PixelViewport{0, 0, 8, 4}))
        << "the last image had another clear value: any pixel may differ from this one";
    EXPECT_NO_THROW(composite::validate(image, "taken"));
    // A color-only shape of another size: new buffers, the pool's stay.
    pool.give(image_of(8, 4));
    const composite::Image fresh =
        pool.take(ImageShape{{0, 0, 3, 2}, composite::ColorFormat::rgba8, false, clear});
    EXPECT_EQ(fresh.color.size(), 3u * 2 * 4);
    EXPECT_FALSE(fresh.has_depth());
    EXPECT_NO_THROW(composite::validate(fresh, "fresh"));
    EXPECT_EQ(pool.size(), 1u);
}

// By Image's contract, buffers hold their last image's clear value
// outside its region of interest: a reader of the same size, format and
// clear value needs to write that value only inside it.
TEST(ImagePool, TakeOfAShapeSaysWhereTheUsedPixelsMayDifferFromTheClearValue) {
    const composite::ClearValue clear{{0, 0, 0.5f, 1}, 0.75f};
    const ImageShape shape{{16, 32, 8, 4}, composite::ColorFormat::rgba8, true, clear};
    ImagePool pool;
    composite::Image used = composite::make_image({0, 0, 8, 4}, shape.color_format, true, clear);
    used.roi = {1, 1, 2, 2};
    pool.give(std::move(used));
    EXPECT_EQ(pool.take(shape).roi, (composite::PixelViewport{1, 1, 2, 2}));
    // Another size of the same bytes, or no depth where the shape has it:
    // not known.
    pool.give(composite::make_image({0, 0, 4, 8}, shape.color_format, true, clear));
    EXPECT_EQ(pool.take(shape).roi, (composite::PixelViewport{0, 0, 8, 4}));
    // New buffers: nothing known either.
    EXPECT_EQ(pool.take(shape).roi, (composite::PixelViewport{0, 0, 8, 4}));
}

// Readbacks of tiles of one size take buffers frame after frame: each
// gets the buffers of its own tile's last frame, whose region of interest
// is much the same, so the reader clears least.
TEST(ImagePool, TakePrefersTheBuffersOfAnImageAtTheSameViewport) {
    const composite::ClearValue clear;
    ImagePool pool;
    for (const int y : {0, 256, 512}) {
        composite::Image used =
            composite::make_image({0, y, 64, 256}, composite::ColorFormat::rgba8, true, clear);
        used.roi = {y / 64, 1, 2, 2};
        pool.give(std::move(used));
    }
    const ImageShape middle{{0, 256, 64, 256}, composite::ColorFormat::rgba8, true, clear};
    EXPECT_EQ(pool.take(middle).roi, (composite::PixelViewport{4, 1, 2, 2}));
    EXPECT_EQ(pool.take(64 * 256 * 4, 64 * 256, {0, 512, 64, 256}).viewport,
              (composite::PixelViewport{0, 512, 64, 256}));
    // None at this viewport: any of the size.
    EXPECT_EQ(pool.take(middle).roi, (composite::PixelViewport{0, 1, 2, 2}));
    EXPECT_EQ(pool.size(), 0u);
}

TEST(ImagePool, KeepsNoMoreThanItsCapacity) {
    ImagePool pool(2);
    for (int i = 0; i < 5; ++i) pool.give(image_of(4, 4));
    EXPECT_EQ(pool.size(), 2u);
}

TEST(ImagePool, AnImageThatOutlivesThePoolIsFreed) {
    std::shared_ptr<const composite::Image> kept;
    {
        ImagePool pool;
        kept = pool.share(image_of(4, 4));
    }
    // Nothing to return to: the deleter frees it (the sanitizer builds
    // check that this neither leaks nor touches the gone pool).
    EXPECT_EQ(kept->color.size(), 4u * 4 * 4);
    EXPECT_EQ(kept.use_count(), 1);
    kept.reset();
}

TEST(ImagePool, ImagesGoBackFromManyThreads) {
    ImagePool pool(64);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([&pool] {
            for (int i = 0; i < 100; ++i) {
                auto shared = pool.share(
                    pool.take(ImageShape{{0, 0, 4, 4}, composite::ColorFormat::rgba8, true, {}}));
                shared.reset();
            }
        });
    }
    for (auto& t : threads) t.join();
    EXPECT_GE(pool.size(), 1u);
    EXPECT_LE(pool.size(), 4u);
}

}  // namespace
}  // namespace tessera::render
