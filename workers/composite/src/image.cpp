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

// Every conversion goes through blocks of floats, each side in a loop that
// vectorizes (half floats by the CPU's own conversions where it has them):
// the frames of blending sessions convert whole (1280x1024: 5 million
// values) on every readback and assemble, and a value at a time that was
// most of their agents' time.
constexpr std::size_t block_values = 1024;

void unorm8_to_floats(const std::uint8_t* from, float* out, std::size_t values) {
    for (std::size_t i = 0; i < values; ++i) out[i] = static_cast<float>(from[i]) / 255.f;
}

void floats_to_unorm8(const float* in, std::uint8_t* to, std::size_t values) {
    for (std::size_t i = 0; i < values; ++i) to[i] = to_unorm8(in[i]);
}

#if defined(__x86_64__)
// The same loops at AVX2's width where the CPU has it: the same operations
// on each value, so the same bits.
__attribute__((target("avx2"))) void unorm8_to_floats_avx2(const std::uint8_t* from, float* out,
                                                           std::size_t values) {
    for (std::size_t i = 0; i < values; ++i) out[i] = static_cast<float>(from[i]) / 255.f;
}

__attribute__((target("avx2"))) void floats_to_unorm8_avx2(const float* in, std::uint8_t* to,
                                                           std::size_t values) {
    for (std::size_t i = 0; i < values; ++i) to[i] = to_unorm8(in[i]);
}

const bool has_avx2 = __builtin_cpu_supports("avx2");
#endif

void to_floats(const std::uint8_t* from, ColorFormat format, float* out, std::size_t values) {
    switch (format) {
        case ColorFormat::rgba8:
#if defined(__x86_64__)
            if (has_avx2) return unorm8_to_floats_avx2(from, out, values);
#endif
            return unorm8_to_floats(from, out, values);
        case ColorFormat::rgba16f:
            half_to_float_row(from, out, values);
            return;
        case ColorFormat::rgba32f:
            std::memcpy(out, from, values * 4);
            return;
        case ColorFormat::none:
            return;
    }
}

void from_floats(const float* in, std::uint8_t* to, ColorFormat format, std::size_t values) {
    switch (format) {
        case ColorFormat::rgba8:
#if defined(__x86_64__)
            if (has_avx2) return floats_to_unorm8_avx2(in, to, values);
#endif
            return floats_to_unorm8(in, to, values);
        case ColorFormat::rgba16f:
            float_to_half_row(in, to, values);
            return;
        case ColorFormat::rgba32f:
            std::memcpy(to, in, values * 4);
            return;
        case ColorFormat::none:
            return;
    }
}

}  // namespace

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
    // Outside the region of interest every pixel holds the clear value
    // (Image's contract): only the region is converted and the rest takes
    // the clear color in `format`, so the frame of a sparse picture
    // converts only the part its picture covers.
    const PixelViewport& roi = image.roi;
    const auto w = static_cast<std::size_t>(image.viewport.w);
    if (roi.x == 0 && roi.y == 0 && roi.w == image.viewport.w && roi.h == image.viewport.h) {
        convert_pixels(image.color.data(), image.color_format, out.color.data(), format, pixels);
        return out;
    }
    const auto clear = clear_color_bytes(format, image.clear);
    auto fill = [&](std::size_t at, std::size_t count) {
        detail::fill_pattern(out.color.data() + at * out_bpp, count, clear.data(), out_bpp);
    };
    if (roi.empty()) {
        fill(0, pixels);
        return out;
    }
    const auto x0 = static_cast<std::size_t>(roi.x);
    const auto x1 = x0 + static_cast<std::size_t>(roi.w);
    fill(0, static_cast<std::size_t>(roi.y) * w);
    for (int y = roi.y; y < roi.y + roi.h; ++y) {
        const std::size_t row = static_cast<std::size_t>(y) * w;
        fill(row, x0);
        convert_pixels(image.color.data() + (row + x0) * in_bpp, image.color_format,
                       out.color.data() + (row + x0) * out_bpp, format, x1 - x0);
        fill(row + x1, w - x1);
    }
    const std::size_t end = static_cast<std::size_t>(roi.y + roi.h) * w;
    fill(end, pixels - end);
    return out;
}

void convert_pixels(const std::uint8_t* from, ColorFormat from_format, std::uint8_t* to,
                    ColorFormat to_format, std::size_t pixels) {
    if (from_format == ColorFormat::none || to_format == ColorFormat::none) {
        throw std::invalid_argument(std::string("convert_pixels: cannot convert ") +
                                    to_string(from_format) + " to " + to_string(to_format));
    }
    if (from_format == to_format) {
        std::memcpy(to, from, pixels * bytes_per_pixel(from_format));
        return;
    }
    const std::size_t in_value = bytes_per_pixel(from_format) / 4;
    const std::size_t out_value = bytes_per_pixel(to_format) / 4;
    float floats[block_values];
    for (std::size_t at = 0; at < pixels * 4; at += block_values) {
        const std::size_t n = std::min(block_values, pixels * 4 - at);
        to_floats(from + at * in_value, from_format, floats, n);
        from_floats(floats, to + at * out_value, to_format, n);
    }
}

}  // namespace tessera::composite
