#include "tessera/server/frame_encoding.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <turbojpeg.h>

#include <algorithm>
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
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    auto out = OIIO::ImageOutput::create("png");
    if (!out) throw std::runtime_error("encode_png: " + OIIO::geterror());
    const int w = image.viewport.w, h = image.viewport.h;
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::UINT8);
    out->set_ioproxy(&proxy);
    if (!out->open("frame.png", spec)) throw std::runtime_error("encode_png: " + out->geterror());
    const auto stride = static_cast<OIIO::stride_t>(w) * 4;
    // Bottom-up rows: start at the last row and step backwards.
    const auto* top = image.color.data() + std::size_t(h - 1) * std::size_t(stride);
    if (!out->write_image(OIIO::TypeDesc::UINT8, top, OIIO::AutoStride, -stride) || !out->close()) {
        throw std::runtime_error("encode_png: " + out->geterror());
    }
    return {bytes.begin(), bytes.end()};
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
