#include "tessera/server/frame_encoding.hpp"

#include <spng.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

namespace tessera::server {
namespace {

void check_color(const composite::Image& image) {
    if (image.color_format != composite::ColorFormat::rgba8 || image.viewport.w <= 0 ||
        image.viewport.h <= 0) {
        throw std::invalid_argument("encode: expected an RGBA8 image with pixels");
    }
}

}  // namespace

std::vector<std::uint8_t> encode_png(const composite::Image& image) {
    check_color(image);
    std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(SPNG_CTX_ENCODER),
                                                       spng_ctx_free);
    if (!ctx) throw std::runtime_error("encode_png: spng_ctx_new failed");
    auto check = [](int error, const char* step) {
        if (error != 0) {
            throw std::runtime_error(std::string("encode_png: ") + step + ": " +
                                     spng_strerror(error));
        }
    };
    check(spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1), "spng_set_option");
    // The "up" filter alone and zlib level 3: on a 1280x1024 frame of the
    // dragon, 44 ms and 306 KB against 189 ms and 280 KB for libspng's
    // defaults (every filter tried per row, level 6). A frame is encoded
    // while a viewer waits for it; a tenth more bytes cost less than that.
    check(spng_set_option(ctx.get(), SPNG_FILTER_CHOICE, SPNG_FILTER_CHOICE_UP), "spng_set_option");
    check(spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_LEVEL, 3), "spng_set_option");
    const int w = image.viewport.w, h = image.viewport.h;
    spng_ihdr ihdr{};
    ihdr.width = static_cast<std::uint32_t>(w);
    ihdr.height = static_cast<std::uint32_t>(h);
    ihdr.bit_depth = 8;
    ihdr.color_type = SPNG_COLOR_TYPE_TRUECOLOR_ALPHA;
    check(spng_set_ihdr(ctx.get(), &ihdr), "spng_set_ihdr");
    // Rows go in one at a time, from the last: images keep them bottom-up.
    check(spng_encode_image(ctx.get(), nullptr, 0, SPNG_FMT_PNG,
                            SPNG_ENCODE_PROGRESSIVE | SPNG_ENCODE_FINALIZE),
          "spng_encode_image");
    const std::size_t stride = std::size_t(w) * 4;
    for (int y = h - 1; y >= 0; --y) {
        const int error =
            spng_encode_row(ctx.get(), image.color.data() + std::size_t(y) * stride, stride);
        // The last row ends the image: libspng says so with SPNG_EOI.
        if (error != 0 && !(y == 0 && error == SPNG_EOI)) check(error, "spng_encode_row");
    }
    std::size_t size = 0;
    int error = 0;
    std::unique_ptr<void, void (*)(void*)> png(spng_get_png_buffer(ctx.get(), &size, &error),
                                               std::free);
    check(error, "spng_get_png_buffer");
    if (!png) throw std::runtime_error("encode_png: libspng gave no PNG");
    const auto* bytes = static_cast<const std::uint8_t*>(png.get());
    return {bytes, bytes + size};
}

composite::Image halved(const composite::Image& image) {
    check_color(image);
    const int w = image.viewport.w, h = image.viewport.h;
    const int hw = (w + 1) / 2, hh = (h + 1) / 2;
    composite::Image out;
    out.viewport = {0, 0, hw, hh};
    out.color_format = composite::ColorFormat::rgba8;
    out.premultiplied = image.premultiplied;
    out.color.resize(std::size_t(hw) * std::size_t(hh) * 4);
    const std::uint8_t* in = image.color.data();
    const std::size_t stride = std::size_t(w) * 4;
    for (int y = 0; y < hh; ++y) {
        // An odd last row or column repeats itself.
        const std::uint8_t* r0 = in + std::size_t(2 * y) * stride;
        const std::uint8_t* r1 = in + std::size_t(std::min(2 * y + 1, h - 1)) * stride;
        std::uint8_t* o = out.color.data() + std::size_t(y) * std::size_t(hw) * 4;
        for (int x = 0; x < hw; ++x) {
            const std::size_t a = std::size_t(2 * x) * 4;
            const std::size_t b = std::size_t(std::min(2 * x + 1, w - 1)) * 4;
            for (int c = 0; c < 4; ++c) {
                // Rounded to nearest: + 2 before the division by 4.
                o[std::size_t(x) * 4 + std::size_t(c)] = static_cast<std::uint8_t>(
                    (unsigned(r0[a + c]) + r0[b + c] + r1[a + c] + r1[b + c] + 2) / 4);
            }
        }
    }
    return out;
}

std::vector<std::uint8_t> encode_jpeg(const composite::Image& image, int quality) {
    check_color(image);
    if (quality < 1 || quality > 100) {
        throw std::invalid_argument("encode_jpeg: quality " + std::to_string(quality) +
                                    ", expected 1 to 100");
    }
    std::unique_ptr<void, int (*)(tjhandle)> handle(tjInitCompress(), tjDestroy);
    if (!handle) throw std::runtime_error("encode_jpeg: tjInitCompress failed");
    unsigned char* data = nullptr;
    unsigned long size = 0;
    const int w = image.viewport.w, h = image.viewport.h;
    if (tjCompress2(handle.get(), image.color.data(), w, w * 4, h, TJPF_RGBA, &data, &size,
                    TJSAMP_420, quality, TJFLAG_BOTTOMUP | TJFLAG_FASTDCT) != 0) {
        const std::string why = tjGetErrorStr2(handle.get());
        tjFree(data);
        throw std::runtime_error("encode_jpeg: " + why);
    }
    std::vector<std::uint8_t> bytes(data, data + size);
    tjFree(data);
    return bytes;
}

}  // namespace tessera::server
