#include "tessera/server/frame_encoding.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <turbojpeg.h>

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
