// The mouse as SetCamera deltas: a drag across the image turns 200
// degrees whatever its size, the wheel zooms by 10 % a notch, deltas
// gathered between messages add up, and a message carries only what moves.
#include "view_camera.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tessera::cli {
namespace {

using json = nlohmann::json;

TEST(DragDelta, ADragAcrossTheImageTurnsTwoHundredDegrees) {
    const CameraDelta right = drag_delta(320, 0, 320, 240);
    EXPECT_DOUBLE_EQ(right.azimuth, -200);
    EXPECT_DOUBLE_EQ(right.elevation, 0);
    EXPECT_DOUBLE_EQ(right.zoom, 1);
    const CameraDelta down = drag_delta(0, 120, 320, 240);
    EXPECT_DOUBLE_EQ(down.elevation, 100);
}

TEST(DragDelta, ScalesWithTheImagesSizeOnScreen) {
    EXPECT_DOUBLE_EQ(drag_delta(10, 0, 320, 240).azimuth, drag_delta(20, 0, 640, 480).azimuth);
}

TEST(DragDelta, AnImageWithNoSizeOnScreenMovesNothing) {
    EXPECT_TRUE(drag_delta(10, 10, 0, 0).empty());
}

TEST(WheelDelta, EachNotchMovesTenPercentCloser) {
    EXPECT_DOUBLE_EQ(wheel_delta(1).zoom, 1.1);
    EXPECT_DOUBLE_EQ(wheel_delta(-2).zoom, 1 / (1.1 * 1.1));
    EXPECT_EQ(wheel_delta(0).zoom, 1);
}

TEST(CameraDelta, GatheredDeltasAddAnglesAndMultiplyZoom) {
    CameraDelta total;
    EXPECT_TRUE(total.empty());
    total += drag_delta(16, 0, 320, 240);
    total += drag_delta(16, 12, 320, 240);
    total += wheel_delta(1);
    total += wheel_delta(1);
    EXPECT_DOUBLE_EQ(total.azimuth, -20);
    EXPECT_DOUBLE_EQ(total.elevation, 10);
    EXPECT_DOUBLE_EQ(total.zoom, 1.21);
    EXPECT_FALSE(total.empty());
}

TEST(CameraMessage, CarriesOnlyTheFieldsThatMove) {
    EXPECT_EQ(json::parse(camera_message({-20, 0, 1})),
              json::parse(R"({"camera":{"azimuth":-20}})"));
    EXPECT_EQ(json::parse(camera_message({0, 5, 2})),
              json::parse(R"({"camera":{"elevation":5,"zoom":2}})"));
}

TEST(CameraMessage, RefusesADeltaThatMovesNothing) {
    EXPECT_THROW(camera_message({}), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::cli
