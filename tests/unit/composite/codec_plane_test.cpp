#include "tessera/composite/codec_plane.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tessera/composite/codec.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

TEST(CodecPlane, BytesPerPixelOfEveryFormat) {
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::rgba8), 4u);
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::rgba16f), 8u);
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::rgba32f), 16u);
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::depth32f), 4u);
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::depth24), 3u);
    EXPECT_EQ(bytes_per_pixel(PlaneFormat::depth16), 2u);
}

TEST(CodecPlane, NamesOfFormats) {
    EXPECT_EQ(to_string(PlaneFormat::rgba16f), "rgba16f");
    EXPECT_EQ(to_string(PlaneFormat::depth24), "depth24");
}

TEST(CodecPlane, ColorFormatsMapToPlaneFormats) {
    EXPECT_EQ(plane_format(ColorFormat::rgba8), PlaneFormat::rgba8);
    EXPECT_EQ(plane_format(ColorFormat::rgba16f), PlaneFormat::rgba16f);
    EXPECT_EQ(plane_format(ColorFormat::rgba32f), PlaneFormat::rgba32f);
}

TEST(CodecPlane, ColorFormatNoneHasNoPlane) {
    try {
        plane_format(ColorFormat::none);
        FAIL() << "expected CodecError";
    } catch (const CodecError& e) {
        EXPECT_THAT(e.what(), HasSubstr("color format none has no plane"));
    }
}

TEST(CodecPlane, SizeOfTheLargestDeclarableShapeDoesNotOverflow) {
    const PlaneShape shape{PlaneFormat::rgba32f, 0xffffffffu, 0xffffffffu};
    EXPECT_EQ(shape.size_bytes(), std::uint64_t{0xffffffffu} * 0xffffffffu * 16u);
}

}  // namespace
}  // namespace tessera::composite
