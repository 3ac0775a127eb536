#include "tessera/composite/schedule.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "schedule_harness.hpp"
#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/depth_composite.hpp"

namespace tessera::composite {
namespace {

TEST(CompositeImages, DepthIsTheDepthKernelInOrder) {
    const auto images = testing::depth_images(4, {0, 0, 20, 20});
    const Image result = composite_images(images, CompositeOp::depth);
    Image expected = make_image({0, 0, 20, 20}, ColorFormat::rgba8, true);
    composite_depth(
        std::vector<CompositeInput>{
            {&images[3], 3}, {&images[1], 1}, {&images[0], 0}, {&images[2], 2}},
        expected);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(result, expected));
}

TEST(CompositeImages, AlphaAccumulatesInFloat) {
    const auto images = testing::alpha_images(3, {0, 0, 20, 20});
    const Image result = composite_images(images, CompositeOp::alpha);
    Image expected = make_image({0, 0, 20, 20}, ColorFormat::rgba8, false);
    composite_alpha(std::vector<CompositeInput>{{&images[0], 0}, {&images[1], 1}, {&images[2], 2}},
                    expected, Accumulation::float32);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_FALSE(result.has_depth());
}

TEST(CompositeImages, RefusesTileAssemblyAndEmptyInput) {
    const auto images = testing::depth_images(2, {0, 0, 4, 4});
    EXPECT_THROW(composite_images(images, CompositeOp::tile), std::invalid_argument);
    EXPECT_THROW(composite_images(std::span<const Image>{}, CompositeOp::depth),
                 std::invalid_argument);
}

class ScheduleDispatch : public ::testing::TestWithParam<Schedule> {};

TEST_P(ScheduleDispatch, PicksTheNamedScheduleAndMatchesTheSequentialComposite) {
    const auto images = testing::depth_images(6, {0, 0, 50, 41});
    const Schedule schedule = GetParam();
    const Image result = testing::run_schedule(
        [schedule](Communicator& c, const Image& local, CompositeOp op, Image& composite,
                   int threads) {
            composite_sort_last(schedule, c, local, op, composite, threads);
        },
        images, CompositeOp::depth, 2);
    const Image expected = composite_images(images, CompositeOp::depth);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(result, expected));
}

INSTANTIATE_TEST_SUITE_P(Schedules, ScheduleDispatch,
                         ::testing::Values(Schedule::direct_send, Schedule::binary_swap),
                         [](const auto& param_info) {
                             return std::string(to_string(param_info.param));
                         });

}  // namespace
}  // namespace tessera::composite
