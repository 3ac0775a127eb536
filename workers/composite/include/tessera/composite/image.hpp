// An image as the compositing kernels and codecs see it: a pixel viewport
// in the destination channel, the buffers it carries, and the region of
// interest that kernels maintain so transfers and compositing skip empty
// space.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tessera/composite/image_buffer.hpp"
#include "tessera/core/color_format.hpp"
#include "tessera/core/pixel_viewport.hpp"

namespace tessera::composite {

using core::bytes_per_pixel;
using core::ColorFormat;
using core::PixelViewport;
using core::to_string;

// The value a channel's clear task writes. The region of interest is
// defined against it, bit for bit, so -0.0 differs from +0.0.
struct ClearValue {
    std::array<float, 4> color{0.f, 0.f, 0.f, 0.f};
    float depth = 1.f;
    friend bool operator==(const ClearValue&, const ClearValue&) = default;
};

struct Image {
    // Offset and size in the destination channel; rows run bottom-up.
    PixelViewport viewport;
    ColorFormat color_format = ColorFormat::none;
    bool premultiplied = true;
    // Tightly packed rows, viewport.w * bytes_per_pixel(color_format) each.
    // Either buffer may borrow memory (a received frame's): read it through
    // a const Image, as kernels take their inputs, or the read copies it.
    ImageBuffer<std::uint8_t> color;
    // float32 window depth in [0, 1]; empty when the image has no depth.
    ImageBuffer<float> depth;
    // Bounding box, relative to the image, of pixels that differ from the
    // clear value. Written by kernels (see roi.hpp), never by callers.
    PixelViewport roi;
    // What pixels outside the region of interest hold.
    ClearValue clear;

    bool has_color() const { return color_format != ColorFormat::none; }
    bool has_depth() const { return !depth.empty(); }
    std::size_t color_stride() const {
        return static_cast<std::size_t>(viewport.w) * bytes_per_pixel(color_format);
    }
};

// Lets go of the memory either buffer borrows, which leaves that buffer
// empty, so its lender (a message, a segment's hold) goes back now; memory
// of the image's own stays, to be reused.
void drop_borrowed(Image& image);

// An image of the given size filled with the clear value; its region of
// interest is empty.
Image make_image(PixelViewport viewport, ColorFormat color_format, bool depth,
                 const ClearValue& clear = {});

// Throws std::invalid_argument naming `where` when the buffers do not match
// the viewport and format, or the region of interest leaves the image:
// images arrive from the network and are checked before any kernel runs.
void validate(const Image& image, const char* where);

// The clear color encoded in `format`, as the bytes of one pixel.
std::array<std::uint8_t, 16> clear_color_bytes(ColorFormat format, const ClearValue& clear);

// The same pixels in another color format. rgba8 stores round(v * 255) of
// v clamped to [0, 1]; rgba16f rounds to nearest even.
Image convert_color(const Image& image, ColorFormat format);

// `pixels` pixels of `from` written to `to` in `to_format`, converted as
// convert_color does (a copy where the formats agree). Neither may be none.
void convert_pixels(const std::uint8_t* from, ColorFormat from_format, std::uint8_t* to,
                    ColorFormat to_format, std::size_t pixels);

// An input of a composite and its place in the composite order: ties in
// depth go to the lower order, alpha runs back to front from order 0.
struct CompositeInput {
    const Image* image = nullptr;
    int order = 0;
};

}  // namespace tessera::composite
