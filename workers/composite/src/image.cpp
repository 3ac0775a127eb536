#include "tessera/composite/image.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "pixel_rows.hpp"
#include "tessera/composite/half.hpp"

namespace tessera::composite {

namespace {

std::string describe(const PixelViewport& v) {
    return "[" + std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.w) + " " +
           std::to_string(v.h) + "]";
}

std::uint8_t to_unorm8(float v) {
    // NaN clamps to 0: std::clamp keeps NaN, so compare explicitly.
    const float c = v > 0.f ? (v < 1.f ? v : 1.f) : 0.f;
    return static_cast<std::uint8_t>(c * 255.f + 0.5f);
}

float load_channel(ColorFormat format, const std::uint8_t* pixel, int channel) {
    switch (format) {
        case ColorFormat::rgba8:
            return static_cast<float>(pixel[channel]) / 255.f;
        case ColorFormat::rgba16f: {
            std::uint16_t h;
            std::memcpy(&h, pixel + 2 * channel, 2);
            return half_to_float(h);
        }
        case ColorFormat::rgba32f: {
            float f;
            std::memcpy(&f, pixel + 4 * channel, 4);
            return f;
        }
        case ColorFormat::none:
            break;
    }
    return 0.f;
}

void store_channel(ColorFormat format, std::uint8_t* pixel, int channel, float v) {
    switch (format) {
        case ColorFormat::rgba8:
            pixel[channel] = to_unorm8(v);
            return;
        case ColorFormat::rgba16f: {
            const std::uint16_t h = float_to_half(v);
            std::memcpy(pixel + 2 * channel, &h, 2);
            return;
        }
        case ColorFormat::rgba32f:
            std::memcpy(pixel + 4 * channel, &v, 4);
            return;
        case ColorFormat::none:
            return;
    }
}

}  // namespace

const char* to_string(ColorFormat f) {
    switch (f) {
        case ColorFormat::none:
            return "none";
        case ColorFormat::rgba8:
            return "rgba8";
        case ColorFormat::rgba16f:
            return "rgba16f";
        case ColorFormat::rgba32f:
            return "rgba32f";
    }
    return "unknown";
}

std::array<std::uint8_t, 16> clear_color_bytes(ColorFormat format, const ClearValue& clear) {
    std::array<std::uint8_t, 16> bytes{};
    for (int c = 0; c < 4; ++c) store_channel(format, bytes.data(), c, clear.color[c]);
    return bytes;
}

void drop_borrowed(Image& image) {
    if (image.color.borrowed()) image.color.clear();
    if (image.depth.borrowed()) image.depth.clear();
}

Image make_image(PixelViewport viewport, ColorFormat color_format, bool depth,
                 const ClearValue& clear) {
    if (viewport.w < 0 || viewport.h < 0) {
        throw std::invalid_argument("make_image: negative size in viewport " + describe(viewport));
    }
    Image image;
    image.viewport = viewport;
    image.color_format = color_format;
    image.clear = clear;
    image.roi = {0, 0, 0, 0};
    const auto pixels = static_cast<std::size_t>(viewport.area());
    const std::size_t bpp = bytes_per_pixel(color_format);
    image.color.resize(pixels * bpp);
    const auto pattern = clear_color_bytes(color_format, clear);
    // The vector starts zeroed, which is the usual transparent black.
    if (std::any_of(pattern.begin(), pattern.end(), [](std::uint8_t b) { return b != 0; })) {
        detail::fill_pattern(image.color.data(), pixels, pattern.data(), bpp);
    }
    if (depth) image.depth.assign(pixels, clear.depth);
    return image;
}

void validate(const Image& image, const char* where) {
    const PixelViewport& v = image.viewport;
    if (v.w < 0 || v.h < 0) {
        throw std::invalid_argument(std::string(where) + ": negative size in viewport " +
                                    describe(v));
    }
    const auto pixels = static_cast<std::size_t>(v.area());
    const std::size_t expected_color = pixels * bytes_per_pixel(image.color_format);
    if (image.color.size() != expected_color) {
        throw std::invalid_argument(std::string(where) + ": color buffer of " +
                                    std::to_string(image.color.size()) + " bytes, expected " +
                                    std::to_string(expected_color) + " for " +
                                    to_string(image.color_format) + " " + describe(v));
    }
    if (image.has_depth() && image.depth.size() != pixels) {
        throw std::invalid_argument(std::string(where) + ": depth buffer of " +
                                    std::to_string(image.depth.size()) + " values, expected " +
                                    std::to_string(pixels) + " for " + describe(v));
    }
    const PixelViewport& r = image.roi;
    if (!r.empty() && (r.x < 0 || r.y < 0 || r.x + r.w > v.w || r.y + r.h > v.h)) {
        throw std::invalid_argument(std::string(where) + ": region of interest " + describe(r) +
                                    " leaves the image of size " + std::to_string(v.w) + "x" +
                                    std::to_string(v.h));
    }
}

Image convert_color(const Image& image, ColorFormat format) {
    validate(image, "convert_color");
    if (!image.has_color() || format == ColorFormat::none) {
        throw std::invalid_argument(std::string("convert_color: cannot convert ") +
                                    to_string(image.color_format) + " to " + to_string(format));
    }
    Image out;
    out.viewport = image.viewport;
    out.color_format = format;
    out.premultiplied = image.premultiplied;
    out.depth = image.depth;
    out.roi = image.roi;
    out.clear = image.clear;
    const auto pixels = static_cast<std::size_t>(image.viewport.area());
    const std::size_t in_bpp = bytes_per_pixel(image.color_format);
    const std::size_t out_bpp = bytes_per_pixel(format);
    out.color.resize(pixels * out_bpp);
    for (std::size_t i = 0; i < pixels; ++i) {
        for (int c = 0; c < 4; ++c) {
            store_channel(format, out.color.data() + i * out_bpp, c,
                          load_channel(image.color_format, image.color.data() + i * in_bpp, c));
        }
    }
    return out;
}

}  // namespace tessera::composite
