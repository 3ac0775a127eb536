#include "tessera/render/image_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace tessera::render {
namespace {

namespace fs = std::filesystem;

// Destinations are opaque (translucent scenes are flattened over their
// background), so their PNG holds the pixels exactly; PNG keeps straight
// alpha, which would round premultiplied translucent pixels.
TEST(ImageFileTest, ColorRoundTripsThroughPngWithRowsBottomUp) {
    auto image = composite::make_image({0, 0, 3, 2}, composite::ColorFormat::rgba8, false);
    for (std::size_t i = 0; i < image.color.size(); ++i) {
        image.color[i] = i % 4 == 3 ? 255 : std::uint8_t(i * 10);
    }
    const fs::path file = fs::temp_directory_path() / "tessera_image_file_test.png";
    write_color(image, file);
    const auto back = read_color(file);
    EXPECT_EQ(back.viewport, image.viewport);
    EXPECT_EQ(back.color, image.color);
    fs::remove(file);
}

TEST(ImageFileTest, DepthGoesToAFloatExr) {
    auto image = composite::make_image({0, 0, 2, 2}, composite::ColorFormat::rgba8, true);
    image.depth = {0.f, 0.25f, 0.5f, 1.f};
    const fs::path file = fs::temp_directory_path() / "tessera_image_file_test.exr";
    write_depth(image, file);
    EXPECT_GT(fs::file_size(file), 0u);
    fs::remove(file);
}

TEST(ImageFileTest, RefusesDepthOfAnImageWithout) {
    const auto image = composite::make_image({0, 0, 2, 2}, composite::ColorFormat::rgba8, false);
    EXPECT_THROW(write_depth(image, "never.exr"), std::invalid_argument);
}

TEST(ImageFileTest, NamesAnUnwritableFile) {
    const auto image = composite::make_image({0, 0, 2, 2}, composite::ColorFormat::rgba8, false);
    try {
        write_color(image, "/nonexistent-dir/out.png");
        FAIL();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/out.png: cannot write color"),
                  std::string::npos)
            << e.what();
    }
}

}  // namespace
}  // namespace tessera::render
