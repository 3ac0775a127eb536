// Frames' image files decoded to RGBA rows top first: PNG exactly (RGBA as
// the server writes it, RGB with an opaque alpha), JPEG within its loss;
// bytes that are no such file refused naming the format.
#include "view_image.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <cstdlib>
#include <stdexcept>

namespace tessera::cli {
namespace {

using ::testing::HasSubstr;

// A smooth opaque gradient, different in every channel and row, so that a
// flip or a channel swap shows and JPEG keeps it nearly intact.
std::vector<std::uint8_t> gradient(int width, int height, int channels) {
    std::vector<std::uint8_t> out(std::size_t(width) * std::size_t(height) * std::size_t(channels));
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            auto* p = out.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) *
                                       std::size_t(channels);
            p[0] = static_cast<std::uint8_t>(x * 255 / (width - 1));
            p[1] = static_cast<std::uint8_t>(y * 255 / (height - 1));
            p[2] = static_cast<std::uint8_t>(128 + (x - y) / 4);
            if (channels == 4) p[3] = 255;
        }
    }
    return out;
}

std::string png(int width, int height, int channels, const std::vector<std::uint8_t>& pixels) {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    auto out = OIIO::ImageOutput::create("png");
    out->set_ioproxy(&proxy);
    EXPECT_TRUE(
        out->open("frame.png", OIIO::ImageSpec(width, height, channels, OIIO::TypeDesc::UINT8)));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    EXPECT_TRUE(out->close());
    return {bytes.begin(), bytes.end()};
}

std::string jpeg(int width, int height, const std::vector<std::uint8_t>& rgba) {
    tjhandle handle = tjInitCompress();
    unsigned char* bytes = nullptr;
    unsigned long size = 0;
    EXPECT_EQ(tjCompress2(handle, rgba.data(), width, 0, height, TJPF_RGBA, &bytes, &size,
                          TJSAMP_444, 100, 0),
              0);
    std::string out(reinterpret_cast<const char*>(bytes), size);
    tjFree(bytes);
    tjDestroy(handle);
    return out;
}

TEST(DecodeImage, PngComesBackExactlyTopRowFirst) {
    const auto pixels = gradient(37, 21, 4);
    const RgbaImage image = decode_image(ImageFormat::png, png(37, 21, 4, pixels));
    EXPECT_EQ(image.width, 37);
    EXPECT_EQ(image.height, 21);
    EXPECT_EQ(image.rgba, pixels);
}

TEST(DecodeImage, ATranslucentPngComesBackPremultipliedAsFramesAre) {
    // The server's frames are premultiplied; OpenImageIO writes PNG's
    // straight colors (200 at alpha 128 for 100) and reads them back
    // premultiplied. Dividing and multiplying again rounds by at most one.
    const std::vector<std::uint8_t> premultiplied{100, 50, 0, 128, 255, 255, 255, 255};
    const RgbaImage image = decode_image(ImageFormat::png, png(2, 1, 4, premultiplied));
    ASSERT_EQ(image.rgba.size(), premultiplied.size());
    for (std::size_t i = 0; i < premultiplied.size(); ++i) {
        EXPECT_NEAR(image.rgba[i], premultiplied[i], 1) << i;
    }
}

TEST(DecodeImage, AnRgbPngGetsAnOpaqueAlpha) {
    const auto pixels = gradient(8, 4, 3);
    const RgbaImage image = decode_image(ImageFormat::png, png(8, 4, 3, pixels));
    ASSERT_EQ(image.rgba.size(), 8u * 4u * 4u);
    for (std::size_t i = 0; i < 32; ++i) {
        EXPECT_EQ(image.rgba[4 * i], pixels[3 * i]);
        EXPECT_EQ(image.rgba[4 * i + 2], pixels[3 * i + 2]);
        EXPECT_EQ(image.rgba[4 * i + 3], 255);
    }
}

TEST(DecodeImage, JpegComesBackWithinItsLoss) {
    const int width = 64, height = 48;
    const auto pixels = gradient(width, height, 4);
    const RgbaImage image = decode_image(ImageFormat::jpeg, jpeg(width, height, pixels));
    ASSERT_EQ(image.width, width);
    ASSERT_EQ(image.height, height);
    // Quality 100 without chroma subsampling quantizes a smooth gradient by
    // at most a step or two, plus the YCbCr round trip's rounding: 4 levels
    // bounds both. JPEG has no alpha: it comes back opaque.
    int worst = 0;
    for (std::size_t i = 0; i < pixels.size(); i += 4) {
        for (std::size_t c = 0; c < 3; ++c) {
            worst = std::max(worst, std::abs(int(image.rgba[i + c]) - int(pixels[i + c])));
        }
        EXPECT_EQ(image.rgba[i + 3], 255);
    }
    EXPECT_LE(worst, 4);
}

TEST(DecodeImage, RefusesBytesThatAreNoSuchFileNamingTheFormat) {
    try {
        decode_image(ImageFormat::jpeg, "not a jpeg");
        ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("jpeg: "));
    }
    try {
        decode_image(ImageFormat::png, "not a png file at all");
        ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("png: "));
    }
}

TEST(DecodeImage, RefusesATruncatedPng) {
    const auto pixels = gradient(16, 16, 4);
    const std::string whole = png(16, 16, 4, pixels);
    EXPECT_THROW(decode_image(ImageFormat::png, whole.substr(0, whole.size() / 2)),
                 std::runtime_error);
}

}  // namespace
}  // namespace tessera::cli
